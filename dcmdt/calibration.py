"""Calibrate the Morris viscosity coefficient so that the scheme's effective viscosity,
measured in a steady Kolmogorov flow (dcmdt.verification), equals the fluid's viscosity.

Why: with summation density the SPH fluid carries a numerical dissipation that grows with
c0 and the kernel support (measured: LOVIS at c0 = 5 m/s, 4 mm spacing, Morris coefficient
26 mPa s gives 46 mPa s effective). The paper calibrated Monaghan's alpha the same way
(nu = alpha h c0 / 10). Results are cached per (numerics, fluid, resolution) in
$XDG_CACHE_HOME/dcmdt (or ~/.cache/dcmdt) and recorded in each run's run.json.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json

from . import cache_dir
from .config import SimulationParams
from .jsonio import write_json
from .verification import kolmogorov_viscosity

TOLERANCE = 0.05      # aim well inside the 10 % acceptance band
CANDIDATE_FACTORS = (1.0, 0.7, 0.5, 0.35)


# numerics left out of the cache key: the coefficient and what it gives (the result, not the
# key), and those the Kolmogorov flow does not read (the DCM's settling, its health bound, its
# drive refresh, its start density, the subtraction's level: the flow has no gravity), so that
# changing one of them, as benchmarks/engine.py does with the settling, does not calibrate
# again (3 minutes at paper resolution)
NOT_IN_THE_KEY = ("morris_viscosity_pa_s", "morris_from_config", "morris_effective_pa_s",
                  "settle_s", "settle_damping_per_s", "density_bound", "drive_refresh_steps",
                  "hydrostatic_initial_density", "hydrostatic_level",
                  "traction_softness_over_spacing", "rest_density")


def _key(p: SimulationParams) -> str:
    n = dataclasses.asdict(p.numerics)
    for name in NOT_IN_THE_KEY:
        n.pop(name)
    blob = json.dumps({"flow": "kolmogorov-v3", "numerics": n, "rho0": p.fluid.rho0_kg_m3,
                       "eta": p.fluid.viscosity_pa_s}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def with_model_viscosity(p: SimulationParams, eta_model: float,
                         eta_effective: float | None = None) -> SimulationParams:
    """`p` with the Morris coefficient `eta_model` (and, if measured, the effective viscosity
    it gives, from which the rheology classes take the scheme's numerical viscosity)."""
    return dataclasses.replace(p, numerics=dataclasses.replace(
        p.numerics, morris_viscosity_pa_s=eta_model,
        morris_effective_pa_s=eta_effective if eta_effective is not None
        else p.numerics.morris_effective_pa_s))


def calibrate(p: SimulationParams, use_cache: bool = True) -> tuple[SimulationParams, dict]:
    """Parameters with the calibrated Morris coefficient, and the calibration record."""
    if p.numerics.viscosity != "morris":   # the paper's alpha is used as printed (eq. 11)
        return p, {"method": "none: Monaghan alpha from the paper's eq. 11",
                   "eta_model_pa_s": p.numerics.morris_viscosity_pa_s}
    if p.numerics.morris_from_config:
        return p, {"method": "calibrated table in the config (numerics.*.morris_viscosity_pa_s)",
                   "eta_model_pa_s": p.numerics.morris_viscosity_pa_s,
                   "eta_effective_pa_s": p.numerics.morris_effective_pa_s,
                   "target_pa_s": p.fluid.viscosity_pa_s}
    cache = cache_dir("viscosity") / f"{_key(p)}.json"
    if use_cache and cache.exists():
        record = json.loads(cache.read_text())
        return with_model_viscosity(p, record["eta_model_pa_s"],
                                    record.get("eta_effective_pa_s")), record
    target = p.fluid.viscosity_pa_s
    history = []

    def measure(eta: float) -> float:
        m = kolmogorov_viscosity(with_model_viscosity(p, eta))
        history.append({"eta_model_pa_s": eta, "eta_effective_pa_s": m["viscosity_effective_pa_s"]})
        return m["viscosity_effective_pa_s"]

    # The effective viscosity is not monotonic in the coefficient: below some value the
    # particle noise it no longer damps dissipates more than it removes. So walk down from
    # the physical value until the target is bracketed, then interpolate once and verify.
    prev_eta, prev_eff = target, measure(target)
    for factor in CANDIDATE_FACTORS[1:]:
        if abs(prev_eff / target - 1) <= TOLERANCE or prev_eff < target:
            break
        eta = factor * target
        eff = measure(eta)
        if eff <= target or eff > prev_eff:   # bracketed, or past the minimum
            if eff <= target and eff != prev_eff:
                guess = eta + (target - eff) * (prev_eta - eta) / (prev_eff - eff)
                measure(guess)
            break
        prev_eta, prev_eff = eta, eff
    best = min(history, key=lambda h: abs(h["eta_effective_pa_s"] / target - 1))
    record = {"method": "bracketing on the steady Kolmogorov flow", "target_pa_s": target,
              "eta_model_pa_s": best["eta_model_pa_s"],
              "eta_effective_pa_s": best["eta_effective_pa_s"],
              "relative_error": best["eta_effective_pa_s"] / target - 1, "history": history}
    write_json(cache, record)
    return with_model_viscosity(p, record["eta_model_pa_s"], record["eta_effective_pa_s"]), record
