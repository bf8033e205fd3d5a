"""Flow physics on the `quick` profile (SPEC 1.6; issue 2, items 3 and 5).

LOVIS/slow and HIVIS/slow up to the end of segment 6's local contraction episode (48 s of
wave: the slice whose peaks the tests read, released at 47.1 s), and LOVIS/fast over its whole
wave (36 s), fill 0.6, each run once on 2 ranks (about 3 + 3 + 2.5 min on 2 cores).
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

# name: (fluid, speed, seconds of wave simulated; None = the whole wave)
CASES = {"LOVIS_slow": ("LOVIS", "slow", 48.0), "HIVIS_slow": ("HIVIS", "slow", 48.0),
         "LOVIS_fast": ("LOVIS", "fast", None)}


@pytest.fixture(scope="session")
def quick_runs(runs_dir):
    out = {}
    for name, (fluid, speed, duration) in CASES.items():
        d = runs_dir / f"quick_{name}"
        simulate(d, "--profile", "quick", "--fluid", fluid, "--speed", speed, "--fill", "0.6",
                 "--ranks", "2", *(("--duration", f"{duration:g}") if duration else ()))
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
    """Every segment whose relaxation and contraction fall within the run (slow, 48 s: 1 to 7,
    segment 7 peaks at 47.1 s; fast: all ten) reaches the targets -0.2 and +0.6 within 0.05."""
    speed = CASES[name][1]
    p = resolve(load_config("quick", {"run": {"speed": speed}}))
    sch = schedule_for(p.motility, p.geometry)
    wd = pd.read_csv(quick_runs[name] / "wall_displacement.csv")
    checked = 0
    for k in range(1, 11):
        ev = sch.events(k)
        if ev["contracted_s"] > wd.time_s.max():
            continue
        d = wd[wd.segment == k]
        t, occ = d.time_s.to_numpy(), d.occlusion.to_numpy()
        assert occ[np.argmin(abs(t - ev["contracted_s"]))] == pytest.approx(0.60, abs=0.05), k
        assert occ[np.argmin(abs(t - ev["relaxed_s"]))] == pytest.approx(-0.20, abs=0.05), k
        checked += 1
    assert checked == (7 if speed == "slow" else 10)


def test_runs_are_healthy(quick_runs):
    for name, d in quick_runs.items():
        meta = json.loads((d / "run.json").read_text())
        assert meta["status"] == "complete" and meta["leaked_particles"] == 0, name
        assert meta["lost_particles"] == 0, name
        assert meta["density_deviation_p999"] <= 0.02, name


def test_scanner_mean_agrees_with_twin_windows(quick_runs, tmp_path):
    """Issue 4: the quick LOVIS/slow run (48 s) through `dcmdt observe` (noise on) and
    `dcmdt metrics`: per 2 s dynamic, the MRI-resolution ROI mean velocity against the twin's
    slice mean averaged over the same window. Noise alone would allow 3e-4 cm/s (6.4e-3 /
    sqrt(~500 voxels)); the rest is partial volume: the scanner sees the SPH field (kernel
    support 9.6 mm at quick, integrated over the slab) through a 0.5-fill ROI, the twin counts
    particle centres in a sharp 8 mm slab. Measured on the first 24 dynamics of a quick run
    (slices 2 / 6 / 10): bias -0.003 / -0.007 / 0.001 cm/s, rms 0.040 / 0.032 / 0.003 cm/s,
    largest 0.099 cm/s, flow-rate ratio 0.83 / 0.90 at segments 2 / 6 (docs/observation.md);
    held to bias <= 0.03, rms <= 0.06, every dynamic <= 0.2 cm/s, flow-rate ratio 0.7-1.1 at
    segments 2 and 6."""
    from .conftest import run_cli
    run = quick_runs["LOVIS_slow"]
    run_cli("observe", "--run", str(run), "--out", str(tmp_path / "mri"))
    run_cli("metrics", "--run", str(run), "--out", str(tmp_path / "twin"))
    run_cli("metrics", "--measured", str(tmp_path / "mri"), "--out", str(tmp_path / "meas"))
    twin = pd.read_csv(tmp_path / "twin" / "metrics.csv")
    meas = pd.read_csv(tmp_path / "meas" / "metrics.csv")
    assert set(meas.columns) >= {"time_s", "segment", "mean_velocity_cm_s", "peak_velocity_cm_s",
                                 "flow_rate_ml_s", "bottom_wall_shear_rate_s"}
    tw = twin[twin.source == "twin"].copy()
    tw["k"] = np.floor(tw.time_s / 2.0).astype(int)
    for seg in (2, 6, 10):
        m = meas[meas.segment == seg].sort_values("time_s")
        w = tw[(tw.segment == seg) & (tw.k < len(m))].groupby("k").mean(numeric_only=True)
        d = m.mean_velocity_cm_s.to_numpy() - w.mean_velocity_cm_s.to_numpy()
        assert abs(d.mean()) <= 0.03, seg
        assert np.sqrt((d ** 2).mean()) <= 0.06, seg
        assert np.abs(d).max() <= 0.2, seg
        if seg in (2, 6):
            f_m, f_t = m.flow_rate_ml_s.to_numpy(), w.flow_rate_ml_s.to_numpy()
            assert 0.7 <= (f_m @ f_t) / (f_t @ f_t) <= 1.1, seg
