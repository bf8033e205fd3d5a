"""Configuration: load config/config.yaml + a profile, validate, map to typed parameters.

This is the one place that turns the config tree into frozen dataclasses. Everything the
engine uses is derived here (kernel support, time step, wall force constants), so that a
run's `run.json` can record the fully resolved parameters.
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import jsonschema
import yaml

CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"
PROFILES = ("test", "quick", "paper")


class ConfigError(ValueError):
    """An invalid configuration value or CLI argument; raised before any simulation starts."""


def merge_overrides(base: dict, override: Mapping) -> dict:
    """Nested override dictionaries merged (copies), override over base."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = merge_overrides(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _allowed(err: jsonschema.ValidationError) -> str:
    v = err.validator_value
    text = {
        "enum": lambda: f"one of {v}", "const": lambda: f"{v!r}",
        "minimum": lambda: f">= {v}", "maximum": lambda: f"<= {v}",
        "exclusiveMinimum": lambda: f"> {v}", "exclusiveMaximum": lambda: f"< {v}",
        "type": lambda: f"of type {v}", "required": lambda: f"the keys {v}",
        "additionalProperties": lambda: "only the keys listed in config/schema.yaml",
        "oneOf": lambda: " or ".join(sorted({_allowed(sub) for sub in err.context})),
    }.get(err.validator, lambda: f"{err.validator} {v}")
    return text()


def _format_schema_error(err: jsonschema.ValidationError) -> str:
    key = ".".join(str(p) for p in err.absolute_path) or "<root>"
    if err.validator == "additionalProperties":
        return f"config: unknown key under '{key}': {err.message}; allowed: {_allowed(err)}"
    return f"config key '{key}' has value {err.instance!r}; allowed: {_allowed(err)}"


def load_config(profile: str = "quick", overrides: Mapping | None = None,
                config_path: Path | None = None) -> dict:
    """Base config merged with `config/profiles/<profile>.yaml` and `overrides`, validated."""
    if profile not in PROFILES:
        raise ConfigError(f"profile {profile!r} does not exist; allowed: one of {list(PROFILES)}")
    base = yaml.safe_load((config_path or CONFIG_DIR / "config.yaml").read_text())
    prof = yaml.safe_load((CONFIG_DIR / "profiles" / f"{profile}.yaml").read_text()) or {}
    cfg = merge_overrides(merge_overrides(base, prof), overrides or {})
    cfg["profile"] = profile
    validate_config(cfg)
    return cfg


def motility_presets() -> list[str]:
    return sorted(p.stem for p in (CONFIG_DIR / "motility").glob("*.yaml"))


def motility_preset(name: str) -> dict:
    """Overrides of a named motility pattern, `config/motility/<name>.yaml` (data, no code)."""
    if name not in motility_presets():
        raise ConfigError(f"argument --motility has value {name!r}; allowed: one of "
                          f"{motility_presets()} (files in config/motility/)")
    return yaml.safe_load((CONFIG_DIR / "motility" / f"{name}.yaml").read_text()) or {}


