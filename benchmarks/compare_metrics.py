"""What a change of the twin does to the validation study: two `validation_metrics.json` of the
same profile (a reference, e.g. the committed golden, and a variant) side by side. Prints JSON:
per twin metric its range in each and the median variant / reference ratio over the design
points and slices, the twin's ANOVA effects and p-values, and the twin's USP II equivalents.

    python benchmarks/compare_metrics.py tests/golden/quick/validation_metrics.json \\
        VARIANT/reports/quick/validation_metrics.json

The variant comes from the same workflow run with a config key changed, in a separate checkout
so that it does not replace the reference's results (docs/engine.md section 7, "What the yield
stress changes in the study"):

    git worktree add /tmp/variant HEAD && cd /tmp/variant
    snakemake --cores 2 --config "numerics={consistent: {hydrostatic_subtraction: true}}"

Only the twin's columns are compared: the measured data set is the same file in both.
"""
from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

METRICS = ("tss_mean_velocity", "peak_antegrade_cm_s", "peak_backflow_cm_s",
           "peak_bottom_wall_shear_s", "contraction_mean_bottom_wall_shear_s")
FACTORS = ("speed", "fluid", "fill")


def _key(row: dict) -> tuple:
    return row["speed"], row["fluid"], row["fill"], row["segment"]


def compare(ref: dict, var: dict) -> dict:
    if ref["profile"] != var["profile"]:
        raise SystemExit(f"profiles differ: {ref['profile']!r} and {var['profile']!r}")
    a = {_key(r): r for r in ref["conditions"]}
    b = {_key(r): r for r in var["conditions"]}
    if a.keys() != b.keys():
        raise SystemExit("the two files hold different design points or slices")
    metrics = {}
    for m in METRICS:
        pairs = [(a[k][m], b[k][m]) for k in a if a[k][m] is not None and b[k][m] is not None]
        ratios = [y / x for x, y in pairs if x != 0]
        metrics[m] = {"reference_range": [min(x for x, _ in pairs), max(x for x, _ in pairs)],
                      "variant_range": [min(y for _, y in pairs), max(y for _, y in pairs)],
                      "median_ratio": statistics.median(ratios) if ratios else None,
                      "points": len(pairs)}
    anova = {f: {"reference": {k: ref["anova"]["twin"][f][k] for k in ("effect", "p")},
                 "variant": {k: var["anova"]["twin"][f][k] for k in ("effect", "p")}}
             for f in FACTORS}
    ua = {(u["speed"], u["fluid"], u["fill"]): u["twin_equivalent_rpm"] for u in ref["uspii"]}
    uspii = [{"speed": u["speed"], "fluid": u["fluid"], "fill": u["fill"],
              "reference_rpm": ua[(u["speed"], u["fluid"], u["fill"])],
              "variant_rpm": u["twin_equivalent_rpm"]} for u in var["uspii"]]
    return {"benchmark": "compare_metrics", "profile": ref["profile"],
            "response": ref["response"], "metrics": metrics, "twin_anova": anova,
            "twin_uspii": uspii}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("reference", type=Path)
    ap.add_argument("variant", type=Path)
    args = ap.parse_args()
    for name in ("reference", "variant"):
        path = getattr(args, name)
        if not path.is_file():
            ap.error(f"argument {name} has value {str(path)!r}; allowed: an existing "
                     "validation_metrics.json")
    print(json.dumps(compare(json.loads(args.reference.read_text()),
                             json.loads(args.variant.read_text())), indent=1))


if __name__ == "__main__":
    main()
