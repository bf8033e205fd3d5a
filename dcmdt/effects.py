"""Model extensions: the physics the paper's twin leaves out, as named switches (default off).

Each extension is a key of the config block `effects` and has a public name for the command
line (`dcmdt simulate ... --effect NAME=VALUE`, repeatable; the same syntax synthesises
measurements). With every extension at its default the resolved parameters, and so the
LAMMPS input, are exactly the baseline's.

| public name | config key | meaning |
|---|---|---|
| rheology (=newtonian, power_law, cross) | effects.rheology.model | shear-thinning NaCMC |
| rheology.K, rheology.n | effects.rheology.K_pa_s_n, .n | power law tau = K gd^n (default: the fluid's measured K, n) |
| rheology.eta_min, rheology.eta_max | effects.rheology.eta_min_pa_s, .eta_max_pa_s | caps of the viscosity |
| rheology.eta0, rheology.eta_inf, rheology.lambda, rheology.m | effects.rheology.cross_* | Cross model |
| timing_offset_s | effects.timing_offset_s | the wave starts later (> 0) or earlier (< 0) |
| occlusion_scale | effects.occlusion_scale | contraction amplitude x factor |
| segment_irregularity | effects.segment_irregularity | per-segment amplitude factors: a list "1.05,0.97,..." or a spread 0.05 (uniform +-5 %, seeded) |
| segment_irregularity.seed | effects.segment_irregularity.seed | seed of the random factors |
| tilt_deg | effects.tilt_deg | gravity rotated about y; > 0 raises the hepatic flexure |
| membrane_stiffness_scale | effects.membrane_stiffness_scale | wall tone: tether and bonds x factor |
| fill_error | effects.fill_error | actual fluid volume = nominal x (1 + fill_error) |
| adaptive_tone | effects.adaptive_tone | neutral lumen shrunk to the content volume (no air gap) |
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import yaml


class EffectError(ValueError):
    """An unknown extension name or a value it does not allow (a ConfigError subclass is
    raised from config.py; this one is for parsing)."""


# public name -> (config path under `effects`, description of the allowed value)
PUBLIC_NAMES: dict[str, tuple[tuple[str, ...], str]] = {
    "rheology": (("rheology", "model"), "one of newtonian, power_law, cross"),
    "rheology.K": (("rheology", "K_pa_s_n"), "a consistency index K > 0 in Pa s^n"),
    "rheology.n": (("rheology", "n"), "a flow index n > 0"),
    "rheology.eta_min": (("rheology", "eta_min_pa_s"), "a lower viscosity cap > 0 in Pa s"),
    "rheology.eta_max": (("rheology", "eta_max_pa_s"), "an upper viscosity cap in Pa s"),
    "rheology.eta0": (("rheology", "cross_eta0_pa_s"), "Cross zero-shear viscosity > 0 in Pa s"),
    "rheology.eta_inf": (("rheology", "cross_eta_inf_pa_s"), "Cross infinite-shear viscosity"),
    "rheology.lambda": (("rheology", "cross_lambda_s"), "Cross time constant > 0 in s"),
    "rheology.m": (("rheology", "cross_m"), "Cross exponent > 0"),
    "timing_offset_s": (("timing_offset_s",), "a time shift in s"),
    "occlusion_scale": (("occlusion_scale",), "a factor > 0"),
    "segment_irregularity": (("segment_irregularity",),
                             "a spread in [0, 0.5) or a comma-separated list of factors, one "
                             "per segment"),
    "segment_irregularity.seed": (("segment_irregularity", "seed"), "an integer >= 0"),
    "tilt_deg": (("tilt_deg",), "an angle in [-90, 90] degrees"),
    "membrane_stiffness_scale": (("membrane_stiffness_scale",), "a factor > 0"),
    "fill_error": (("fill_error",), "a relative volume error in (-0.5, 0.5)"),
    "adaptive_tone": (("adaptive_tone",), "true or false"),
}


def effect_override(text: str) -> dict:
    """`NAME=VALUE` (public name) -> a config override {"effects": {...}}."""
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or name not in PUBLIC_NAMES:
        raise EffectError(f"argument --effect has value {text!r}; allowed: NAME=VALUE with NAME "
                          f"one of {sorted(PUBLIC_NAMES)}")
    path, allowed = PUBLIC_NAMES[name]
    if name == "segment_irregularity":
        parts = [s for s in raw.split(",") if s.strip()]
        try:
            values = [float(s) for s in parts]
        except ValueError:
            raise EffectError(f"argument --effect {name} has value {raw!r}; allowed: {allowed}")
        value: Any = ({"spread": values[0], "factors": None} if len(values) == 1
                      else {"factors": values, "spread": 0.0})
    else:
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError:
            value = raw
    tree: Any = value
    for part in reversed(path):
        tree = {part: tree}
    return {"effects": tree}


@dataclass(frozen=True)
class RheologyParams:
    """Generalised-Newtonian viscosity eta(gd) of the fluid (gd: shear rate, 1/s)."""
    model: str                      # newtonian | power_law | cross
    newtonian_pa_s: float
    K_pa_s_n: float
    n: float
    eta_min_pa_s: float
    eta_max_pa_s: float
    cross_eta0_pa_s: float
    cross_eta_inf_pa_s: float
    cross_lambda_s: float
    cross_m: float
    classes: int = 16
    shear_rate_range_s: tuple[float, float] = (0.01, 100.0)
    update_every_s: float = 0.05
    smoothing_s: float = 0.25

    def viscosity(self, shear_rate: np.ndarray | float) -> np.ndarray:
        gd = np.maximum(np.asarray(shear_rate, dtype=float), 1e-12)
        if self.model == "newtonian":
            eta = np.full(gd.shape, self.newtonian_pa_s)
        elif self.model == "power_law":
            eta = self.K_pa_s_n * gd ** (self.n - 1.0)
        else:
            eta = self.cross_eta_inf_pa_s + (self.cross_eta0_pa_s - self.cross_eta_inf_pa_s) / (
                1.0 + (self.cross_lambda_s * gd) ** self.cross_m)
        return np.clip(eta, self.eta_min_pa_s, self.eta_max_pa_s)

    @property
    def shear_thinning(self) -> bool:
        return self.model != "newtonian"


@dataclass(frozen=True)
class EffectsParams:
    rheology: RheologyParams
    timing_offset_s: float
    occlusion_scale: float
    segment_factors: tuple[float, ...]      # contraction amplitude factor per segment
    segment_irregularity_seed: int
    tilt_deg: float
    membrane_stiffness_scale: float
    fill_error: float
    adaptive_tone: bool

    def active(self) -> list[str]:
        """Public names of the extensions that are switched on."""
        on = []
        if self.rheology.shear_thinning:
            on.append("rheology")
        if self.timing_offset_s != 0.0:
            on.append("timing_offset_s")
        if self.occlusion_scale != 1.0:
            on.append("occlusion_scale")
        if any(f != 1.0 for f in self.segment_factors):
            on.append("segment_irregularity")
        if self.tilt_deg != 0.0:
            on.append("tilt_deg")
        if self.membrane_stiffness_scale != 1.0:
            on.append("membrane_stiffness_scale")
        if self.fill_error != 0.0:
            on.append("fill_error")
        if self.adaptive_tone:
            on.append("adaptive_tone")
        return on


def _err(key: str, value: Any, allowed: str) -> EffectError:
    return EffectError(f"config key 'effects.{key}' has value {value!r}; allowed: {allowed}")


def resolve_effects(cfg: Mapping, fluid_name: str, segments: int) -> EffectsParams:
    """Typed, checked extensions. Defaults of the rheology come from the fluid's measurements
    (SPEC 1.4): K, n; caps 1/10 and 10 x the Newtonian fit unless given."""
    e = cfg["effects"]
    f = cfg["fluid"]
    r = e["rheology"]
    eta_n = f["viscosity_pa_s"][fluid_name]
    K = r["K_pa_s_n"] if r["K_pa_s_n"] is not None else f["power_law_K_pa_s_n"][fluid_name]
    n = r["n"] if r["n"] is not None else f["power_law_n"][fluid_name]
    lo = r["eta_min_pa_s"] if r["eta_min_pa_s"] is not None else eta_n / 10.0
    hi = r["eta_max_pa_s"] if r["eta_max_pa_s"] is not None else eta_n * 10.0
    if K <= 0:
        raise _err("rheology.K_pa_s_n", K, "a number > 0 (Pa s^n)")
    if n <= 0:
        raise _err("rheology.n", n, "a number > 0")
    if not 0 < lo < hi:
        raise _err("rheology.eta_min_pa_s/eta_max_pa_s", [lo, hi],
                   "0 < eta_min_pa_s < eta_max_pa_s (the caps in increasing order)")
    eta0 = r["cross_eta0_pa_s"] if r["cross_eta0_pa_s"] is not None else hi
    eta_inf = r["cross_eta_inf_pa_s"] if r["cross_eta_inf_pa_s"] is not None else lo
    if not 0 <= eta_inf < eta0:
        raise _err("rheology.cross_eta_inf_pa_s/cross_eta0_pa_s", [eta_inf, eta0],
                   "0 <= cross_eta_inf_pa_s < cross_eta0_pa_s")
    lam = r["cross_lambda_s"]
    m = r["cross_m"]
    if lam <= 0 or m <= 0:
        raise _err("rheology.cross_lambda_s/cross_m", [lam, m], "both > 0")
    gd_lo, gd_hi = r["shear_rate_range_s"]
    if not gd_lo < gd_hi:
        raise _err("rheology.shear_rate_range_s", [gd_lo, gd_hi], "[low, high] with low < high")
    rheology = RheologyParams(r["model"], eta_n, K, n, lo, hi, eta0, eta_inf, lam, m,
                              r["classes"], (gd_lo, gd_hi), r["update_every_s"], r["smoothing_s"])

    irr = e["segment_irregularity"]
    if irr["factors"] is not None:
        factors = tuple(float(x) for x in irr["factors"])
        if len(factors) != segments:
            raise _err("segment_irregularity.factors", list(factors),
                       f"a list of {segments} factors, one per segment")
        if any(x <= 0 for x in factors):
            raise _err("segment_irregularity.factors", list(factors), "factors > 0")
    else:
        spread = irr["spread"]
        if spread > 0:
            rng = np.random.default_rng(irr["seed"])
            factors = tuple(float(x) for x in np.round(1.0 + rng.uniform(-spread, spread,
                                                                         segments), 6))
        else:
            factors = (1.0,) * segments
    return EffectsParams(rheology, float(e["timing_offset_s"]), float(e["occlusion_scale"]),
                         factors, int(irr["seed"]), float(e["tilt_deg"]),
                         float(e["membrane_stiffness_scale"]), float(e["fill_error"]),
                         bool(e["adaptive_tone"]))


def gravity_direction(tilt_deg: float) -> tuple[float, float, float]:
    """Unit vector of gravity in the tube's frame: -z when horizontal; a positive tilt raises
    the hepatic-flexure end (+x), so gravity gains a component towards the caecum (-x)."""
    a = math.radians(tilt_deg)
    gx, gz = -math.sin(a), -math.cos(a)
    return (0.0 if abs(gx) < 1e-15 else gx, 0.0, 0.0 if abs(gz) < 1e-15 else gz)
