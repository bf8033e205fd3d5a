"""Stream the fluid state of a run, frame by frame, without holding the trajectory in memory.

Frames live in `frames/fluid_cNNNN.lammpstrj.gz` (one gzipped LAMMPS dump per chunk, columns
id x y z vx vy vz c_rho). Frame times are seconds since the wave started (negative while
settling), computed from the step and the run's time step.
"""
from __future__ import annotations

import gzip
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np


@dataclass(frozen=True)
class Frame:
    step: int
    time_s: float                 # since the wave started
    position_m: np.ndarray        # (N, 3), sorted by id
    velocity_m_s: np.ndarray      # (N, 3)
    density_kg_m3: np.ndarray     # (N,)


def read_dump(path: Path) -> Iterator[tuple[int, list[str], np.ndarray]]:
    """Frames (step, columns, data) of a LAMMPS custom dump, gzipped or plain."""
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as fh:
        while True:
            line = fh.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            step = int(fh.readline())
            fh.readline()
            n = int(fh.readline())
            for _ in range(4):
                fh.readline()
            cols = fh.readline().split()[2:]
            data = np.loadtxt(fh, max_rows=n, ndmin=2) if n else np.zeros((0, len(cols)))
            yield step, cols, data


def _complete_run(run_dir: Path) -> tuple[dict, list[Path]]:
    """(run.json, the chunk files in order) of a complete run; a partial one is refused."""
    meta = json.loads((run_dir / "run.json").read_text())
    if meta.get("status") != "complete":
        raise ValueError(f"run in {run_dir} is not complete (status {meta.get('status')!r}); "
                         "its frames are partial")
    return meta, sorted((run_dir / "frames").glob("fluid_c*.lammpstrj.gz"))


def frames(run_dir: str | Path, wave_only: bool = True) -> Iterator[Frame]:
    meta, paths = _complete_run(Path(run_dir))
    return _frames_of(paths, meta, wave_only)


def last_frame(run_dir: str | Path) -> Frame | None:
    """The run's last frame after the wave started (None if it has none), reading only the
    last chunk that holds one."""
    meta, paths = _complete_run(Path(run_dir))
    for path in reversed(paths):
        last = None
        for last in _frames_of([path], meta, True):
            pass
        if last is not None:
            return last
    return None


def _frames_of(paths: list[Path], meta: dict, wave_only: bool) -> Iterator[Frame]:
    dt = meta["parameters"]["numerics"]["dt_s"]
    settle = meta["parameters"]["numerics"]["settle_s"]
    seen = set()
    for path in paths:
        for step, cols, data in read_dump(path):
            if step in seen:
                continue
            seen.add(step)
            t = step * dt - settle
            if wave_only and t < -1e-9:
                continue
            c = {k: i for i, k in enumerate(cols)}
            order = np.argsort(data[:, c["id"]])
            d = data[order]
            yield Frame(step, t, d[:, [c["x"], c["y"], c["z"]]], d[:, [c["vx"], c["vy"], c["vz"]]],
                        d[:, c["c_rho"]])


def slice_mean_velocity(run_dir: str | Path, x_centre_m: float, thickness_m: float = 0.008
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Mean streamwise velocity of the fluid in a slice perpendicular to x (SPEC 3), averaged
    over each output interval, at the intervals' mid-times.

    Exact from positions alone: with s_i = clip(x_i - (x_c - d/2), 0, d) a particle's depth into
    the slice of thickness d, ds_i/dt = u_i while it is inside and 0 outside, so
    [sum s_i(t2) - sum s_i(t1)] / (t2 - t1) is the time average of the slice's summed velocity,
    divided here by the mean particle count of the two frames. This is the phase-contrast MRI's
    quantity (a time-averaged velocity over the fluid in the slice) and, unlike instantaneous
    particle velocities, it carries none of the acoustic jitter of the SPH particles.
    """
    times, depth, count = [], [], []
    for f in frames(run_dir):
        times.append(f.time_s)
        s, n = slice_depth_and_count(f.position_m, x_centre_m, thickness_m)
        depth.append(s)
        count.append(n)
    t = np.asarray(times)
    u = interval_mean_velocity(t, np.asarray(depth), np.asarray(count, dtype=float))
    return 0.5 * (t[1:] + t[:-1]), u


def slice_depth_and_count(position_m: np.ndarray, x_centre_m: float, thickness_m: float
                          ) -> tuple[float, int]:
    """Summed depth of the particles into the slice, clip(x - x_lo, 0, d), and the count inside."""
    d = position_m[:, 0] - (x_centre_m - thickness_m / 2)
    return float(np.clip(d, 0.0, thickness_m).sum()), int(((d >= 0) & (d <= thickness_m)).sum())


def interval_mean_velocity(t: np.ndarray, depth: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Slice-mean velocity over each frame interval from the summed depths of the particles
    into the slice and the particle counts at the frames (`slice_mean_velocity`)."""
    mean_count = 0.5 * (count[1:] + count[:-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mean_count > 0, np.diff(depth) / np.diff(t) / mean_count, np.nan)


def run_config(run_dir: str | Path) -> dict:
    """The config a run recorded (config.json), over the current defaults of its profile (a
    run made before a key existed ran with that key's neutral default)."""
    from .config import load_config
    cfg = json.loads((Path(run_dir) / "config.json").read_text())["config"]
    return load_config(cfg.get("profile", "quick"), cfg)


def run_params(run_dir: str | Path):
    """The resolved parameters of a run (`run_config`)."""
    from .config import resolve
    return resolve(run_config(run_dir))
