"""Calibrate the Morris coefficient of the consistent numerics for a profile (both fluids) on
the steady Kolmogorov flow, ignoring the cache. Prints JSON; paste the coefficients into
config/profiles/<profile>.yaml (numerics.consistent.morris_viscosity_pa_s).

    python benchmarks/calibrate_viscosity.py --profile quick      # ~5 min on 2 cores
    python benchmarks/calibrate_viscosity.py --profile quick --kernel wendland
    python benchmarks/calibrate_viscosity.py --profile quick --set numerics.consistent.h_over_spacing=2.0
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dcmdt.calibration import calibrate  # noqa: E402
from dcmdt.config import load_config, merge_overrides, resolve, with_sets  # noqa: E402


def one(profile: str, fluid: str, kernel: str, sets: tuple[str, ...] = ()) -> dict:
    cfg = load_config(profile, merge_overrides(with_sets({}, sets), {
        "run": {"fluid": fluid, "numerics": "consistent"},
        "numerics": {"consistent": {"morris_viscosity_pa_s": None, "kernel": kernel}}}))
    p = resolve(cfg)
    p = dataclasses.replace(p, numerics=dataclasses.replace(p.numerics, morris_from_config=False))
    _, record = calibrate(p, use_cache=False)
    return {"fluid": fluid, **record}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default="quick")
    ap.add_argument("--kernel", default="lucy", choices=("lucy", "wendland"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="any other config key, as `dcmdt simulate --set` (repeatable)")
    args = ap.parse_args()
    sets = tuple(args.set)
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(one, [args.profile] * 2, ["LOVIS", "HIVIS"], [args.kernel] * 2,
                                [sets] * 2))
    print(json.dumps({"benchmark": "calibrate_viscosity", "profile": args.profile,
                      "kernel": args.kernel, "set": list(sets), "results": results}, indent=2))


if __name__ == "__main__":
    main()