def validate_config(cfg: Mapping) -> None:
    schema = yaml.safe_load((CONFIG_DIR / "schema.yaml").read_text())
    body = {k: v for k, v in cfg.items() if k != "profile"}
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(body),
                    key=lambda e: list(e.absolute_path))
    if errors:
        raise ConfigError("; ".join(_format_schema_error(e) for e in errors))
    run = cfg["run"]
    speeds = cfg["motility"]["speed_m_s"]
    if run["speed"] not in speeds:
        raise ConfigError(f"config key 'run.speed' has value {run['speed']!r}; "
                          f"allowed: one of {sorted(speeds)}")
    ppr = cfg["geometry"]["particles_per_ring"]
    bad = [i for i in cfg["geometry"]["fixed_row_indices"] if i >= ppr]
    if bad:
        raise ConfigError(f"config key 'geometry.fixed_row_indices' has values {bad}; "
                          f"allowed: integers < particles_per_ring ({ppr})")
    if cfg["motility"]["pattern"] == "table" and not cfg["motility"].get("table_csv"):
        raise ConfigError("config key 'motility.table_csv' has value None; allowed: a CSV path "
                          "when motility.pattern is 'table'")
    dc = cfg["discovery"]
    if dc["signature_seeds"] > dc["replicates"]:
        raise ConfigError(f"config key 'discovery.signature_seeds' has value "
                          f"{dc['signature_seeds']!r}; allowed: at most discovery.replicates "
                          f"({dc['replicates']}): a refined signature pairs its probe runs with "
                          "the baseline and the first replicates, and at least one replicate must "
                          "stay independent of every probe")
    for name, c in dc["candidates"].items():
        lo, hi = c["bounds"]
        # the probe is a point of the calibration's parabola and a run of the effect: one
        # beyond the bounds would simulate a theta the verdict may never report
        if not lo < hi:
            raise ConfigError(f"config key 'discovery.candidates.{name}.bounds' has value "
                              f"{c['bounds']!r}; allowed: [low, high] with low < high")
        if not lo <= c["probe"] <= hi:
            raise ConfigError(f"config key 'discovery.candidates.{name}.probe' has value "
                              f"{c['probe']!r}; allowed: within its bounds {c['bounds']!r}")


def _kernel_table(nset: Mapping, key: str) -> dict:
    """The set's calibrated per-fluid table `key` for its scheme: the scheme's own entry
    (`{wendland: {LOVIS: .., HIVIS: ..}}`; `continuity` for Lucy's kernel with the continuity
    density), else the per-fluid entries, which are Lucy's summation scheme's (the one every
    profile was calibrated with). Another scheme without an entry of its own has none: its
    coefficient is calibrated on the Kolmogorov flow (cached)."""
    table = nset.get(key) or {}
    kernel = nset.get("kernel", "lucy")
    if nset.get("density") == "continuity":
        kernel = "continuity" if kernel == "lucy" else kernel
    if kernel in table:
        return dict(table[kernel])
    if kernel == "lucy":
        return {f: v for f, v in table.items() if f in ("LOVIS", "HIVIS")}
    return {}


def _fluid_mass_factor(nset: Mapping) -> float:
    """NumericsParams.fluid_mass_factor: 1 for Lucy's scheme (validated with m = rho0 s^3; its
    quartic density kernel sums to 1.0064 rho0 on the starting lattice at 2.4 spacings, and its
    clustering relaxes that); 1 / (the kernel's lattice density) for another: Wendland's sums
    to 1.0175 rho0 there, and a Kolmogorov box started so (468 Pa) did not flow at all
    (docs/engine.md 7)."""
    kernel = nset.get("kernel", "lucy")
    if kernel == "lucy":
        return 1.0
    from .kernels import lattice_density
    h_density = nset.get("h_density_over_spacing", nset["h_over_spacing"])
    return 1.0 / lattice_density(kernel, h_density)


def config_hash(cfg: Mapping) -> str:
    return hashlib.sha256(json.dumps(cfg, sort_keys=True, default=str).encode()).hexdigest()[:16]


# The config sections the simulator never reads (`resolve` takes none of them into the typed
# parameters; tests/test_health_unit.py holds it to that): the workflow's design, the discovery's
# method and the 2D channel's own runs.
NOT_SIMULATED = ("workflow", "discovery", "channel")


def simulation_hash(cfg: Mapping) -> str:
    """The hash of what a twin run is made from: the config without NOT_SIMULATED. Two configs
    with the same simulation hash make the same run, so a run is reused and resumed under it
    (a discovery setting changed after its runs were made leaves them usable); `config_hash`
    of the whole config stays the run's record."""
    return config_hash({k: v for k, v in cfg.items() if k not in NOT_SIMULATED})


# ---------------------------------------------------------------------------------------------
# Typed parameters


