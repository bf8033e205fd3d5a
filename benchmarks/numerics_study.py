"""Numerics study: the paper's numerics at c0 = 0.1, 0.3, 1, 3 m/s (everything else as in the
paper set: summation density, Monaghan alpha from nu = alpha h c0 / 10, dt = 5e-4 s), and the
default (consistent) numerics, on one design point. Prints JSON: per case the peak antegrade
and backflow slice-mean velocities at segments 2 and 6 (3-frame smoothing), the density
deviation and the cost. It tells how far the paper's numerics are from converged.
`--variant` adds consistent-numerics cases for the convergence check (doubling c0, halving dt).

    python benchmarks/numerics_study.py --speed fast            # quick profile, LOVIS, 0.6
    python benchmarks/numerics_study.py --speed fast --c0 "" \
        --variant c0x2:numerics.consistent.c0_m_s=10 --variant dt_half:numerics.consistent.cfl=0.125
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dcmdt.config import load_config, resolve  # noqa: E402
from dcmdt.metrics import slice_velocity_peaks  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speed", default="fast")
    ap.add_argument("--fluid", default="LOVIS")
    ap.add_argument("--c0", default="0.1,0.3,1,3")
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--variant", action="append", default=[], metavar="NAME:KEY=V[;KEY=V]",
                    help="extra consistent-numerics cases, e.g. "
                         "'c0x2:numerics.consistent.c0_m_s=10' (convergence checks)")
    args = ap.parse_args()
    cases = [("paper", float(c), []) for c in args.c0.split(",") if c] + [("consistent", None, [])]
    for v in args.variant:
        name, _, sets = v.partition(":")
        cases.append((f"consistent:{name}", None, sets.split(";")))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for numerics, c0, sets in cases:
            out = Path(tmp) / f"{numerics.replace(':', '_')}_{c0}"
            cmd = [sys.executable, "-m", "dcmdt.cli", "simulate", "--quiet", "--profile", "quick",
                   "--numerics", numerics.split(":")[0], "--speed", args.speed,
                   "--fluid", args.fluid, "--ranks", str(args.ranks), "--out", str(out)]
            if c0 is not None:
                cmd += ["--set", f"numerics.paper.c0_m_s={c0}"]
            for item in sets:
                cmd += ["--set", item]
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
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
                p = resolve(load_config("quick", {"run": {"speed": args.speed}}))
                row.update(slice_velocity_peaks(out, p))
            results.append(row)
            print(json.dumps(row), file=sys.stderr, flush=True)
    print(json.dumps({"benchmark": "numerics_study", "speed": args.speed, "fluid": args.fluid,
                      "fill": 0.6, "profile": "quick", "cases": results}, indent=2))


if __name__ == "__main__":
    main()
