"""Steady pipe flow built by the twin's wall rules (dcmdt.verification.pipe_flow): ū/u_max, the
profile and the apparent viscosity, at the twin's resolution or the 2 mm verification one.
Prints JSON.

    python benchmarks/pipe_flow.py --fluid LOVIS                       # quick profile, 4 mm
    python benchmarks/pipe_flow.py --fluid HIVIS --spacing 0.002 --rheology power_law
    python benchmarks/pipe_flow.py --fluid LOVIS --spacing 0.002 --rheology power_law \
        --length-rings 6                     # tests/test_rheology_lammps.py's flow, for LOVIS
    python benchmarks/pipe_flow.py --fluid LOVIS --gravity      # the fluid carries its weight
    python benchmarks/pipe_flow.py --fluid LOVIS --gravity --hydrostatic-subtraction
    python benchmarks/pipe_flow.py --fluid LOVIS --gravity --hydrostatic-subtraction \
        --set 'numerics.consistent.morris_viscosity_pa_s={LOVIS: 0.0085, HIVIS: 0.0595}'

`viscosity_from_mean_pa_s` is Poiseuille's mean velocity solved for the viscosity (the wall's
slip included): with `--gravity` the scheme without the hydrostatic subtraction (`--set
numerics.consistent.hydrostatic_subtraction=false`; the default until 2026-12-22) reads ~100x
the fluid's at the DCM's wall shear of 5 1/s (docs/engine.md 7, "The fluid under its own
weight"). `--hydrostatic-subtraction` is the default since then (kept so that older commands
run as written).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dcmdt.config import load_config, resolve, with_sets  # noqa: E402
from dcmdt.effects import effect_override  # noqa: E402
from dcmdt.verification import pipe_flow, pipe_params  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fluid", default="LOVIS", choices=("LOVIS", "HIVIS"))
    ap.add_argument("--rheology", default="newtonian", choices=("newtonian", "power_law", "cross"))
    ap.add_argument("--spacing", type=float, default=None,
                    help="fluid spacing in m (default: the quick profile's 4 mm)")
    ap.add_argument("--relax-times", type=float, default=6.0)
    ap.add_argument("--length-rings", type=int, default=8, help="pipe length in wall rings")
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--wall-shear", type=float, default=5.0, help="wall shear rate, 1/s")
    ap.add_argument("--gravity", action="store_true",
                    help="the fluid carries its weight across the pipe, as the twin's does")
    ap.add_argument("--hydrostatic-subtraction", action="store_true",
                    help="numerics.consistent.hydrostatic_subtraction: true (the default "
                         "since 2026-12-22)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="any config key, as `dcmdt simulate --set` (repeatable)")
    args = ap.parse_args()
    effects = effect_override(f"rheology={args.rheology}")
    if args.hydrostatic_subtraction:
        effects["numerics"] = {"consistent": {"hydrostatic_subtraction": True}}
    effects = with_sets(effects, args.set)
    if args.spacing is None:
        p = resolve(load_config("quick", {"run": {"fluid": args.fluid}, **effects}))
    else:
        p, _ = pipe_params(args.fluid, args.spacing, effects)
    r = pipe_flow(p, wall_shear_rate_s=args.wall_shear, relax_times=args.relax_times,
                  length_rings=args.length_rings, ranks=args.ranks, gravity=args.gravity)
    print(json.dumps({"benchmark": "pipe_flow", "spacing_m": p.numerics.fluid_spacing_m, **r},
                     indent=2))


if __name__ == "__main__":
    main()
