"""Discovery over the single-effect synthetic data sets: confusion table, false discoveries,
parameter errors, TSS before/after, simulator runs and wall time (issue 6).

    python benchmarks/discovery.py --profile test         # data_synthetic/discovery_test/*
    python benchmarks/discovery.py --profile quick        # data_synthetic/discovery_quick/*
    python benchmarks/discovery.py --profile quick --name-only timing_1.0 tilt_10 ...

The data sets: data_synthetic/make_discovery_cases.py (four effects at two magnitudes, three
null seeds). Every effect is calibrated unless `--name-only` lists it; `calibrations` counts
those that met dcmdt.discovery_bench.calibration_checks (theta within its tolerance, the TSS's
excess over the noise floor and the held-out chi2's excess over its noise level at least
halved) and those whose TSS itself halved.

Prints JSON; writes reports/<profile>/discovery_benchmark.json and .html (the confusion table).
"""
from __future__ import annotations

import argparse
import html
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dcmdt.discovery_bench import MET_CRITERIA, score  # noqa: E402
from dcmdt.jsonio import write_json  # noqa: E402


def _met(row: dict) -> str:
    c = row["calibration_checks"]
    if c is None:
        return "—"
    missed = [k for k in MET_CRITERIA if not c[k]]
    return "yes" if c["met"] else "no: " + ", ".join(missed)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default="test")
    ap.add_argument("--cases", nargs="*", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--name-only", nargs="*", default=[], metavar="CASE",
                    help="cases named without calibration runs (`dcmdt discover --name-only`)")
    ap.add_argument("--candidates", default=None, metavar="NAME,NAME",
                    help="only these candidates (`dcmdt discover --candidates`; default all)")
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
                   name_only=frozenset(args.name_only), library=library)
    result.update(benchmark="discovery", profile=args.profile, name_only=sorted(args.name_only),
                  library=list(library) if library else "all",
                  wall_seconds=round(time.time() - t0, 1))
    rep = ROOT / "reports" / args.profile
    write_json(rep / "discovery_benchmark.json", result)
    labels = list(result["confusion"])
    rows = "".join(f"<tr><th>{html.escape(t)}</th>"
                   + "".join(f"<td>{result['confusion'][t][n]}</td>" for n in labels) + "</tr>"
                   for t in labels)
    cases_rows = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(r[k]))}</td>" for k in
                         ("case", "true_effect", "true_theta", "named", "theta", "tss_before",
                          "tss_after", "tss_reduction", "tss_noise_floor", "tss_excess_reduction",
                          "chi2_before_held_out", "chi2_after_held_out", "simulator_runs",
                          "wall_seconds"))
        + f"<td>{_met(r)}</td></tr>" for r in result["cases"])
    cal = result["calibrations"]
    (rep / "discovery_benchmark.html").write_text(
        "<html><head><meta charset='utf-8'><title>dcmdt discovery benchmark</title></head><body>"
        f"<h1>Discovery benchmark ({html.escape(args.profile)})</h1>"
        f"<p>{result['correct']} of {result['total']} named correctly; false-discovery rate on "
        f"{result['null_cases']} null cases: {result['false_discovery_rate']}; "
        f"{result['wall_seconds']} s. Calibrations meeting their tolerance with the gap closed "
        f"(the TSS's excess over the noise floor and the held-out χ²'s over its noise level, "
        f"n × φ, halved): {cal['met']} of "
        f"{cal['checked']}; TSS itself halved: {cal['tss_halved']} of {cal['checked']}.</p>"
        "<h2>Confusion table (rows: true effect, columns: named effect)</h2><table border=1>"
        "<tr><th></th>" + "".join(f"<th>{html.escape(n)}</th>" for n in labels) + "</tr>"
        + rows + "</table><h2>Cases</h2><table border=1><tr>"
        + "".join(f"<th>{k}</th>" for k in ("case", "true", "true theta", "named", "theta",
                                            "TSS before", "TSS after", "reduction", "TSS noise floor",
                                            "excess over the floor closed", "χ² held out before",
                                            "χ² after", "runs", "wall s",
                                            "calibration met"))
        + "</tr>" + cases_rows + "</table></body></html>")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
