"""Ctrl-C and SIGTERM stop `dcmdt discover` at once, its runs recorded as interrupted.

A discovery runs its simulations side by side in worker threads, each LAMMPS in a session of
its own; a Ctrl-C reaches only the main thread. Until 2026-12-21 it took effect once the runs
in flight had finished (measured: 2.5 min at the test profile, minutes more at quick), and a
SIGTERM left them marked `running`. Real LAMMPS, test profile: two runs are started, then
the signal; about 30 s in all.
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

pytestmark = pytest.mark.lammps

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


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_a_signal_stops_the_runs_in_flight_and_marks_them_interrupted(tmp_path, signum):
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
        proc.send_signal(signum)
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
