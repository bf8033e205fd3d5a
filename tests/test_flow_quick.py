"""Flow physics on the `quick` profile (SPEC 1.6; issue 2, items 3 and 5): three full waves.

LOVIS/slow, HIVIS/slow and LOVIS/fast at fill 0.6, each run once (about 2-5 min on 2 cores).
Slice means are smoothed over 3 frames (0.75 s), about the time a PC-MRI dynamic averages,
so that single-frame particle noise (~2 mm/s) does not decide a peak.
"""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from dcmdt import trajectory
from dcmdt.config import load_config, resolve
from dcmdt.metrics import SMOOTHING_FRAMES
from dcmdt.motility import schedule_for

from .conftest import simulate

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

CASES = {"LOVIS_slow": ("LOVIS", "slow"), "HIVIS_slow": ("HIVIS", "slow"),
         "LOVIS_fast": ("LOVIS", "fast")}


@pytest.fixture(scope="session")
def quick_runs(runs_dir):
    out = {}
    for name, (fluid, speed) in CASES.items():
        d = runs_dir / f"quick_{name}"
        simulate(d, "--profile", "quick", "--fluid", fluid, "--speed", speed, "--fill", "0.6",
                 "--ranks", "2")
        out[name] = d
    return out


def _segment6(run_dir, speed):
    p = resolve(load_config("quick", {"run": {"speed": speed}}))
    sch = schedule_for(p.motility, p.geometry)
    t, v = trajectory.slice_mean_velocity(run_dir, p.geometry.segment_centre_x_m(6))
    v = np.convolve(v, np.ones(SMOOTHING_FRAMES) / SMOOTHING_FRAMES, mode="same")
    ev = sch.events(6)
    delay = p.geometry.segment_length_m / p.motility.speed_m_s
    contraction_start = ev["contracted_s"] - p.motility.contract_phase * delay
    before = (t >= contraction_start - delay) & (t < contraction_start)
    during = (t >= contraction_start) & (t <= ev["contracted_s"] + 0.5)
    return v[before], v[during]


def backflow_peak(run_dir, speed):
    return _segment6(run_dir, speed)[1].min()


def test_antegrade_before_and_backflow_during_contraction(quick_runs):
    before, during = _segment6(quick_runs["LOVIS_slow"], "slow")
    assert before.max() > 0.001              # antegrade (> 1 mm/s) before the contraction
    assert -0.05 <= during.min() <= -0.002    # backflow peak between -5 and -0.2 cm/s


@pytest.mark.xfail(strict=True, reason=(
    "not reproduced: at segment 6 HIVIS backflow -0.49 cm/s vs LOVIS -0.44 (segment 2: -0.24 "
    "vs -0.27). The wall-driven flow at Re ~ 1-4 is nearly independent of a Newtonian "
    "viscosity; see docs/engine.md, 'Known limits'. Strict: a change that fixes it must say so."))
def test_hivis_damps_backflow(quick_runs):
    assert abs(backflow_peak(quick_runs["HIVIS_slow"], "slow")) < abs(
        backflow_peak(quick_runs["LOVIS_slow"], "slow"))


def test_fast_wave_stronger_backflow(quick_runs):
    assert abs(backflow_peak(quick_runs["LOVIS_fast"], "fast")) > abs(
        backflow_peak(quick_runs["LOVIS_slow"], "slow"))


@pytest.mark.parametrize("name", ["LOVIS_slow", "LOVIS_fast"])
def test_every_segment_tracks_the_schedule(quick_runs, name):
    speed = CASES[name][1]
    p = resolve(load_config("quick", {"run": {"speed": speed}}))
    sch = schedule_for(p.motility, p.geometry)
    wd = pd.read_csv(quick_runs[name] / "wall_displacement.csv")
    for k in range(1, 11):
        d = wd[wd.segment == k]
        t, occ = d.time_s.to_numpy(), d.occlusion.to_numpy()
        ev = sch.events(k)
        assert occ[np.argmin(abs(t - ev["contracted_s"]))] == pytest.approx(0.60, abs=0.05), k
        assert occ[np.argmin(abs(t - ev["relaxed_s"]))] == pytest.approx(-0.20, abs=0.05), k


def test_runs_are_healthy(quick_runs):
    for name, d in quick_runs.items():
        meta = json.loads((d / "run.json").read_text())
        assert meta["status"] == "complete" and meta["leaked_particles"] == 0, name
        assert meta["lost_particles"] == 0, name
        assert meta["density_deviation_p999"] <= 0.02, name
