"""The channel's configuration (config.yaml `channel:`) to a ChannelRun."""
from __future__ import annotations

from ..config import ConfigError
from .geometry import ChannelGeometry
from .lammps import ChannelPhysics
from .run import ChannelRun
from .wave import HOLD_SUBPERIODS, ChannelWave


def run_config(cfg: dict) -> dict:
    """What defines one run (its config hash): channel.geometry, .physics and .run; not the
    sweep it is listed in, so that editing the sweep keeps its other runs."""
    return {k: v for k, v in cfg["channel"].items() if k != "sweep"}


def channel_run(cfg: dict) -> ChannelRun:
    """One run from the validated config's `channel` block (geometry, physics, run)."""
    c = cfg["channel"]
    geo, phys, run = c["geometry"], c["physics"], c["run"]
    if run["wave"] not in HOLD_SUBPERIODS:
        raise ConfigError(f"config key 'channel.run.wave' has value {run['wave']!r}; "
                          f"allowed: {sorted(HOLD_SUBPERIODS)}")
    n_last = int(geo["pockets"]) - 1
    bad = [k for k in run["tracer_pockets"] if not 0 <= k <= n_last]
    if bad:
        raise ConfigError(f"config key 'channel.run.tracer_pockets' has value "
                          f"{run['tracer_pockets']!r}; allowed: pockets 0 ... {n_last}, "
                          "at most two groups")
    g = ChannelGeometry(n_last=n_last, pocket_length_m=geo["pocket_length_m"],
                        pocket_depth_m=geo["pocket_depth_m"], level_m=run["level_m"],
                        fluid_spacing_m=geo["fluid_spacing_m"],
                        membrane_spacing_m=geo["membrane_spacing_m"], layers=3,
                        wall_height_m=geo["wall_height_m"])
    if run["level_m"] <= geo["pocket_depth_m"]:
        raise ConfigError(f"config key 'channel.run.level_m' has value {run['level_m']!r}; "
                          f"allowed: above the pocket depth {geo['pocket_depth_m']} m (the folds)")
    p = ChannelPhysics(nu_m2_s=run["nu_m2_s"], tracer_nu_m2_s=run["tracer_nu_m2_s"],
                       push_force_n=run["uplift_m"] * phys["push_force_per_uplift_n_m"],
                       **{k: v for k, v in phys.items() if k != "push_force_per_uplift_n_m"})
    w = ChannelWave.for_speed(run["wave_speed_m_s"], n_last, geo["pocket_length_m"], run["wave"])
    return ChannelRun(g, p, w, float(run["waves"]), float(run["output_interval_s"]),
                      tuple(run["tracer_pockets"]), int(run["seed"]), float(run["density_bound"]),
                      float(run["compressed_fraction_bound"]))
