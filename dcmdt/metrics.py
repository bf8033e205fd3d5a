"""Flow metrics of a twin run (the first of SPEC 3; the MRI-based ones come with issue 4)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import trajectory
from .config import SimulationParams
from .motility import schedule_for

PEAK_WINDOW_S = 1.0        # moving average before taking peaks: half a PC-MRI dynamic (2 s)


def smoothed(t: np.ndarray, v: np.ndarray, window_s: float = PEAK_WINDOW_S) -> np.ndarray:
    """Centred moving average of a uniformly sampled series over `window_s`."""
    n = max(1, int(round(window_s / float(np.median(np.diff(t))))))
    return np.convolve(v, np.ones(n) / n, mode="same")


def slice_velocity_peaks(run_dir: str | Path, p: SimulationParams,
                         segments: tuple[int, ...] = (2, 6)) -> dict:
    """Peak antegrade and backflow slice-mean streamwise velocity (cm/s) of each segment's local
    contraction episode, from its relaxation start until it is back at its neutral lumen (the
    retrograde flow behind the contraction, while the next segment contracts, is part of it),
    with the times of the peaks (s). Velocities are interval-averaged
    (`trajectory.slice_mean_velocity`), then smoothed over PEAK_WINDOW_S."""
    sch = schedule_for(p.motility, p.geometry)
    out = {}
    for seg in segments:
        t, v = trajectory.slice_mean_velocity(run_dir, p.geometry.segment_centre_x_m(seg))
        v = smoothed(t, v)
        ev = sch.events(seg)
        idx = np.flatnonzero((t >= ev["relax_start_s"]) & (t <= ev["released_s"]))
        i_fwd, i_back = idx[np.argmax(v[idx])], idx[np.argmin(v[idx])]
        out[f"segment_{seg}_peak_antegrade_cm_s"] = round(100 * float(v[i_fwd]), 3)
        out[f"segment_{seg}_peak_backflow_cm_s"] = round(100 * float(v[i_back]), 3)
        out[f"segment_{seg}_peak_antegrade_time_s"] = round(float(t[i_fwd]), 3)
        out[f"segment_{seg}_peak_backflow_time_s"] = round(float(t[i_back]), 3)
    return out