@dataclass(frozen=True)
class GeometryParams:
    lumen_radius_m: float
    segments: int
    rings_per_segment: int
    particles_per_ring: int
    ring_spacing_m: float
    rings_total: int
    fixed_row_indices: tuple[int, ...]
    fixed_row_angle_deg: float
    flexure_weir_top_over_R: float
    rigid_wall_spacing_m: float

    @property
    def compartment_rings(self) -> int:
        """Rings of the DCM compartment: segments x rings + one ring between segments."""
        return self.segments * self.rings_per_segment + (self.segments - 1)

    @property
    def segment_length_m(self) -> float:
        return (self.rings_per_segment + 1) * self.ring_spacing_m

    @property
    def weir_x_m(self) -> float:
        """The hepatic-flexure weir stands at the first ring after the compartment."""
        return (self.compartment_rings + 1) * self.ring_spacing_m

    @property
    def model_length_m(self) -> float:
        return (self.rings_total + 1) * self.ring_spacing_m

    def segment_centre_x_m(self, segment: int) -> float:
        """Centre (x) of 1-based `segment`: its middle ring."""
        first_ring = (segment - 1) * (self.rings_per_segment + 1)
        return (first_ring + 1 + (self.rings_per_segment - 1) / 2) * self.ring_spacing_m


@dataclass(frozen=True)
class FluidParams:
    name: str
    rho0_kg_m3: float
    viscosity_pa_s: float
    power_law_K_pa_s_n: float
    power_law_n: float
    volume_ml: float
    gravity_m_s2: float
    gravity_direction: tuple[float, float, float] = (0.0, 0.0, -1.0)   # effects.tilt_deg

    @property
    def kinematic_viscosity_m2_s(self) -> float:
        return self.viscosity_pa_s / self.rho0_kg_m3


@dataclass(frozen=True)
class MembraneParams:
    particle_mass_kg: float
    k_bond_n_m: float
    damping_kg_s: float
    drive_stiffness_n_m: float
    drive_damping_kg_s: float


@dataclass(frozen=True)
class MotilityParams:
    pattern: str
    speed_name: str
    speed_m_s: float
    relaxation_occlusion: float
    contraction_occlusion: float
    relax_phase: float
    relaxed_hold_phase: float
    contract_phase: float
    contracted_hold_phase: float
    slow_relax_phase: float
    start_s: float
    table_csv: str | None
    direction: str = "antegrade"   # antegrade | retrograde
    waves: int = 1
    rest_s: float = 0.0            # pause between repeated waves
    segment_factors: tuple[float, ...] | None = None   # contraction amplitude factor per segment
                                                       # (effects: occlusion scale x irregularity)


