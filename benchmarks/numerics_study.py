"""Numerics study: the paper's numerics at c0 = 0.1, 0.3, 1, 3 m/s (everything else as in the
paper set: summation density, Monaghan alpha from nu = alpha h c0 / 10, dt = 5e-4 s), and the
default (consistent) numerics, on one design point. Prints JSON: per case the peak antegrade
and backflow slice-mean velocities at segments 2 and 6 (3-frame smoothing), the density
deviation and the cost. It tells how far the paper's numerics are from converged.

    python benchmarks/numerics_study.py --speed fast            # quick profile, LOVIS, 0.6
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dcmdt import trajectory  # noqa: E402
from dcmdt.config import load_config, resolve  # noqa: E402
from dcmdt.motility import schedule_for  # noqa: E402


def case_metrics(run: Path, speed: str) -> dict:
    p = resolve(load_config("quick", {"run": {"speed": speed}}))
    sch = schedule_for(p.motility, p.geometry)
    out = {}
    for seg in (2, 6):
        t, v = trajectory.slice_mean_velocity(run, p.geometry.segment_centre_x_m(seg))
        v = np.convolve(v, np.ones(3) / 3, mode="same")
        ev = sch.events(seg)
        window = (t > ev["relaxed_s"] - 5) & (t < ev["contracted_s"] + 2)
        out[f"segment_{seg}_peak_antegrade_cm_s"] = round(100 * float(v[window].max()), 3)
        out[f"segment_{seg}_peak_backflow_cm_s"] = round(100 * float(v[window].min()), 3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speed", default="fast")
    ap.add_argument("--fluid", default="LOVIS")
    ap.add_argument("--c0", default="0.1,0.3,1,3")
    ap.add_argument("--ranks", type=int, default=2)
    args = ap.parse_args()
    cases = [("paper", float(c)) for c in args.c0.split(",")] + [("consistent", None)]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for numerics, c0 in cases:
            out = Path(tmp) / f"{numerics}_{c0}"
            cmd = [sys.executable, "-m", "dcmdt.cli", "simulate", "--quiet", "--profile", "quick",
                   "--numerics", numerics, "--speed", args.speed, "--fluid", args.fluid,
                   "--ranks", str(args.ranks), "--out", str(out)]
            env_override = []
            if c0 is not None:
                cmd += ["--set", f"numerics.paper.c0_m_s={c0}"]
            proc = subprocess.run(cmd + env_override, cwd=ROOT, capture_output=True, text=True)
            meta = json.loads((out / "run.json").read_text()) if (out / "run.json").exists() else {}
            row = {"numerics": numerics, "c0_m_s": c0 if c0 is not None else
                   meta.get("parameters", {}).get("numerics", {}).get("c0_m_s"),
                   "status": meta.get("status", proc.stderr[-300:])}
            if meta:
                row.update(max_density_deviation=meta.get("max_density_deviation"),
                           density_deviation_p999=meta.get("density_deviation_p999"),
                           wall_seconds=meta.get("wall_seconds"),
                           failure=meta.get("failure"))
            if meta.get("status") == "complete":
                row.update(case_metrics(out, args.speed))
            results.append(row)
            print(json.dumps(row), file=sys.stderr, flush=True)
    print(json.dumps({"benchmark": "numerics_study", "speed": args.speed, "fluid": args.fluid,
                      "fill": 0.6, "profile": "quick", "cases": results}, indent=2))


if __name__ == "__main__":
    main()
