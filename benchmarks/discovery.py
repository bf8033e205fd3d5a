"""Discovery over the single-effect synthetic data sets: confusion table, false discoveries,
parameter errors, TSS before/after, simulator runs and wall time (issue 6).

    python benchmarks/discovery.py --profile test         # data_synthetic/discovery_test/*
    python benchmarks/discovery.py --profile quick        # data_synthetic/discovery_quick/*
    python benchmarks/discovery.py --profile quick --name-only timing_1.0 tilt_10 ...
    python benchmarks/discovery.py --profile quick --stated-truth ...   # + the truth's own TSS

The data sets: data_synthetic/make_discovery_cases.py (four effects at two magnitudes, three
null seeds). Every effect is calibrated unless `--name-only` lists it; `calibrations` counts
those that met dcmdt.discovery_bench.calibration_checks (theta within its tolerance, the TSS's
excess over the noise floor and the held-out chi2's excess over its noise level at least
halved) and those whose TSS itself halved.

Prints JSON; writes reports/<profile>/discovery_benchmark.json and .html (the confusion table).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dcmdt.discovery_bench import score, write_table_page  # noqa: E402
from dcmdt.jsonio import write_json  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default="test")
    ap.add_argument("--cases", nargs="*", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--name-only", nargs="*", default=[], metavar="CASE",
                    help="cases named without calibration runs (`dcmdt discover --name-only`)")
    ap.add_argument("--candidates", default=None, metavar="NAME,NAME",
                    help="only these candidates (`dcmdt discover --candidates`; default all)")
    ap.add_argument("--stated-truth", action="store_true",
                    help="also score each calibrated case's truth at the calibration's seeds "
                         "(its runs cost as many as one calibration point)")
    args = ap.parse_args()
    cases = args.cases or sorted((ROOT / "data_synthetic" / f"discovery_{args.profile}").iterdir())
    out = args.out or ROOT / "results" / args.profile / "discovery_bench"
    t0 = time.time()
    unknown = sorted(set(args.name_only) - {c.name for c in cases})
    if unknown:
        ap.error(f"--name-only {' '.join(unknown)}: not among the cases "
                 f"({', '.join(c.name for c in cases)})")
    library = tuple(args.candidates.split(",")) if args.candidates else None
    result = score(cases, args.profile, out, out / "runs",
                   log=lambda m: print(m, file=sys.stderr, flush=True),
                   name_only=frozenset(args.name_only), library=library,
                   stated_truth=args.stated_truth)
    result.update(benchmark="discovery", profile=args.profile, name_only=sorted(args.name_only),
                  library=list(library) if library else "all",
                  wall_seconds=round(time.time() - t0, 1))
    rep = ROOT / "reports" / args.profile
    write_json(rep / "discovery_benchmark.json", result)
    write_table_page(rep / "discovery_benchmark.html", result,
                     f"Discovery benchmark ({args.profile})",
                     f"<p>{result['wall_seconds']} s; library: {result['library']}; named only: "
                     f"{', '.join(args.name_only) or 'none'}.</p>")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
