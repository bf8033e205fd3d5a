"""Numerics study: the paper's numerics at c0 = 0.1, 0.3, 1, 3 m/s (everything else as in the
paper set: summation density, Monaghan alpha from nu = alpha h c0 / 10, dt = 5e-4 s), and the
default (consistent) numerics, on one design point. Prints JSON: per case the peak antegrade
and backflow slice-mean velocities at segments 2 and 6 (interval-averaged, smoothed over 1 s),
the peak bottom-wall shear rate there and its mean during the local contraction (the
workflow's definitions, from the particles), the density deviation and the cost. It tells how far the paper's numerics are from converged.
`--variant` adds consistent-numerics cases for the convergence check (doubling c0, halving dt);
`--seeds` runs every case from several seeded perturbed starts (`run.seed`), so that a change
of the numerics can be told from the run-to-run spread of the peaks; `--keep DIR --reuse`
analyses the complete runs a former invocation left in DIR (a further variant beside them).

    python benchmarks/numerics_study.py --speed fast            # quick profile, LOVIS, 0.6
    python benchmarks/numerics_study.py --speed fast --c0 "" \
        --variant c0x2:numerics.consistent.c0_m_s=10 --variant dt_half:numerics.consistent.cfl=0.15 \
        --seeds 1,2,3 --duration 24
    python benchmarks/numerics_study.py ... --set KEY=VALUE    # every case with that key
    python benchmarks/numerics_study.py --profile paper ...    # the paper's resolution
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dcmdt.config import ConfigError, load_config, resolve, with_sets  # noqa: E402
from dcmdt.metrics import slice_velocity_peaks, wall_shear_peaks  # noqa: E402
from dcmdt.trajectory import run_params  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default="quick", choices=("test", "quick", "paper"),
                    help="resolution profile of every case (default quick)")
    ap.add_argument("--speed", default="fast")
    ap.add_argument("--fluid", default="LOVIS")
    ap.add_argument("--c0", default="0.1,0.3,1,3")
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--seeds", default="", help="comma-separated run.seed values (default: config)")
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated seconds (default: the whole wave); 24 covers segment 6 "
                         "of the fast wave")
    ap.add_argument("--keep", default=None, help="keep the run directories under this folder")
    ap.add_argument("--reuse", action="store_true",
                    help="with --keep: analyse a complete run already there instead of running "
                         "it again (a case's directory is named by its numerics, c0, variant "
                         "and seed: give the same --set and --duration as the run that made it)")
    ap.add_argument("--variant", action="append", default=[], metavar="NAME:KEY=V[;KEY=V]",
                    help="extra consistent-numerics cases, e.g. "
                         "'c0x2:numerics.consistent.c0_m_s=10' (convergence checks)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a config key for every case, before a variant's own (the numerics "
                         "set to study, e.g. the former default of docs/engine.md 6e)")
    args = ap.parse_args()
    if args.reuse and not args.keep:
        ap.error("--reuse needs --keep (the folder of the runs to reuse)")
    for v in [None, *args.variant]:    # a bad key stops here, before any run
        extra = v.partition(":")[2].split(";") if v else []
        try:
            resolve(load_config(args.profile, with_sets({}, [*args.set, *extra])))
        except ConfigError as exc:
            ap.error(str(exc))
    cases = [("paper", float(c), []) for c in args.c0.split(",") if c] + [("consistent", None, [])]
    for v in args.variant:
        name, _, sets = v.partition(":")
        cases.append((f"consistent:{name}", None, sets.split(";")))
    seeds = [int(x) for x in args.seeds.split(",") if x] or [None]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(args.keep) if args.keep else Path(tmp)
        for (numerics, c0, sets), seed in [(c, s) for c in cases for s in seeds]:
            out = base / f"{numerics.replace(':', '_')}_{c0}_seed{seed}"
            cmd = [sys.executable, "-m", "dcmdt.cli", "simulate", "--quiet",
                   "--profile", args.profile,
                   "--numerics", numerics.split(":")[0], "--speed", args.speed,
                   "--fluid", args.fluid, "--ranks", str(args.ranks), "--out", str(out)]
            if c0 is not None:
                cmd += ["--set", f"numerics.paper.c0_m_s={c0}"]
            if seed is not None:
                cmd += ["--set", f"run.seed={seed}"]
            if args.duration:
                cmd += ["--duration", str(args.duration)]
            for item in (*args.set, *sets):
                cmd += ["--set", item]
            read = lambda: (json.loads((out / "run.json").read_text())
                            if (out / "run.json").exists() else {})
            done = args.reuse and read().get("status") == "complete"
            stderr = "" if done else subprocess.run(cmd, cwd=ROOT, capture_output=True,
                                                    text=True).stderr
            meta = read()
            row = {"numerics": numerics, "c0_m_s": c0 if c0 is not None else
                   meta.get("parameters", {}).get("numerics", {}).get("c0_m_s"),
                   "seed": meta.get("seed", seed), "status": meta.get("status", stderr[-300:]),
                   "reused": done}
            if meta:
                row.update(max_density_deviation=meta.get("max_density_deviation"),
                           density_deviation_p999=meta.get("density_deviation_p999"),
                           wall_seconds=meta.get("wall_seconds"),
                           failure=meta.get("failure"))
            if meta.get("status") == "complete":
                p = run_params(out)
                row.update(slice_velocity_peaks(out, p))
                row.update(wall_shear_peaks(out, p))
            results.append(row)
            print(json.dumps(row), file=sys.stderr, flush=True)
    print(json.dumps({"benchmark": "numerics_study", "speed": args.speed, "fluid": args.fluid,
                      "fill": 0.6, "profile": args.profile, "cases": results,
                      "summary": summarise(results)}, indent=2))


def summarise(results: list[dict]) -> list[dict]:
    """Per case: mean and sample standard deviation of each peak over the seeds, and the change
    of the mean against the default (consistent) case, in % and in units of the standard error
    of that difference."""
    keys = sorted({k for r in results for k in r if k.startswith("segment_")})
    by_case: dict[tuple, list[dict]] = {}
    for r in results:
        if r.get("status") == "complete":
            by_case.setdefault((r["numerics"], r["c0_m_s"]), []).append(r)
    stats = {}
    for case, rows in by_case.items():
        stats[case] = {k: (float(np.mean([r[k] for r in rows])),
                           float(np.std([r[k] for r in rows], ddof=1)) if len(rows) > 1 else None,
                           len(rows)) for k in keys}
    ref = next((c for c in stats if c[0] == "consistent"), None)
    out = []
    for case, st in stats.items():
        row = {"numerics": case[0], "c0_m_s": case[1], "runs": st[keys[0]][2] if keys else 0}
        for k, (m, sd, n) in st.items():
            row[k] = {"mean": round(m, 3), "sd": None if sd is None else round(sd, 3)}
            if ref and case != ref:
                m0, sd0, n0 = stats[ref][k]
                row[k]["change_pct"] = round(100 * (m - m0) / abs(m0), 1) if m0 else None
                if sd is not None and sd0 is not None:
                    se = math.sqrt(sd ** 2 / n + sd0 ** 2 / n0)
                    row[k]["change_in_se"] = round((m - m0) / se, 2) if se > 0 else None
        out.append(row)
    return out


if __name__ == "__main__":
    main()
