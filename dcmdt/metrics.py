"""Flow metrics of a twin run (the first of SPEC 3; the MRI-based ones come with issue 4)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import trajectory
from .config import SimulationParams
from .geometry import fluid_height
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
        idx = np.flatnonzero(sch.in_episode(t, seg))
        i_fwd, i_back = idx[np.argmax(v[idx])], idx[np.argmin(v[idx])]
        out[f"segment_{seg}_peak_antegrade_cm_s"] = round(100 * float(v[i_fwd]), 3)
        out[f"segment_{seg}_peak_backflow_cm_s"] = round(100 * float(v[i_back]), 3)
        out[f"segment_{seg}_peak_antegrade_time_s"] = round(float(t[i_fwd]), 3)
        out[f"segment_{seg}_peak_backflow_time_s"] = round(float(t[i_back]), 3)
    return out


def suspended_fluid(run_dir: str | Path, p: SimulationParams, margin_spacings: float = 2.0
                    ) -> dict:
    """Fluid held up above its level where the wall is at rest, at the run's last frame: the
    fraction of the fluid in the segments whose achieved occlusion is within 0.05 of neutral
    that sits higher (against gravity) than the settled level plus `margin_spacings` fluid
    spacings. A liquid at rest fills its vessel from the level down, so the answer is 0; the
    margin leaves room for the level's rise while another segment is contracted (≈ 1-2 mm at
    fill 0.6) and for the particles' own size. Fluid found there is a film clinging to the
    roof of the lumen, held by something other than physics (docs/engine.md 7: the hydrostatic
    subtraction before 2026-12-22 left 12-14 % of the resting segments' fluid there). At fill
    0.8 the level (+12 mm at quick) plus the margin reaches the roof (+20 mm): the measure is
    meant for fill 0.6."""
    run_dir = Path(run_dir)
    meta = json.loads((run_dir / "run.json").read_text())
    level = meta["geometry"]["settled_level_z_m"]
    spacing = meta["geometry"]["fluid_spacing_m"]
    last = trajectory.last_frame(run_dir)
    if last is None:
        raise ValueError(f"run in {run_dir} has no frames after the wave start")
    wd = np.genfromtxt(run_dir / "wall_displacement.csv", delimiter=",", names=True)
    g = p.geometry
    half = 0.5 * g.segment_length_m
    x, height = last.position_m[:, 0], fluid_height(last.position_m, p.fluid.gravity_direction)
    at_rest, in_rest = [], np.zeros(x.size, dtype=bool)
    for seg in range(1, g.segments + 1):
        rows = wd["segment"] == seg
        occ = float(np.interp(last.time_s, wd["time_s"][rows], wd["occlusion"][rows]))
        if abs(occ) < 0.05:
            at_rest.append(seg)
            in_rest |= np.abs(x - g.segment_centre_x_m(seg)) <= half
    high = in_rest & (height > level + margin_spacings * spacing)
    return {"suspended_fluid_fraction": round(float(high.sum() / max(in_rest.sum(), 1)), 4),
            "suspended_fluid_particles": int(high.sum()),
            "at_time_s": round(float(last.time_s), 3), "segments_at_rest": at_rest}


def wall_shear_peaks(run_dir: str | Path, p: SimulationParams,
                     segments: tuple[int, ...] = (2, 6)) -> dict:
    """The validation workflow's two wall-shear figures of each segment, from the twin's
    particles (`twin_metrics`, `contraction_summary`): the peak bottom-wall shear rate over
    the run and its mean during the local contraction (1/s)."""
    import pandas as pd
    table = pd.DataFrame(twin_metrics(run_dir, segments), columns=COLUMNS)
    out = {}
    for row in contraction_summary(table, schedule_for(p.motility, p.geometry)):
        seg = row["segment"]
        out[f"segment_{seg}_peak_bottom_wall_shear_s"] = round(row["peak_bottom_wall_shear_rate_s"], 3)
        out[f"segment_{seg}_contraction_mean_bottom_wall_shear_s"] = round(
            row["mean_bottom_wall_shear_rate_contraction_s"], 3)
    return out


# --- Flow metrics of SPEC 3 on maps (scanner) and on particles (twin) -----------------------

CONVENTIONS = ("central", "paper")
COLUMNS = ["source", "time_s", "segment", "mean_velocity_cm_s", "peak_velocity_cm_s",
           "peak4_velocity_cm_s", "flow_rate_ml_s", "bottom_wall_shear_rate_s",
           "max_shear_rate_s", "samples"]


def shear_rate_map(velocity_cm_s: np.ndarray, roi: np.ndarray, voxel_cm: float,
                   convention: str = "central") -> np.ndarray:
    """In-plane shear rate ||(dv/dy, dv/dz)|| (1/s) of through-plane velocity maps (..., rows,
    cols) by central differences; NaN outside the ROI. Velocities outside the ROI count as 0
    (the wall's no-slip value; what a convolution of the masked image does at the ROI's edge).
    `central` divides by 2L (the correct gradient); `paper` by L (the paper's eqs. 16-17, which
    doubles every shear rate)."""
    if convention not in CONVENTIONS:
        raise ValueError(f"shear convention {convention!r}; allowed: {', '.join(CONVENTIONS)}")
    v = np.where(roi, velocity_cm_s, 0.0)
    pad = [(0, 0)] * (v.ndim - 2) + [(1, 1), (1, 1)]
    vp = np.pad(v, pad)
    span = (2.0 if convention == "central" else 1.0) * voxel_cm
    d_col = (vp[..., 1:-1, 2:] - vp[..., 1:-1, :-2]) / span
    d_row = (vp[..., :-2, 1:-1] - vp[..., 2:, 1:-1]) / span
    return np.where(roi, np.hypot(d_col, d_row), np.nan)


def bottom_layer(roi: np.ndarray) -> np.ndarray:
    """Mask of the ROI voxel nearest the bottom wall in every image column (rows grow
    downwards): the fluid layer along the wetted wall."""
    rows = np.arange(roi.shape[-2])[:, None]
    lowest = np.where(roi, rows, -1).max(axis=-2, keepdims=True)
    return roi & (rows == lowest)


def _peak5_index(roi2: np.ndarray) -> list[tuple[int, int]]:
    """The voxel nearest the ROI's centroid and its 4 neighbours that lie in the ROI."""
    ii, jj = np.nonzero(roi2)
    ci, cj = ii.mean(), jj.mean()
    k = int(np.argmin((ii - ci) ** 2 + (jj - cj) ** 2))
    i0, j0 = int(ii[k]), int(jj[k])
    cand = [(i0, j0), (i0 - 1, j0), (i0 + 1, j0), (i0, j0 - 1), (i0, j0 + 1)]
    return [(i, j) for i, j in cand if 0 <= i < roi2.shape[0] and 0 <= j < roi2.shape[1]
            and roi2[i, j]]


def _peak4(values: np.ndarray, mean: float) -> float:
    """Mean of the 4 values furthest in the direction of the mean flow (the paper's '4 highest
    voxels', signed so that it is a peak in backflow too)."""
    sign = 1.0 if mean >= 0 else -1.0
    top = np.sort(sign * values)[-4:]
    return float(sign * top.mean())


def map_metrics(velocity_cm_s: np.ndarray, roi: np.ndarray, voxel_m: float,
                times_s: np.ndarray, segment: int, source: str,
                convention: str = "central") -> list[dict]:
    """Per-dynamic metrics of one slice's velocity maps (D, rows, cols). A dynamic whose ROI
    is empty (the slice ran dry: a tilted or drained lumen) is a measurement too: its flow
    rate is 0 and its samples 0, while the velocities and shear rates it has no fluid to
    show are NaN, which the TSS, the ANOVA's means and the discovery's chi2 leave out."""
    voxel_cm = voxel_m * 100.0
    gamma = shear_rate_map(velocity_cm_s, roi, voxel_cm, convention)
    bottom = bottom_layer(roi)
    rows = []
    nan = float("nan")
    for d, t in enumerate(times_s):
        r, v = roi[d], velocity_cm_s[d]
        if not r.any():
            rows.append({"source": source, "time_s": float(t), "segment": int(segment),
                         "mean_velocity_cm_s": nan, "peak_velocity_cm_s": nan,
                         "peak4_velocity_cm_s": nan, "flow_rate_ml_s": 0.0,
                         "bottom_wall_shear_rate_s": nan, "max_shear_rate_s": nan,
                         "samples": 0})
            continue
        vals = v[r]
        mean = float(vals.mean())
        p5 = _peak5_index(r)
        rows.append({"source": source, "time_s": float(t), "segment": int(segment),
                     "mean_velocity_cm_s": mean,
                     "peak_velocity_cm_s": float(np.mean([v[i, j] for i, j in p5])),
                     "peak4_velocity_cm_s": _peak4(vals, mean),
                     "flow_rate_ml_s": float(vals.sum() * voxel_cm ** 2),
                     "bottom_wall_shear_rate_s": float(np.nanmean(gamma[d][bottom[d]])),
                     "max_shear_rate_s": float(np.nanmax(gamma[d])),
                     "samples": int(r.sum())})
    return rows


def particle_metrics(position_m: np.ndarray, velocity_m_s: np.ndarray, density: np.ndarray,
                     x_centre_m: float, thickness_m: float, spacing_m: float, h_m: float,
                     particle_mass_kg: float) -> dict:
    """One instant of the twin at its own resolution, for the fluid in a slice: peak velocity
    (5 particles nearest the slice fluid's centroid; 4 fastest along the mean flow), flow rate
    sum u V / d, and shear rates ||(du/dy, du/dz)|| from the kernel-corrected SPH velocity
    gradient (`rheology.velocity_gradient`, the engine's own kernel) of the particles in the
    slice, with neighbours from beyond the slice. The bottom-wall layer: in every column of
    width one spacing along y, the particles within half a spacing of the lowest one."""
    from .rheology import velocity_gradient
    x = position_m[:, 0]
    inside = np.abs(x - x_centre_m) <= thickness_m / 2
    near = np.abs(x - x_centre_m) <= thickness_m / 2 + h_m
    order = np.concatenate([np.flatnonzero(inside), np.flatnonzero(near & ~inside)])
    n_in = int(inside.sum())
    if n_in == 0:
        return {}
    pos, vel = position_m[order], velocity_m_s[order]
    vol = particle_mass_kg / density[order]
    G = velocity_gradient(pos, vel, vol, n_in, h_m)
    gamma = np.hypot(G[:, 0, 1], G[:, 0, 2])
    u = vel[:n_in, 0] * 100.0
    y, z = pos[:n_in, 1], pos[:n_in, 2]
    mean = float(u.mean())
    k = min(5, n_in)
    nearest = np.argsort((y - y.mean()) ** 2 + (z - z.mean()) ** 2)[:k]
    col = np.floor(y / spacing_m).astype(int)
    zmin = {c: z[col == c].min() for c in np.unique(col)}
    bottom = z <= np.array([zmin[c] for c in col]) + spacing_m / 2
    return {"peak_velocity_cm_s": float(u[nearest].mean()), "peak4_velocity_cm_s": _peak4(u, mean),
            "flow_rate_ml_s": float((vel[:n_in, 0] * vol[:n_in]).sum() / thickness_m * 1e6),
            "bottom_wall_shear_rate_s": float(gamma[bottom].mean()),
            "max_shear_rate_s": float(gamma.max()), "samples": n_in}


class TwinMetrics:
    """The twin's metrics at its output interval (0.25 s), per slice, fed one frame at a time
    (`add`, in time order): rows at the mid-times of consecutive frames (`rows`). The mean
    velocity is the exact interval average from positions (`trajectory.slice_mean_velocity`);
    the other metrics are the mean of the two frames. As a frame consumer it can ride along
    another pass over the frames (`observation.observe_run`'s `tap`): `dcmdt metrics` reads
    each frame once for both."""

    def __init__(self, run_dir: str | Path, segments: tuple[int, ...] = (2, 6, 10),
                 thickness_m: float = 0.008):
        p = trajectory.run_params(run_dir)
        g, n = p.geometry, p.numerics
        self.thickness_m = thickness_m
        self.spacing_m, self.h_m = n.fluid_spacing_m, n.h_m
        self.mass_kg = n.fluid_particle_mass_kg(p.fluid.rho0_kg_m3)
        self.xs = {seg: g.segment_centre_x_m(seg) for seg in segments}
        self.per_frame: dict[int, list] = {seg: [] for seg in segments}
        self.times: list[float] = []
        self.depth: dict[int, list] = {seg: [] for seg in segments}
        self.count: dict[int, list] = {seg: [] for seg in segments}

    def add(self, f) -> None:
        self.times.append(f.time_s)
        for seg, xc in self.xs.items():
            self.per_frame[seg].append(particle_metrics(f.position_m, f.velocity_m_s,
                                                        f.density_kg_m3, xc, self.thickness_m,
                                                        self.spacing_m, self.h_m, self.mass_kg))
            s, c = trajectory.slice_depth_and_count(f.position_m, xc, self.thickness_m)
            self.depth[seg].append(s)
            self.count[seg].append(c)

    def rows(self) -> list[dict]:
        t = np.asarray(self.times)
        rows = []
        for seg in self.xs:
            u = trajectory.interval_mean_velocity(t, np.asarray(self.depth[seg]),
                                                  np.asarray(self.count[seg], dtype=float))
            fr = self.per_frame[seg]
            for k in range(len(t) - 1):
                a, b = fr[k], fr[k + 1]
                row = {"source": "twin", "time_s": round(0.5 * (t[k] + t[k + 1]), 6),
                       "segment": seg, "mean_velocity_cm_s": 100.0 * float(u[k])}
                for key in COLUMNS[4:]:
                    if key in a and key in b:
                        row[key] = 0.5 * (a[key] + b[key])
                rows.append(row)
        return rows


def twin_metrics(run_dir: str | Path, segments: tuple[int, ...] = (2, 6, 10),
                 thickness_m: float = 0.008) -> list[dict]:
    """`TwinMetrics` over every frame of a complete run."""
    acc = TwinMetrics(run_dir, segments, thickness_m)
    for f in trajectory.frames(run_dir):
        acc.add(f)
    return acc.rows()


def scanner_metrics(images: dict[int, dict], voxel_m: float, times_s, source: str,
                    convention: str = "central") -> list[dict]:
    rows = []
    for seg in sorted(images):
        im = images[seg]
        rows += map_metrics(im["velocity_cm_s"].astype(float), im["roi"], voxel_m,
                            np.asarray(times_s)[: im["roi"].shape[0]], seg, source, convention)
    return rows


def _finite_extreme(values: np.ndarray, extreme) -> float:
    """The extreme of the finite values (dry dynamics are NaN); NaN when there are none."""
    finite = values[np.isfinite(values)]
    return float(extreme(finite)) if finite.size else float("nan")


def contraction_summary(table, schedule) -> list[dict]:
    """Per source and segment: the mean bottom-wall shear rate during local contraction (the
    target occlusion of the segment > 0; SPEC 3: the ANOVA's response), its peak, and the
    peak antegrade and backflow mean velocity of the local contraction episode (relaxation
    start to the return to the neutral lumen)."""
    out = []
    for (source, seg), grp in table.groupby(["source", "segment"], sort=True):
        t = grp["time_s"].to_numpy()
        contracting = schedule.target(t, int(seg)) > 1e-9
        episode = schedule.in_episode(t, int(seg))
        gw = grp["bottom_wall_shear_rate_s"].to_numpy()
        v = grp["mean_velocity_cm_s"].to_numpy()
        row = {"source": source, "segment": int(seg),
               "contraction_start_s": float(t[contracting].min()) if contracting.any() else None,
               "contraction_end_s": float(t[contracting].max()) if contracting.any() else None,
               "samples_in_contraction": int(contracting.sum()),
               "mean_bottom_wall_shear_rate_contraction_s":
                   float(np.nanmean(gw[contracting])) if contracting.any() else float("nan"),
               "peak_bottom_wall_shear_rate_s": _finite_extreme(gw, np.max),
               "mean_bottom_wall_shear_rate_between_s":
                   float(np.nanmean(gw[~contracting])) if (~contracting).any() else float("nan"),
               "peak_antegrade_cm_s": _finite_extreme(v[episode], np.max),
               "peak_backflow_cm_s": _finite_extreme(v[episode], np.min)}
        out.append(row)
    return out