@dataclass(frozen=True)
class NumericsParams:
    name: str
    c0_m_s: float
    density: str
    viscosity: str
    fluid_spacing_m: float
    h_m: float                  # kernel support of pressure/viscosity (LAMMPS pair cutoff)
    h_density_m: float          # kernel support of sph/rhosum (summation density only)
    dt_s: float
    drive_refresh_steps: int    # steps between refreshes of the segment drive (config._time_step)
    monaghan_alpha: float       # used when viscosity == monaghan
    morris_viscosity_pa_s: float  # Morris coefficient; calibrated so the *effective* viscosity
                                  # matches the fluid's (dcmdt.calibration)
    morris_from_config: bool      # coefficient taken from the config's calibrated table
    hydrostatic_initial_density: bool
    density_bound: float
    wall_cutoff_m: float
    wall_soft_A_J: float        # soft wall E = A[1 + cos(pi r / rc)]
    wall_friction_gamma_kg_s: float
    wall_friction_cutoff_m: float   # reach of the no-slip drag (beyond the soft wall)
    core_range_m: float         # fluid-fluid core repulsion E = k (r_c - r)^2 below r_c (0: off)
    core_k_n_m: float
    settle_s: float
    settle_damping_per_s: float
    neighbor_skin_m: float      # neighbour-list skin (cost only: lists are checked every step)
    morris_effective_pa_s: float | None = None   # what the coefficient gives (measured)
    # SPH kernel: lucy = the SPH package's (sph/rhosum's quartic density, Lucy's gradient);
    # wendland = Wendland's C2 for both, through the compiled plugin (docs/engine.md 7)
    kernel: str = "lucy"
    # SPH mass of a fluid particle / (rho0 spacing^3): 1 for lucy; for another kernel the
    # inverse of its summation density on the fluid's starting lattice, so that the fluid
    # starts at rho0 and fills its nominal volume (kernels.lattice_density; docs/engine.md 7)
    fluid_mass_factor: float = 1.0
    # the hydrostatic subtraction: the pair forces take the pressure less rho0 g depth below
    # the fluid's initial free surface, whose gradient is applied exactly (dcmdt/sph, the
    # compiled plugin; docs/engine.md 7). An option, not the default
    hydrostatic_subtraction: bool = False
    # the level of that subtraction: `fixed`, the fluid's initial free surface; `surface`, its
    # own free surface along the axis, found at every force evaluation (docs/engine.md 7, "A
    # free surface below the level"); `traction`, the fixed level while settling, then a
    # weightless fluid whose free surface carries its weight as a potential of the particles
    # (docs/engine.md 7, "The free surface's weight as a potential")
    hydrostatic_level: str = "fixed"
    # `traction`: the soft maximum's height scale, in fluid spacings
    traction_softness_over_spacing: float = 3.0
    # the density of the subtracted fluid at rest: `hydrostatic`, compressed by its weight
    # (rho0 g depth / c0^2: its density carries the whole pressure); `uniform`, rho0 at every
    # depth (its density carries the pressure beyond the hydrostatic state; docs/engine.md 7,
    # "A fluid uniform at rest")
    rest_density: str = "hydrostatic"
    # the walls fill the fluid's summation kernel at its first layer: the fluid-wall pairs of the
    # density and of the momentum take a support of the soft wall's cutoff + this many fluid
    # spacings and the wall particles' mass the factor that fills the kernel there
    # (`lammps_input.wall_fill`); the momentum's pair is the fluid's own pressure term, pushed
    # back by the wall. 0: off (docs/engine.md 7, "A wall that fills the kernel")
    wall_fill_reach_over_spacing: float = 0.0

    def fluid_particle_mass_kg(self, rho0_kg_m3: float) -> float:
        return rho0_kg_m3 * self.fluid_spacing_m ** 3 * self.fluid_mass_factor


@dataclass(frozen=True)
class RunParams:
    profile: str
    duration_s: float
    output_interval_s: float
    ovito_interval_s: float
    checkpoint_interval_s: float
    thermo_interval_s: float
    leak_tolerance_particles: int
    seed: int
    initial_jitter_over_spacing: float


@dataclass(frozen=True)
class SimulationParams:
    geometry: GeometryParams
    fluid: FluidParams
    membrane: MembraneParams
    motility: MotilityParams
    numerics: NumericsParams
    run: RunParams
    effects: Any = None           # dcmdt.effects.EffectsParams (the extensions, all off = baseline)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def fluid_volume_ml(cfg: Mapping, fill: float) -> float:
    """Fluid volume for a fill level: the paper's counts where given, else fill x lumen."""
    table = {float(k): float(v) for k, v in cfg["fluid"]["volume_ml_by_fill"].items()}
    for level, volume in table.items():
        if math.isclose(level, fill, abs_tol=1e-9):
            return volume
    g = geometry_params(cfg)
    lumen_ml = math.pi * g.lumen_radius_m ** 2 * g.compartment_rings * g.ring_spacing_m * 1e6
    return fill * lumen_ml


def geometry_params(cfg: Mapping) -> GeometryParams:
    g = dict(cfg["geometry"])
    g["fixed_row_indices"] = tuple(g["fixed_row_indices"])
    return GeometryParams(**g)


_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _typed(value):
    """A scalar as YAML 1.2 reads it: numbers (1e-05 too), booleans, null; other text kept."""
    import yaml
    if not isinstance(value, str):
        return value
    if _NUMBER.fullmatch(value):
        return float(value)
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        return value
    return parsed if isinstance(parsed, (int, float, bool)) or parsed is None else value


