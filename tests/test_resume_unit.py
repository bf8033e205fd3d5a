"""Where an interrupted run resumes from, decided on the files a killed run leaves (pure Python;
no simulator is needed, so none is mocked: the files are written as the runner writes them).

A run killed between its last thermo row reaching the disk and the next checkpoint being
recorded must resume from a checkpoint its thermo.csv covers; before this was checked, a CI
run resumed past 19 missing thermo samples and wrote a wall_displacement.csv 190 rows short."""
from __future__ import annotations

import csv

from dcmdt.jsonio import write_json
from dcmdt.runner import THERMO_KEYS, RunDirectory, _read_thermo_csv, _resume_point

SEGMENTS = 3


def _resume_from(rd):
    return _resume_point(rd, _read_thermo_csv(rd.path / "thermo.csv"))


def _run_dir(tmp_path, thermo_steps, checkpoint_steps, cut_last_row=False):
    (tmp_path / "checkpoints").mkdir()
    with open(tmp_path / "thermo.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(THERMO_KEYS + [f"occlusion_{k}" for k in range(1, SEGMENTS + 1)])
        for s in thermo_steps:
            w.writerow([s, s * 1e-3, 1000, 1010.0, 1030.0, 0.01, 0] + [0.0] * SEGMENTS)
    if cut_last_row:   # killed mid-line: the row stops inside its third field
        text = (tmp_path / "thermo.csv").read_text()
        (tmp_path / "thermo.csv").write_text(text[:text.rstrip("\n").rfind("\n") + 1] + "900,0.9,10")
    entries = []
    for chunk, s in enumerate(checkpoint_steps):
        f = f"checkpoints/ckpt_{s:09d}.restart"
        (tmp_path / f).write_text("restart")
        entries.append({"chunk": chunk, "step": s, "file": f})
    write_json(tmp_path / "checkpoints" / "checkpoints.json", entries)
    return RunDirectory(tmp_path)


def test_resumes_from_the_newest_checkpoint_its_thermo_rows_reach(tmp_path):
    rd = _run_dir(tmp_path, range(0, 601, 50), [200, 400, 800])   # rows end at 600
    assert _resume_from(rd)["step"] == 400


def test_a_checkpoint_whose_restart_file_is_gone_is_not_used(tmp_path):
    rd = _run_dir(tmp_path, range(0, 1001, 50), [200, 400, 800])
    (tmp_path / "checkpoints" / f"ckpt_{800:09d}.restart").unlink()
    assert _resume_from(rd)["step"] == 400


def test_no_covered_checkpoint_starts_again_from_step_zero(tmp_path):
    rd = _run_dir(tmp_path, range(0, 151, 50), [200, 400])
    assert _resume_from(rd) is None


def test_a_row_cut_off_mid_line_is_not_read(tmp_path):
    rd = _run_dir(tmp_path, range(0, 601, 50), [400], cut_last_row=True)
    rows = _read_thermo_csv(tmp_path / "thermo.csv")
    assert [int(r["step"]) for r in rows] == list(range(0, 551, 50))   # 600's row replaced by the cut one
    assert _resume_from(rd)["step"] == 400
