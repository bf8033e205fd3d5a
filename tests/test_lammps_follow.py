"""How a LAMMPS run is followed (dcmdt.lammps_env.follow, shared by the 3D twin and the 2D
channel): real `lmp` on a one-atom input (seconds), so the screen, the exit code and the
process group are LAMMPS's own. What is checked: a finished input returns no failure and every
thermo row; an ERROR is named; a failure from the row check stops LAMMPS at once; a SIGTERM
(what SLURM sends at a job's time limit) stops LAMMPS and reaches the caller as an interrupt.
"""
from __future__ import annotations

import os
import signal
import time

import pytest

from dcmdt import lammps_env

pytestmark = pytest.mark.lammps

INPUT = """units lj
atom_style atomic
region box block 0 5 0 5 0 5
create_box 1 box
create_atoms 1 single 1 1 1
mass 1 1.0
pair_style zero 1.0
pair_coeff * *
thermo {every}
thermo_style custom step atoms
run {steps}
print "DCMDT_MARK {steps}"
print DCMDT_DONE
"""


def _parse(line: str) -> dict | None:
    words = line.split()
    if len(words) == 2 and all(w.isdigit() for w in words):
        return {"step": int(words[0]), "atoms": int(words[1])}
    return None


def _follow(tmp_path, text: str, on_row, on_marker=None):
    (tmp_path / "in.lmp").write_text(text)
    cmd = lammps_env.command("in.lmp", "log.lammps", 1)
    return lammps_env.follow(cmd, tmp_path, _parse, on_row, on_marker)


def test_a_finished_input_returns_every_row_and_marker(tmp_path):
    rows, marks = [], []
    failure = _follow(tmp_path, INPUT.format(every=100, steps=1000),
                      lambda r: rows.append(r), marks.append)
    assert failure is None
    assert [r["step"] for r in rows] == list(range(0, 1001, 100))     # 11 thermo rows
    assert all(r["atoms"] == 1 for r in rows)
    assert marks == [["DCMDT_MARK", "1000"]]


def test_an_error_is_named(tmp_path):
    failure = _follow(tmp_path, INPUT.format(every=100, steps=100) + "no_such_command 1\n",
                      lambda r: None)
    # DCMDT_DONE came before the error: the ERROR line is the failure all the same
    assert failure is not None and "ERROR" in failure and "no_such_command" in failure


def test_a_failed_check_stops_lammps_at_once(tmp_path):
    rows = []

    def check(row):
        rows.append(row)
        return "too many atoms" if row["step"] >= 200 else None

    t0 = time.time()
    failure = _follow(tmp_path, INPUT.format(every=100, steps=10**9), check)
    assert failure == "too many atoms"
    assert rows[-1]["step"] == 200 and time.time() - t0 < 60     # 1e9 steps were asked


def test_sigterm_stops_lammps_and_interrupts_the_caller(tmp_path):
    def terminate_on_first_row(row):
        os.kill(os.getpid(), signal.SIGTERM)

    before = signal.getsignal(signal.SIGTERM)
    t0 = time.time()
    with pytest.raises(KeyboardInterrupt):
        _follow(tmp_path, INPUT.format(every=1000, steps=10**9), terminate_on_first_row)
    assert time.time() - t0 < 60
    assert signal.getsignal(signal.SIGTERM) is before          # the handler is restored