def typed_overrides(tree):
    """Snakemake's `--config` reads nested values with YAML's base loader, every scalar a
    string ("64", "1.0e-6"): this gives them their types, so that `--config workflow='{ranks:
    2}'` means what `--set workflow.ranks=2` means."""
    if isinstance(tree, dict):
        return {k: typed_overrides(v) for k, v in tree.items()}
    if isinstance(tree, list):
        return [typed_overrides(v) for v in tree]
    return _typed(tree)


def with_sets(base: dict, items) -> dict:
    """`base` with the `--set KEY=VALUE` overrides of `items` merged over it, in order."""
    for item in items:
        base = merge_overrides(base, set_override(item))
    return base


def set_override(text: str) -> dict:
    """`--set a.b.c=VALUE` -> {"a": {"b": {"c": VALUE}}}, VALUE parsed as YAML."""
    import yaml
    key, sep, value = text.partition("=")
    if not sep or not key or any(not part for part in key.split(".")):
        raise ConfigError(f"argument --set has value {text!r}; allowed: KEY=VALUE with a dotted "
                          "config key, e.g. numerics.paper.c0_m_s=0.3")
    tree: dict = typed_overrides(yaml.safe_load(value))   # YAML 1.1 reads 1e-05 as a string
    for part in reversed(key.split(".")):
        tree = {part: tree}
    return tree


# The segment drive is refreshed about every DRIVE_REFRESH_S, within DRIVE_REFRESH_SPREAD
# (dcmdt.lammps_input). The schedule changes over seconds, so a spread of 0.25 (7.5-12.5 ms)
# would serve as well and saves steps: 0.6 % at CFL 0.25 (522 instead of 525 per output
# interval at quick), 3.4 % at CFL 0.3. Kept at 0: any change of dt moves the chaotic
# trajectories, and the discovery's one-replicate noise floor did not survive that (measured:
# docs/engine.md section 6).
DRIVE_REFRESH_S = 0.01
DRIVE_REFRESH_SPREAD = 0.0


def _refresh_steps(dt: float) -> int:
    """Steps per drive refresh where dt is not chosen to align with it."""
    return max(1, round(DRIVE_REFRESH_S / dt))


def _time_step(spacing: float, h: float, c0: float, nu: float, cfl: float,
               output_interval: float, drive_aligned: bool = True) -> tuple[float, int]:
    """(dt, steps per drive refresh): the largest dt within the acoustic CFL and viscous limits
    that divides the output interval into a whole number of drive refreshes (each a whole
    number of steps). Every time the run stops at (settling stages, checkpoints: multiples of
    the output interval) is then a refresh step, so a run resumed from any checkpoint repeats
    the uninterrupted one bit for bit on one MPI rank (measured: docs/engine.md; a misaligned
    checkpoint re-samples the drive at the restart step and the chaotic particle noise amplifies
    the difference). Of the refresh counts within the spread the one needing the fewest steps
    is taken (with a spread of 0.25 at quick and CFL 0.3: 435 steps per output interval in 29
    refreshes of 15 steps, where 25 refreshes need 450), the one nearest DRIVE_REFRESH_S among
    equals."""
    dt_max = min(cfl * h / c0, 0.125 * h * h / nu)
    n_min = math.ceil(output_interval / dt_max - 1e-9)
    if not drive_aligned:
        dt = output_interval / n_min
        return dt, _refresh_steps(dt)
    nominal = output_interval / DRIVE_REFRESH_S
    lo = math.ceil(nominal / (1 + DRIVE_REFRESH_SPREAD) - 1e-9)
    hi = math.floor(nominal / (1 - DRIVE_REFRESH_SPREAD) + 1e-9)
    counts = range(lo, hi + 1) if 1 <= lo <= hi else (max(1, round(nominal)),)
    n, _, r = min((r * math.ceil(n_min / r), abs(r - nominal), r) for r in counts)
    return output_interval / n, n // r


# adaptive_tone with a wave: the stiffer equation of state a full, closed lumen needs (measured:
# c0 = 5 m/s crosses the density bound on both waves; 10 m/s completes the fast one)
ADAPTIVE_TONE_MIN_C0_M_S = 10.0


