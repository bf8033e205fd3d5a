"""Shared fixtures. LAMMPS runs go to a session temp dir; each is made once and shared."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def run_cli(*args: str, check: bool = True, timeout: float = 3600) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "dcmdt.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"dcmdt {' '.join(args)} failed ({proc.returncode}):\n"
                             f"{proc.stdout}\n{proc.stderr}")
    return proc


def simulate(out: Path, *args: str) -> dict:
    run_cli("simulate", "--quiet", "--out", str(out), *args)
    return json.loads((out / "run.json").read_text())


def start_simulation(out: Path, *args: str, env: dict | None = None) -> subprocess.Popen:
    """`dcmdt simulate` in the background (a one-rank run beside another on the second core),
    in the environment `env` (default: this one); wait() on it returns its exit status."""
    return subprocess.Popen([sys.executable, "-m", "dcmdt.cli", "simulate", "--quiet", *args,
                             "--out", str(out)], cwd=ROOT, stdout=subprocess.DEVNULL, env=env)


def clear_plugin_choice() -> None:
    """Forget dcmdt.lammps_plugin's choice, which wanted() and library() make once per process."""
    from dcmdt import lammps_plugin
    lammps_plugin.wanted.cache_clear()
    lammps_plugin.library.cache_clear()


@pytest.fixture
def fresh_choice(monkeypatch):
    """The plugin choice made again under this test's environment, and forgotten after it."""
    clear_plugin_choice()
    yield monkeypatch
    clear_plugin_choice()


@pytest.fixture(scope="session")
def runs_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("runs")


@pytest.fixture(scope="session")
def fast_run(runs_dir):
    """The `test` profile, fast wave, 5 s: segment 1 relaxes and contracts (shared baseline)."""
    out = runs_dir / "test_fast"
    return out, simulate(out, "--profile", "test", "--speed", "fast", "--duration", "5",
                         "--ranks", "2")


LAST = ("test_workflow.py", "test_discovery.py", "test_cluster_slurm.py")


def pytest_collection_modifyitems(session, config, items):
    """The workflow, then the discovery, then the SLURM module, after the others: the discovery
    takes its baseline and the SLURM module seven of its eight twin runs from the runs that
    tests/test_workflow.py leaves in results/test/ (where they are complete)."""
    items.sort(key=lambda item: LAST.index(item.path.name) + 1 if item.path.name in LAST else 0)
