"""Effective viscosity of the default scheme in a compressed fluid (steady Kolmogorov flow,
dcmdt.verification.kolmogorov_viscosity with `compression`: the particle mass raised by that
fraction), beside the settled twin's hydrostatic pressures (mean over the wetted cross-section
and at the bottom, both fills) and the compressions they ask of the Tait fluid, p / (7 B). The
calibration (benchmarks/calibrate_viscosity.py) runs uncompressed; the twin's fluid carries its
weight. Prints JSON: per case the start and steady Tait pressures (of the mean summation
density) and the effective viscosity.

    python benchmarks/viscosity_pressure.py --profile quick          # ~9 min on 2 cores
    python benchmarks/viscosity_pressure.py --compressions 0,0.01 --fluids HIVIS
    python benchmarks/viscosity_pressure.py --kernel wendland   # numerics.consistent.kernel
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dcmdt import geometry as geo  # noqa: E402
from dcmdt.config import load_config, resolve  # noqa: E402
from dcmdt.verification import kolmogorov_viscosity  # noqa: E402


def one(job: tuple[str, str, float, str]) -> dict:
    profile, fluid, compression, kernel = job
    p = resolve(load_config(profile, {"run": {"fluid": fluid},
                                      "numerics": {"consistent": {"kernel": kernel}}}))
    r = kolmogorov_viscosity(p, compression=compression)
    return {"fluid": fluid, "compression": compression,
            "start_pressure_pa": round(r["start_pressure_pa"], 1),
            "steady_pressure_pa": round(r["steady_pressure_pa"], 1),
            "morris_coefficient_pa_s": p.numerics.morris_viscosity_pa_s,
            "viscosity_target_pa_s": p.fluid.viscosity_pa_s,
            "viscosity_effective_pa_s": round(r["viscosity_effective_pa_s"], 5),
            "relative_error": round(r["relative_error"], 4),
            "amplitude_relative_std": round(r["amplitude_std_m_s"] / r["amplitude_m_s"], 4)}


def twin_pressures(profile: str) -> list[dict]:
    """Hydrostatic pressures of the settled twin: the fill's cross-section fraction from the
    particles actually built (geometry summary), its continuum level, rho g depth."""
    out = []
    for fill in (0.6, 0.8):
        p = resolve(load_config(profile, {"run": {"fill": fill}}))
        parts = geo.build(p.geometry, p.numerics, p.fluid.volume_ml)
        frac = parts.summary(p.geometry)["fill_cross_section_fraction"]
        h = geo.hydrostatic_pressures(p.geometry.lumen_radius_m, frac, p.fluid.rho0_kg_m3,
                                      p.fluid.gravity_m_s2)
        tait_b = p.numerics.c0_m_s ** 2 * p.fluid.rho0_kg_m3 / 7.0
        out.append({"fill": fill, "cross_section_fraction": frac,
                    "mean_pa": round(h["mean_pa"], 1), "bottom_pa": round(h["bottom_pa"], 1),
                    "mean_compression": round(h["mean_pa"] / (7 * tait_b), 5),
                    "bottom_compression": round(h["bottom_pa"] / (7 * tait_b), 5)})
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", default="quick")
    ap.add_argument("--fluids", default="LOVIS,HIVIS")
    ap.add_argument("--compressions", default="0,0.004,0.008,0.012,0.02",
                    help="number density above rho0 / m, fractions, comma-separated")
    ap.add_argument("--kernel", default="lucy", choices=("lucy", "wendland"))
    args = ap.parse_args()
    jobs = [(args.profile, f, float(x), args.kernel) for f in args.fluids.split(",")
            for x in args.compressions.split(",")]
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(one, jobs))
    print(json.dumps({"benchmark": "viscosity_pressure", "profile": args.profile,
                      "kernel": args.kernel,
                      "twin_hydrostatic_pressures": twin_pressures(args.profile),
                      "results": results}, indent=2))


if __name__ == "__main__":
    main()