def resolve(cfg: Mapping, for_run: bool = True) -> SimulationParams:
    """Map a validated config to the engine's typed, fully derived parameters, with the model
    extensions of `effects` applied (all off: exactly the baseline's parameters).
    `for_run=False` (`dcmdt geometry`) skips the checks that only a run needs."""
    from . import effects as fx       # effects needs nothing from here but ConfigError: late
    run_cfg = cfg["run"]
    geometry = geometry_params(cfg)
    fname = run_cfg["fluid"]
    f = cfg["fluid"]
    try:
        eff = fx.resolve_effects(cfg, fname, geometry.segments)
    except fx.EffectError as exc:
        raise ConfigError(str(exc)) from None
    fluid = FluidParams(
        name=fname, rho0_kg_m3=f["rho_kg_m3"][fname], viscosity_pa_s=f["viscosity_pa_s"][fname],
        power_law_K_pa_s_n=f["power_law_K_pa_s_n"][fname], power_law_n=f["power_law_n"][fname],
        volume_ml=fluid_volume_ml(cfg, run_cfg["fill"]) * (1.0 + eff.fill_error),
        gravity_m_s2=f["gravity_m_s2"], gravity_direction=fx.gravity_direction(eff.tilt_deg))
    mem = dict(cfg["membrane"])
    if eff.membrane_stiffness_scale != 1.0:
        s_ = eff.membrane_stiffness_scale
        mem["k_bond_n_m"] *= s_
        mem["drive_stiffness_n_m"] *= s_
        mem["drive_damping_kg_s"] *= math.sqrt(s_)      # same damping ratio
    membrane = MembraneParams(**mem)
    m = cfg["motility"]
    start = m["start_s"] + eff.timing_offset_s
    if start < 0:
        raise ConfigError(f"config key 'effects.timing_offset_s' has value {eff.timing_offset_s!r}; "
                          f"allowed: >= {-m['start_s']:g} s, minus motility.start_s (the wave "
                          "cannot start before the settling phase ends; raise motility.start_s)")
    # contraction amplitude factor per segment: occlusion_scale x segment irregularity
    factors = tuple(round(eff.occlusion_scale * x, 9) for x in eff.segment_factors)
    peak = m["contraction_occlusion"] * max(factors)
    if peak >= 0.95:
        raise ConfigError(f"config key 'effects.occlusion_scale' has value {eff.occlusion_scale!r} "
                          f"(with segment factors up to {max(eff.segment_factors)}): a peak "
                          f"occlusion of {peak:.3f}; allowed: peak occlusion < 0.95")
    motility = MotilityParams(
        pattern=m["pattern"], speed_name=run_cfg["speed"], speed_m_s=m["speed_m_s"][run_cfg["speed"]],
        **{k: m[k] for k in ("relaxation_occlusion", "contraction_occlusion", "relax_phase",
                             "relaxed_hold_phase", "contract_phase", "contracted_hold_phase",
                             "slow_relax_phase", "table_csv", "direction", "waves", "rest_s")},
        start_s=start, segment_factors=None if all(x == 1.0 for x in factors) else factors)
    nset = cfg["numerics"][run_cfg["numerics"]]
    spacing = cfg["resolution"]["fluid_spacing_m"]
    if eff.adaptive_tone:
        from .geometry import adaptive_lumen_radius
        geometry = adaptive_lumen_radius(geometry, spacing, fluid.volume_ml,
                                         cfg["numerics"]["wall"]["cutoff_over_ring_spacing"])
    h = nset["h_over_spacing"] * spacing
    nu = fluid.kinematic_viscosity_m2_s
    if "dt_s" in nset:
        dt = nset["dt_s"]
        drive_every = _refresh_steps(dt)
    else:
        dt, drive_every = _time_step(spacing, h, nset["c0_m_s"], nu, nset.get("cfl", 0.1),
                                     run_cfg["output_interval_s"],
                                     cfg["numerics"].get("drive_aligned_time_step", True))
    # Monaghan's alpha for the target kinematic viscosity, nu = alpha h c0 / 10 (paper eq. 11).
    alpha = 10.0 * nu / (h * nset["c0_m_s"])
    wall = cfg["numerics"]["wall"]
    rc = wall["cutoff_over_ring_spacing"] * geometry.ring_spacing_m
    # Soft wall E = A[1 + cos(pi r / rc)] peaks at F = pi A / rc; it must hold the pressure of a
    # full lumen of fluid acting on one fluid particle's face (SPEC 1.5: scale with the weight).
    p_max = fluid.rho0_kg_m3 * fluid.gravity_m_s2 * 2 * geometry.lumen_radius_m
    soft_A = wall["force_safety"] * p_max * spacing ** 2 * rc / math.pi
    # No-slip drag: a pairwise friction gamma comparable to the viscous coupling of a fluid pair
    # (for the fluid viscosity; lammps_input scales it to the Morris coefficient in use),
    # ~ eta * spacing (force per relative velocity across one spacing).
    gamma = wall["friction_over_viscosity"] * fluid.viscosity_pa_s * spacing * 10.0
    # Fluid-fluid core repulsion (anti-clumping): Lucy's kernel gradient vanishes at r -> 0, so
    # nothing keeps two fluid particles apart once they are pressed together (into the soft
    # wall's pockets between membrane particles, measured: docs/engine.md). A harmonic core
    # E = k (r_c - r)^2 for r < r_c, with the soft wall's peak force pi A / rc at r = 0; pairs
    # at the fluid's own spacing never feel it.
    core_rc = nset.get("core_range_over_spacing", 0.0) * spacing
    core_k = (math.pi * soft_A / rc) / (2.0 * core_rc) if core_rc > 0 else 0.0
    numerics = NumericsParams(
        name=run_cfg["numerics"], c0_m_s=nset["c0_m_s"], density=nset["density"],
        viscosity=nset["viscosity"], fluid_spacing_m=spacing, h_m=h,
        h_density_m=nset.get("h_density_over_spacing", nset["h_over_spacing"]) * spacing,
        dt_s=dt, drive_refresh_steps=drive_every, monaghan_alpha=alpha,
        morris_viscosity_pa_s=_kernel_table(nset, "morris_viscosity_pa_s").get(
            fname, fluid.viscosity_pa_s),
        morris_from_config=bool(_kernel_table(nset, "morris_viscosity_pa_s")),
        morris_effective_pa_s=_kernel_table(nset, "morris_effective_pa_s").get(fname),
        hydrostatic_initial_density=nset["hydrostatic_initial_density"],
        density_bound=nset["density_bound"], wall_cutoff_m=rc, wall_soft_A_J=soft_A,
        wall_friction_gamma_kg_s=gamma,
        wall_friction_cutoff_m=rc + wall["friction_reach_over_spacing"] * spacing,
        core_range_m=core_rc, core_k_n_m=core_k, settle_s=cfg["numerics"]["settle_s"],
        settle_damping_per_s=cfg["numerics"]["settle_damping_kg_s_per_kg"],
        neighbor_skin_m=cfg["numerics"]["neighbor_skin_over_h"] * h,
        kernel=nset.get("kernel", "lucy"),
        fluid_mass_factor=_fluid_mass_factor(nset),
        hydrostatic_subtraction=bool(nset.get("hydrostatic_subtraction", False)),
        hydrostatic_level=nset.get("hydrostatic_level", "fixed"),
        traction_softness_over_spacing=nset.get("traction_softness_over_spacing", 3.0),
        rest_density=nset.get("rest_density", "hydrostatic"),
        wall_fill_reach_over_spacing=nset.get("wall_fill_reach_over_spacing", 0.0))
    if numerics.wall_fill_reach_over_spacing > 0 and (not numerics.hydrostatic_subtraction
                                                      or numerics.density != "summation"):
        raise ConfigError(
            f"config key 'numerics.{run_cfg['numerics']}.wall_fill_reach_over_spacing' has value "
            f"{numerics.wall_fill_reach_over_spacing!r} with hydrostatic_subtraction "
            f"{str(numerics.hydrostatic_subtraction).lower()} and density "
            f"{numerics.density!r}; allowed: 0, or a reach > 0 with hydrostatic_subtraction true "
            "and density 'summation' (the plugin's summation density and momentum carry it)")
    if numerics.rest_density != "hydrostatic" and (not numerics.hydrostatic_subtraction
                                                   or numerics.hydrostatic_initial_density):
        raise ConfigError(
            f"config key 'numerics.{run_cfg['numerics']}.rest_density' has value "
            f"{numerics.rest_density!r} with hydrostatic_subtraction "
            f"{str(numerics.hydrostatic_subtraction).lower()} and hydrostatic_initial_density "
            f"{str(numerics.hydrostatic_initial_density).lower()}; allowed: 'hydrostatic', or "
            "'uniform' with hydrostatic_subtraction true and hydrostatic_initial_density false "
            "(the fluid it describes is uncompressed at rest)")
    if numerics.hydrostatic_level != "fixed" and not numerics.hydrostatic_subtraction:
        raise ConfigError(
            f"config key 'numerics.{run_cfg['numerics']}.hydrostatic_level' has value "
            f"{numerics.hydrostatic_level!r} with hydrostatic_subtraction false; allowed: "
            "'fixed', or 'surface' or 'traction' with hydrostatic_subtraction true (it is that "
            "subtraction's level)")
    for key, value, off in (("kernel", numerics.kernel, "lucy"),
                            ("hydrostatic_subtraction", numerics.hydrostatic_subtraction, False)):
        if value != off and (numerics.viscosity != "morris" or (
                key == "kernel" and numerics.density != "summation")):
            dens = " and density 'summation'" if key == "kernel" else ""
            raise ConfigError(
                f"config key 'numerics.{run_cfg['numerics']}.{key}' has value {value!r} with "
                f"viscosity {numerics.viscosity!r} and density {numerics.density!r}; allowed: "
                f"{off!r}, or another value with viscosity 'morris'{dens} "
                "(the plugin styles that carry it)")
    if numerics.density == "continuity" and numerics.viscosity != "morris":
        raise ConfigError(
            f"config key 'numerics.{run_cfg['numerics']}.density' has value 'continuity' with "
            f"viscosity {numerics.viscosity!r}; allowed: 'summation', or 'continuity' with "
            "viscosity 'morris' (the plugin's continuity update and momentum style; fix sph's "
            "own density kicks grow acoustic modes, docs/engine.md 2)")
    duration = run_cfg["duration_s"]
    if duration == "auto":
        from .motility import schedule_for   # motility needs these dataclasses: import late
        end = schedule_for(motility, geometry).end_s
        duration = math.ceil(end / run_cfg["output_interval_s"]) * run_cfg["output_interval_s"]
    run = RunParams(profile=cfg.get("profile", "custom"), duration_s=duration,
                    **{k: run_cfg[k] for k in ("output_interval_s", "ovito_interval_s",
                                               "checkpoint_interval_s", "thermo_interval_s",
                                               "leak_tolerance_particles", "seed",
                                               "initial_jitter_over_spacing")})
    if (for_run and eff.adaptive_tone and duration > start
            and numerics.c0_m_s < ADAPTIVE_TONE_MIN_C0_M_S):
        raise ConfigError(
            f"config key 'numerics.{numerics.name}.c0_m_s' has value {numerics.c0_m_s!r} with "
            f"effects.adaptive_tone and a wave that starts at {start:g} s of a {duration:g} s run: "
            "the adapted lumen is full and closed at the flexure, so a contraction compresses "
            "its content (at 5 m/s the density bound is crossed on both waves, docs/extensions.md); "
            f"allowed: c0_m_s >= {ADAPTIVE_TONE_MIN_C0_M_S:g} (e.g. --set "
            f"numerics.{numerics.name}.c0_m_s={ADAPTIVE_TONE_MIN_C0_M_S:g}), or a run that ends "
            "before the wave (--duration <= motility.start_s)")
    return SimulationParams(geometry, fluid, membrane, motility, numerics, run, eff)
