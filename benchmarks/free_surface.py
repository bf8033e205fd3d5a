"""The free surface of complete runs (docs/engine.md 7, "A free surface below the level has no
weight"): where the fluid's top sits at rest, how far it falls and rises during the wave, and
how it fills the lumen's cross-section at the wave's start.

The lumen (from the caecum cap to the flexure's weir) is cut into bins of 4 fluid spacings
along the axis. In each bin the top of the fluid is the mean height of the particles within
one spacing of its highest one (frames at the run's output interval). Per run: the top at rest
(the wave's first frame, averaged over the bins past the first, the caecum cap's), and the
lowest and highest change of any such bin's top over the wave; the lumen's fluid's mean height
at the wave's start, how far its outermost particles stand inside the lumen's boundary by
angle around the axis, beside the no-slip drag's reach (`wall_gap_by_angle`: beyond the reach
the fluid next to the wall slips), and how far the fluid stands off the lumen's side wall, by
height (`side_standoff`; its mean over the bands above the fluid's mean height and over those
below: a weightless fluid, the fixed level's, is not pressed out to the side walls, and the
same mass then stands taller; the lattice's layers put about 1-2 mm into any band's figure
at 2.35 mm), and the pair forces' pressure p - p_h by layer from the top
(`pair_pressure_by_layer`: zero for a weightless fluid; about rho0 g x a spacing where the top
layer keeps its weight; with `hydrostatic_level: traction` without the clip at the level).

    python benchmarks/free_surface.py RUN_DIR [RUN_DIR ...]

Prints JSON.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dcmdt import geometry as geo  # noqa: E402
from dcmdt import lammps_input, trajectory  # noqa: E402
from dcmdt.analysis import complete_runs_from_argv  # noqa: E402


def tops(position_m: np.ndarray, edges: np.ndarray, layer_m: float) -> np.ndarray:
    """Mean height of each axial bin's top layer (NaN where the bin holds under 5 particles)."""
    x, z = position_m[:, 0], position_m[:, 2]
    out = np.full(len(edges) - 1, np.nan)
    for b, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        zz = z[(x >= lo) & (x < hi)]
        if zz.size >= 5:
            out[b] = zz[zz >= zz.max() - layer_m].mean()
    return out


def side_standoff(position_m: np.ndarray, edges: np.ndarray, s: float, R: float,
                  z_top: float) -> tuple[np.ndarray, np.ndarray]:
    """How far the fluid stands off the lumen's side wall, by height: bands of one spacing from
    the lumen's floor up to the top layer; in each axial bin and band, the lumen circle's
    half-width at the band's edge nearer the axis minus the fluid's half-width there (the mean
    of its largest y and of minus its smallest); the mean over the bins holding particles in
    the band. Returns the bands' centres and their standoffs (m); a negative standoff is fluid
    reaching past R (the wall's soft layer)."""
    x, y, z = position_m.T
    bands = np.arange(-R, z_top + 0.5 * s, s)
    centres, standoff = [], []
    for z0, z1 in zip(bands[:-1], bands[1:]):
        edge = 0.0 if z0 < 0.0 < z1 else min(z0 * z0, z1 * z1)
        circle = np.sqrt(max(R * R - edge, 0.0))
        gaps = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            yy = y[(x >= lo) & (x < hi) & (z >= z0) & (z < z1)]
            if yy.size >= 2:
                gaps.append(circle - 0.5 * (yy.max() - yy.min()))
        if gaps:
            centres.append(0.5 * (z0 + z1))
            standoff.append(float(np.mean(gaps)))
    return np.array(centres), np.array(standoff)


def wall_gap_by_angle(position_m: np.ndarray, edges: np.ndarray, R: float,
                      sector_deg: float = 30.0) -> dict[int, float]:
    """How far the fluid's outermost particles stand inside the lumen's boundary R, by angle
    around the axis (0 at the bottom, positive towards +y): in sectors of `sector_deg` centred
    on multiples of it from -90 to +90 degrees, per axial bin the boundary's radius less the
    largest particle radius sqrt(y^2 + z^2) there, averaged over the bins holding particles in
    the sector (m; NaN where none does). Beside the no-slip drag's reach, 3/4 of a spacing
    inside R (wall particles at R + rc - s/2, reach rc + s/4), it says whether the fluid next
    to the wall is within the drag (docs/engine.md 7, "The fluid's contact with the wall")."""
    x, y, z = position_m.T
    r = np.hypot(y, z)
    angle = np.degrees(np.arctan2(y, -z))
    out = {}
    for centre in np.arange(-90.0, 90.0 + 1e-9, sector_deg):
        in_sector = np.abs(angle - centre) < 0.5 * sector_deg
        gaps = [R - r[q].max() for lo, hi in zip(edges[:-1], edges[1:])
                if (q := in_sector & (x >= lo) & (x < hi)).any()]
        out[int(round(centre))] = float(np.mean(gaps)) if gaps else float("nan")
    return out


