"""Flow physics on the `quick` profile (SPEC 1.6; issue 2, items 3 and 5): three full waves.

LOVIS/slow, HIVIS/slow and LOVIS/fast at fill 0.6, each run once (about 2-5 min on 2 cores).
Slice means are interval-averaged from positions and smoothed over 1 s (`dcmdt.metrics`), so
that particle noise does not decide a peak; the peaks are those of segment 6's local
contraction episode (relaxation start to the return to its neutral lumen).
"""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from dcmdt.config import load_config, resolve
from dcmdt.metrics import slice_velocity_peaks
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


def _params(speed):
    return resolve(load_config("quick", {"run": {"speed": speed}}))


def _segment6(run_dir, speed):
    return slice_velocity_peaks(run_dir, _params(speed), segments=(6,))


def test_antegrade_before_and_backflow_during_contraction(quick_runs):
    p = _params("slow")
    ev = schedule_for(p.motility, p.geometry).events(6)
    peaks = _segment6(quick_runs["LOVIS_slow"], "slow")
    # antegrade (> 1 mm/s) while the segment relaxes, before its contraction starts
    assert peaks["segment_6_peak_antegrade_cm_s"] > 0.1
    assert peaks["segment_6_peak_antegrade_time_s"] < ev["contract_start_s"]
    # reversed once it contracts: backflow peak between -5 and -0.2 cm/s (issue 2, item 5)
    assert -5.0 <= peaks["segment_6_peak_backflow_cm_s"] <= -0.2
    assert peaks["segment_6_peak_backflow_time_s"] > ev["contract_start_s"]


def test_hivis_damps_backflow(quick_runs):
    hivis = _segment6(quick_runs["HIVIS_slow"], "slow")["segment_6_peak_backflow_cm_s"]
    lovis = _segment6(quick_runs["LOVIS_slow"], "slow")["segment_6_peak_backflow_cm_s"]
    assert abs(hivis) < abs(lovis)


def test_fast_wave_stronger_backflow(quick_runs):
    fast = _segment6(quick_runs["LOVIS_fast"], "fast")["segment_6_peak_backflow_cm_s"]
    slow = _segment6(quick_runs["LOVIS_slow"], "slow")["segment_6_peak_backflow_cm_s"]
    assert abs(fast) > abs(slow)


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
