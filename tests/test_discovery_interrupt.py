"""Ctrl-C and SIGTERM stop `dcmdt discover` at once, its runs recorded as interrupted.

A discovery runs its simulations side by side in worker threads, each LAMMPS in a session of
its own; a Ctrl-C reaches only the main thread. Until 2026-12-21 it took effect once the runs
in flight had finished (measured: 2.5 min at the test profile, minutes more at quick), and a
SIGTERM left them marked `running`. Real LAMMPS, test profile: two runs are started, then
a Ctrl-C; about 17 s. A SIGTERM takes the same path from the main thread on: the command line
turns it into the KeyboardInterrupt a Ctrl-C raises (measured with LAMMPS as well, 0.43 s,
runs interrupted; here only that conversion is checked).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import ROOT

DATA = ROOT / "data_synthetic/discovery_test/null_a/fast_LOVIS_fill0.6"


def _lammps_under(path: Path) -> list[int]:
    """LAMMPS processes whose working directory lies under `path`."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if str(Path(os.readlink(proc / "cwd"))).startswith(str(path)) \
                    and b"lmp" in (proc / "cmdline").read_bytes():
                found.append(int(proc.name))
        except OSError:
            continue
    return found


@pytest.mark.lammps
def test_ctrl_c_stops_the_runs_in_flight_and_marks_them_interrupted(tmp_path):
    out = tmp_path / "disc"
    runs = out / "runs" / "fast_LOVIS_fill0.6"
    proc = subprocess.Popen(
        [sys.executable, "-m", "dcmdt.cli", "discover", "--measured", str(DATA), "--profile",
         "test", "--out", str(out), "--quiet"], cwd=ROOT, stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE, text=True, start_new_session=True,
        # a shell's background job ignores SIGINT; a terminal's Ctrl-C does not
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.time() + 300
        # both runs of the first batch are integrating (thermo rows past settling's start)
        while not all((runs / n / "thermo.csv").exists()
                      and len((runs / n / "thermo.csv").read_text().splitlines()) > 3
                      for n in ("baseline", "replicate")):
            assert proc.poll() is None and time.time() < deadline, proc.stderr.read()
            time.sleep(0.5)
        t0 = time.time()
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=60)
        took = time.time() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc == 130, proc.stderr.read()
    assert took < 15, took                         # measured: 0.43 s
    time.sleep(1)
    assert _lammps_under(tmp_path) == []
    for name in ("baseline", "replicate"):
        status = json.loads((runs / name / "run.json").read_text())
        assert status["status"] == "interrupted" and status["last_step"] > 0, status


def test_sigterm_is_a_ctrl_c_while_a_command_runs(monkeypatch):
    """`dcmdt.cli.main` turns SIGTERM into KeyboardInterrupt while a command runs, and puts
    the previous handler back after it (the command itself is replaced: what is checked is
    the handler it runs under)."""
    from dcmdt import cli
    seen = []
    monkeypatch.setattr(cli, "_main",
                        lambda args: seen.append(signal.getsignal(signal.SIGTERM)) or 0)
    before = signal.getsignal(signal.SIGTERM)
    assert cli.main(["geometry", "--profile", "test", "--fill", "0.6"]) == 0
    assert seen == [cli._interrupt] and signal.getsignal(signal.SIGTERM) is before
    with pytest.raises(KeyboardInterrupt):
        cli._interrupt(signal.SIGTERM, None)