def pair_pressure_by_layer(p, position_m: np.ndarray, rho: np.ndarray, edges: np.ndarray,
                           layers: int = 8) -> list[float]:
    """The pair forces' pressure p - p_h (Pa) of the fluid at rest, by layer of one spacing
    down from each axial bin's highest particle, averaged over the bins: the Tait pressure of
    the summation density less the hydrostatic state below the subtraction's level, the fixed
    one (the initial free surface) or the surface one (`lammps_input.surface_level`, bins from
    the weir); with the traction, the fixed level without the clip (from the wave's start,
    when its rest state is frozen); with `rest_density: uniform` the Tait pressure itself."""
    n, rho0, s = p.numerics, p.fluid.rho0_kg_m3, p.numerics.fluid_spacing_m
    height = geo.fluid_height(position_m, p.fluid.gravity_direction)
    x = position_m[:, 0]
    clip = 0.0
    if not n.hydrostatic_subtraction or n.rest_density == "uniform":
        level = np.full(len(x), -np.inf)                 # the pair forces take p itself
    elif n.hydrostatic_level == "surface":
        b_len = lammps_input.SURFACE_BIN_OVER_SPACING * s
        weir = p.geometry.weir_x_m
        kbreak = int(np.ceil((weir - x.min()) / b_len)) + 1
        nbins = kbreak + int(np.ceil(max(x.max() - weir, 0.0) / b_len)) + 1
        level, _ = lammps_input.surface_level(x, height, rho, rho0, s, weir - kbreak * b_len,
                                              nbins, kbreak)
    else:
        clip = -np.inf if n.hydrostatic_level == "traction" else 0.0
        level = np.full(len(x), geo.build(p.geometry, n, p.fluid.volume_ml,
                                          p.run.initial_jitter_over_spacing, p.run.seed,
                                          p.fluid.gravity_direction).fluid_level_z_m)
    B = n.c0_m_s ** 2 * rho0 / 7.0
    pair = B * ((rho / rho0) ** 7 - 1.0) - rho0 * p.fluid.gravity_m_s2 * np.maximum(
        level - height, clip)
    sums, counts = np.zeros(layers), np.zeros(layers)
    for lo, hi in zip(edges[:-1], edges[1:]):
        in_bin = (x >= lo) & (x < hi)
        if in_bin.sum() < 5:
            continue
        k = np.floor((height[in_bin].max() - height[in_bin]) / s).astype(int)
        keep = k < layers
        np.add.at(sums, k[keep], pair[in_bin][keep])
        np.add.at(counts, k[keep], 1.0)
    return [round(float(v), 1) for v in sums / np.maximum(counts, 1.0)]


def surface(run_dir: Path) -> dict:
    """The run's free-surface figures (module docstring)."""
    meta = json.loads((run_dir / "run.json").read_text())
    p = trajectory.run_params(run_dir)
    s, R, weir = p.numerics.fluid_spacing_m, p.geometry.lumen_radius_m, p.geometry.weir_x_m
    edges = np.arange(0.0, weir + 1e-9, 4 * s)
    series, first = [], None
    for f in trajectory.frames(run_dir):
        series.append(tops(f.position_m, edges, s))
        if first is None:
            first = f
    top = np.array(series)
    change = (top - top[0])[:, 1:]                      # bins past the caecum cap's
    z_top = float(np.nanmean(top[0, 1:]))
    lumen = first.position_m[:, 0] < weir
    mean_z = float(first.position_m[lumen, 2].mean())
    band_z, gap = side_standoff(first.position_m[lumen], edges[1:], s, R, z_top)
    upper = band_z > mean_z
    wall_gap = wall_gap_by_angle(first.position_m[lumen], edges[1:], R)
    return {"run": str(run_dir), "c0_m_s": p.numerics.c0_m_s,
            "hydrostatic_level": p.numerics.hydrostatic_level, "seed": p.run.seed,
            "top_at_rest_mm": round(z_top * 1e3, 2),
            "top_lowest_change_mm": round(float(np.nanmin(change)) * 1e3, 2),
            "top_highest_change_mm": round(float(np.nanmax(change)) * 1e3, 2),
            "fluid_mean_height_mm": round(mean_z * 1e3, 2),
            "side_standoff_upper_mm": round(float(gap[upper].mean()) * 1e3, 2),
            "side_standoff_lower_mm": round(float(gap[~upper].mean()) * 1e3, 2),
            "side_standoff_by_height_mm": {f"{zc * 1e3:.1f}": round(float(g) * 1e3, 2)
                                           for zc, g in zip(band_z, gap)},
            "wall_gap_by_angle_mm": {str(a): round(g * 1e3, 2) for a, g in wall_gap.items()},
            "drag_reach_inside_boundary_mm": round(
                (p.numerics.wall_friction_cutoff_m - p.numerics.wall_cutoff_m + 0.5 * s) * 1e3, 2),
            "pair_pressure_by_layer_pa": pair_pressure_by_layer(
                p, first.position_m[lumen], first.density_kg_m3[lumen], edges[1:]),
            "max_density_deviation": meta.get("max_density_deviation")}


def main() -> None:
    runs = complete_runs_from_argv(sys.argv[1:], "free_surface", __doc__)
    print(json.dumps({"benchmark": "free_surface", "runs": [surface(r) for r in runs]},
                     indent=2))


if __name__ == "__main__":
    main()
