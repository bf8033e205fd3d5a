"""Segment 6's backflow peak against the fluid's viscosity (issue 2, item 5: "HIVIS gives a
smaller backflow peak than LOVIS"): what the twin's backflow does as the viscosity alone
changes, on seed ensembles.

The runs are `flow_quick.py`'s LOVIS/slow case (quick, fill 0.6, 48 s of slow wave, 2 ranks),
the LOVIS fluid with its Morris coefficient set to each value of `--coefficients` (Pa s; the
wall drag scales with it, docs/engine.md 3), so that nothing but the viscosity changes between
them (HIVIS differs from LOVIS also by 0.3 % in density). `--set` items go to every run first
(a numerics set to measure, e.g. the former default: `--set
numerics.consistent.h_over_spacing=2.4 --set numerics.consistent.hydrostatic_subtraction=false`
with its coefficients); the coefficient
is set after them. Seeds: `run.seed` + 0 .. N - 1, as `flow_quick.py --seeds N`, so the
coefficient that equals a flow_quick case gives the same runs.

    python benchmarks/backflow_viscosity.py --coefficients 0.0182,0.24 --seeds 3 \\
        [--set KEY=VALUE ...] [--out DIR]        # DIR keeps the runs; a rerun reuses them

Prints JSON: per coefficient the backflow and antegrade peaks of every seed, their mean and
standard error, the runs' largest density deviation and wall seconds; and the mean backflow's
change from each coefficient to the next in standard errors. Measured 2026-12-22 with the
numerics that are the default since that day (docs/engine.md 6e, then given by `--set`):
18.2 -> 240 mPa s moves the backflow by
0.7 SE (-0.465 -> -0.482 cm/s) and the antegrade peak by +24 %.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import flow_quick  # noqa: E402  (its runner, parameters and segment-6 peaks)

from dcmdt.config import ConfigError  # noqa: E402


def _coefficient_set(c: float) -> str:
    return f"numerics.consistent.morris_viscosity_pa_s={{LOVIS: {c:g}, HIVIS: {c:g}}}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--coefficients", required=True,
                    help="comma-separated Morris coefficients of the LOVIS fluid (Pa s)")
    ap.add_argument("--seeds", type=int, default=3, help="runs per coefficient")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a config key for every run, as `dcmdt simulate --set`")
    ap.add_argument("--out", type=Path, default=None,
                    help="directory of the runs (kept; complete runs are reused)")
    args = ap.parse_args(argv)
    try:
        coeffs = [float(v) for v in args.coefficients.split(",")]
    except ValueError:
        coeffs = []
    if not coeffs or min(coeffs) <= 0:
        ap.error(f"argument --coefficients has value {args.coefficients!r}; allowed: "
                 "comma-separated numbers > 0 (Pa s)")
    if args.seeds < 1:
        ap.error(f"argument --seeds has value {args.seeds}; allowed: an integer >= 1")
    out = args.out or Path(tempfile.mkdtemp(prefix="backflow_viscosity_"))
    rows, t0 = [], time.perf_counter()
    for c in coeffs:
        flow_quick.SETS[:] = [*args.set, _coefficient_set(c)]
        try:                            # a bad --set stops here, before any run
            flow_quick._params("slow")
        except ConfigError as exc:
            ap.error(str(exc))
        d = out / f"morris_{c:g}"
        d.mkdir(parents=True, exist_ok=True)
        wall = [flow_quick._run(d, "LOVIS_slow", k) for k in range(args.seeds)]
        peaks = [flow_quick._segment6(d, "LOVIS_slow", k) for k in range(args.seeds)]
        dens = [json.loads((flow_quick._seed_dir(d, "LOVIS_slow", k) / "run.json").read_text())
                ["max_density_deviation"] for k in range(args.seeds)]
        back = [p["segment_6_peak_backflow_cm_s"] for p in peaks]
        ante = [p["segment_6_peak_antegrade_cm_s"] for p in peaks]
        (mb, sb), (ma, sa) = flow_quick.mean_se(back), flow_quick.mean_se(ante)
        rows.append({"morris_pa_s": c, "backflow_cm_s": [round(v, 4) for v in back],
                     "backflow_mean": round(mb, 4), "backflow_se": round(sb, 4),
                     "antegrade_cm_s": [round(v, 4) for v in ante],
                     "antegrade_mean": round(ma, 4), "antegrade_se": round(sa, 4),
                     "max_density_deviation": round(max(dens), 5), "run_wall_s": wall})
    steps = [{"from": a["morris_pa_s"], "to": b["morris_pa_s"],
              "backflow_change_in_se": round((b["backflow_mean"] - a["backflow_mean"])
                                             / float(np.hypot(a["backflow_se"], b["backflow_se"])), 2)}
             for a, b in zip(rows, rows[1:])]
    print(json.dumps({"benchmark": "backflow_viscosity", "sets": args.set, "seeds": args.seeds,
                      "runs_dir": str(out), "rows": rows, "steps": steps,
                      "wall_s": round(time.perf_counter() - t0, 1)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
