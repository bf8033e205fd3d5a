"""Where the wall's displaced volume goes, in complete runs (issue 2: why the flow moves with c0).

A contracting segment pushes fluid through the slices or compresses it. For each run given,
one pass over its frames measures both: the fluid's total volume sum(m / rho) over the wave
(its range and its rate of change, mL and mL/s) against the volume flux through the slices of
segments 2 and 6 (`metrics.TwinMetrics`' flow_rate_ml_s, smoothed over PEAK_WINDOW_S as the
velocity peaks are; its antegrade and backflow peaks in the segment's episode, mL/s) and the
mean particle count of each slice in the episode (the wetted cross-section's proxy), with the
achieved occlusion's peak (wall_displacement.csv). The runs are grouped by their c0: per group
the mean of each figure.

    python benchmarks/volume_budget.py DIR/consistent_None_seed* DIR/consistent_c0_7_None_seed*

(DIR: a `numerics_study.py --keep DIR`.) Prints JSON.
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
from dcmdt.metrics import TwinMetrics, smoothed  # noqa: E402
from dcmdt.motility import schedule_for  # noqa: E402

SEGMENTS = (2, 6)


def budget(run_dir: Path) -> dict:
    """The run's volume budget (module docstring)."""
    meta = json.loads((run_dir / "run.json").read_text())
    p = trajectory.run_params(run_dir)
    mass = p.numerics.fluid_particle_mass_kg(p.fluid.rho0_kg_m3)
    slices = TwinMetrics(run_dir, SEGMENTS)
    t, vol = [], []
    for f in trajectory.frames(run_dir):
        slices.add(f)
        t.append(f.time_s)
        vol.append(float((mass / f.density_kg_m3).sum()) * 1e6)
    t, vol = np.asarray(t), np.asarray(vol)
    rate = np.abs(np.diff(vol) / np.diff(t))
    row = {"run": run_dir.name, "c0_m_s": p.numerics.c0_m_s, "seed": meta.get("seed"),
           "fluid_volume_ml": round(float(vol[0]), 3),
           "volume_change_range_ml": round(float(vol.max() - vol.min()), 4),
           "volume_rate_max_ml_s": round(float(rate.max()), 4),
           "volume_rate_median_ml_s": round(float(np.median(rate)), 4)}
    sch = schedule_for(p.motility, p.geometry)
    rows = slices.rows()
    wd = np.genfromtxt(run_dir / "wall_displacement.csv", delimiter=",", names=True)
    for seg in SEGMENTS:
        mine = [r for r in rows if r["segment"] == seg]
        ts = np.array([r["time_s"] for r in mine])
        q = smoothed(ts, np.array([r["flow_rate_ml_s"] for r in mine]))
        n = np.array([r["samples"] for r in mine], dtype=float)
        ep = sch.in_episode(ts, seg)
        row[f"segment_{seg}_flow_antegrade_ml_s"] = round(float(q[ep].max()), 3)
        row[f"segment_{seg}_flow_backflow_ml_s"] = round(float(q[ep].min()), 3)
        row[f"segment_{seg}_mean_particles_in_slice"] = round(float(n[ep].mean()), 1)
        row[f"segment_{seg}_achieved_occlusion_max"] = round(
            float(wd["occlusion"][wd["segment"] == seg].max()), 4)
    return row


def main() -> None:
    runs = complete_runs_from_argv(sys.argv[1:], "volume_budget", __doc__)
    rows = []
    for r in runs:
        rows.append(budget(r))
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    groups: dict[float, list[dict]] = {}
    for r in rows:
        groups.setdefault(r["c0_m_s"], []).append(r)
    keys = [k for k in rows[0] if k not in ("run", "c0_m_s", "seed")]
    summary = [{"c0_m_s": c0, "runs": len(g),
                **{k: round(float(np.mean([r[k] for r in g])), 4) for k in keys}}
               for c0, g in sorted(groups.items())]
    print(json.dumps({"benchmark": "volume_budget", "runs": rows, "summary": summary}, indent=2))


if __name__ == "__main__":
    main()
