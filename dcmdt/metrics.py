"""Flow metrics of a twin run (the first of SPEC 3; the MRI-based ones come with issue 4)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import trajectory
from .config import SimulationParams
from .motility import schedule_for

SMOOTHING_FRAMES = 3       # 0.75 s at the twin's 0.25 s output: about one PC-MRI dynamic


def slice_velocity_peaks(run_dir: str | Path, p: SimulationParams,
                         segments: tuple[int, ...] = (2, 6)) -> dict:
    """Peak antegrade and backflow slice-mean streamwise velocity (cm/s) around each segment's
    local contraction (from 5 s before its relaxation to 2 s after its peak contraction)."""
    sch = schedule_for(p.motility, p.geometry)
    out = {}
    for seg in segments:
        t, v = trajectory.slice_mean_velocity(run_dir, p.geometry.segment_centre_x_m(seg))
        v = np.convolve(v, np.ones(SMOOTHING_FRAMES) / SMOOTHING_FRAMES, mode="same")
        ev = sch.events(seg)
        window = (t > ev["relaxed_s"] - 5) & (t < ev["contracted_s"] + 2)
        out[f"segment_{seg}_peak_antegrade_cm_s"] = round(100 * float(v[window].max()), 3)
        out[f"segment_{seg}_peak_backflow_cm_s"] = round(100 * float(v[window].min()), 3)
    return out
