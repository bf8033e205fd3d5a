"""The free surface of complete runs (docs/engine.md 7, "A free surface below the level has no
weight"): where the fluid's top sits at rest and how far it falls and rises during the wave,
and the fluid's number density by height at the wave's start.

The lumen (from the caecum cap to the flexure's weir) is cut into bins of 4 fluid spacings
along the axis. In each bin the top of the fluid is the mean height of the particles within
one spacing of its highest one (frames at the run's output interval). Per run: the top at rest
(the wave's first frame, averaged over the bins past the first, the caecum cap's), and the
lowest and highest change of any such bin's top over the wave; the lumen's fluid's mean height
at the wave's start and the cross-section a uniform fill of the lumen's circle with that mean
height would wet (the same mass in a smaller one is a more compacted fluid).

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

from dcmdt import trajectory  # noqa: E402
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


def wetted_area(mean_height_m: float, R: float) -> float:
    """The cross-section of a circle of radius R filled uniformly to the level whose fluid has
    this mean height (bisection on the level; the haustra and the weir are left out)."""
    z = np.linspace(-R, R, 4001)
    width = 2.0 * np.sqrt(np.maximum(R * R - z * z, 0.0))
    area = np.concatenate([[0.0], np.cumsum(0.5 * (width[1:] + width[:-1]) * np.diff(z))])
    moment = np.concatenate([[0.0], np.cumsum(0.5 * (width[1:] * z[1:] + width[:-1] * z[:-1])
                                              * np.diff(z))])
    with np.errstate(invalid="ignore", divide="ignore"):
        centroid = moment / area
    k = int(np.clip(np.searchsorted(centroid[1:], mean_height_m) + 1, 1, len(z) - 1))
    return float(area[k])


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
    return {"run": str(run_dir), "c0_m_s": p.numerics.c0_m_s,
            "hydrostatic_level": p.numerics.hydrostatic_level, "seed": p.run.seed,
            "top_at_rest_mm": round(z_top * 1e3, 2),
            "top_lowest_change_mm": round(float(np.nanmin(change)) * 1e3, 2),
            "top_highest_change_mm": round(float(np.nanmax(change)) * 1e3, 2),
            "fluid_mean_height_mm": round(mean_z * 1e3, 2),
            "wetted_area_equivalent_mm2": round(wetted_area(mean_z, R) * 1e6, 1),
            "max_density_deviation": meta.get("max_density_deviation")}


def main() -> None:
    runs = complete_runs_from_argv(sys.argv[1:], "free_surface", __doc__)
    print(json.dumps({"benchmark": "free_surface", "runs": [surface(r) for r in runs]},
                     indent=2))


if __name__ == "__main__":
    main()
