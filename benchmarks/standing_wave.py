"""A standing gravity wave on the twin's free surface (dcmdt.verification.standing_wave): its
frequency against linear theory, omega = sqrt(g k tanh kH), and its decay, for the schemes
asked for (`--schemes`, default all five) at each c0 asked for: the default (the hydrostatic
subtraction with its fixed level), `stock` (without the subtraction, the default until
2026-12-22), `surface` (the subtraction with numerics.consistent.hydrostatic_level: surface),
`traction` (hydrostatic_level: traction) and `uniform` (the default's level with
rest_density: uniform). Prints JSON; each case's fitted series too.

    python benchmarks/standing_wave.py                        # paper's 2.35 mm, c0 = 5 and 10
    python benchmarks/standing_wave.py --profile quick --c0 5 --wavelength-cells 24 --depth-cells 8

docs/engine.md 7, "A free surface below the level" and "The free surface's weight as a
potential" hold the tables this prints.
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dcmdt.config import ConfigError, load_config, resolve, with_sets  # noqa: E402
from dcmdt.verification import standing_wave  # noqa: E402


SCHEMES = {"default": {}, "stock": {"hydrostatic_subtraction": False},
           "surface": {"hydrostatic_level": "surface"},
           "traction": {"hydrostatic_level": "traction"},
           "uniform": {"rest_density": "uniform"}}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default="paper", choices=("test", "quick", "paper"))
    ap.add_argument("--fluid", default="LOVIS", choices=("LOVIS", "HIVIS"))
    ap.add_argument("--c0", default="5,10", help="comma-separated c0 values, m/s")
    ap.add_argument("--wavelength-cells", type=int, default=40)
    ap.add_argument("--depth-cells", type=int, default=14)
    ap.add_argument("--amplitude", type=float, default=0.1, help="initial velocity amplitude, m/s")
    ap.add_argument("--duration", type=float, default=1.2, help="free run after settling, s")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="any config key, as `dcmdt simulate --set` (repeatable)")
    ap.add_argument("--jobs", type=int, default=2, help="cases run side by side, one rank each")
    ap.add_argument("--schemes", default=",".join(SCHEMES),
                    help="comma-separated schemes to run (default: all)")
    args = ap.parse_args()
    schemes = {name: SCHEMES.get(name) for name in args.schemes.split(",")}
    if not all(keys is not None for keys in schemes.values()):
        ap.error(f"argument --schemes has value {args.schemes!r}; allowed: comma-separated "
                 f"names among {', '.join(SCHEMES)}")
    try:
        c0s = [float(c) for c in args.c0.split(",")]
    except ValueError:
        ap.error(f"argument --c0 has value {args.c0!r}; allowed: comma-separated numbers (m/s)")
    if any(c <= 0 for c in c0s):
        ap.error(f"argument --c0 has value {args.c0!r}; allowed: positive values (m/s)")
    cases = []
    try:                    # every case's config checked before the first run starts
        for c0 in c0s:
            for name, keys in schemes.items():
                cfg = with_sets({"run": {"fluid": args.fluid, "numerics": "consistent"},
                                 "numerics": {"consistent": {"c0_m_s": c0, **keys}}}, args.set)
                cases.append((name, resolve(load_config(args.profile, cfg))))
    except ConfigError as exc:
        ap.error(str(exc))

    def one(case):
        name, p = case
        return {"scheme": name, **standing_wave(p, args.wavelength_cells, args.depth_cells,
                                                amplitude_m_s=args.amplitude,
                                                duration_s=args.duration)}

    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(one, cases))
    print(json.dumps({"benchmark": "standing_wave", "profile": args.profile, "cases": rows},
                     indent=2))


if __name__ == "__main__":
    main()
