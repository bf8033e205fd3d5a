"""The channel's sweep (issue 7): the runs of config `channel.sweep` and what the paper reads
across them (section 4.5 and Figures 9-13). Pure python: it reads per-run channel_metrics.json,
never the simulator.

A sweep is a list of runs, each a set of `channel.run` keys over the profile's `channel.run`,
plus an optional grid (the cartesian product of lists of those keys: the paper's 104 runs).
Every run is named by the parameters that set it apart, so the name says what was run.
"""
from __future__ import annotations

import itertools
import math
import statistics

from ..config import ConfigError

SWEEP_KEYS = ("nu_m2_s", "level_m", "uplift_m", "wave_speed_m_s", "wave", "tracer_nu_m2_s")
GROUPS = ("alpha", "u_F_m_s", "u_P_m_s", "u_S_m_s", "Re", "Re_P", "Ga", "Fr", "Lambda", "mode",
          "fit_waves_used", "fit_waves_total", "fit_breakpoint_detected")


def run_name(run: dict) -> str:
    """nu1.0e-04_L0.81_V10_old[_tnu1.0e-05]: viscosity (m^2/s), level (cm), V_w (cm/s), wave, the
    tracers' own viscosity where set; h (cm) where it is not the 1 cm default."""
    name = (f"nu{run['nu_m2_s']:.1e}_L{run['level_m'] * 100:.3g}_V{run['wave_speed_m_s'] * 100:.3g}"
            f"_{run['wave']}")
    if abs(run["uplift_m"] - 0.01) > 1e-9:
        name += f"_h{run['uplift_m'] * 100:.3g}"
    if run.get("tracer_nu_m2_s"):
        name += f"_tnu{run['tracer_nu_m2_s']:.1e}"
    return name.replace("+", "")


def _check_keys(item: dict, where: str) -> None:
    for key in item:
        if key not in SWEEP_KEYS:
            raise ConfigError(f"config key '{where}.{key}' is not a sweep parameter; allowed: "
                              f"{', '.join(SWEEP_KEYS)}")


def sweep_runs(cfg: dict) -> dict[str, dict]:
    """{name: the full channel.run of that run} for config `channel.sweep` (runs + grid)."""
    sw, base = cfg["channel"]["sweep"], cfg["channel"]["run"]
    items = []
    for i, item in enumerate(sw.get("runs") or []):
        _check_keys(item, f"channel.sweep.runs[{i}]")
        items.append(dict(item))
    grid = sw.get("grid") or {}
    _check_keys(grid, "channel.sweep.grid")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"config key 'channel.sweep.grid.{key}' has value {values!r}; "
                              "allowed: a non-empty list")
    if grid:
        keys = list(grid)
        items += [dict(zip(keys, combo)) for combo in itertools.product(*grid.values())]
    runs: dict[str, dict] = {}
    for item in items:
        run = {**base, "waves": sw["waves"], "tracer_pockets": list(sw["tracer_pockets"]), **item}
        name = run_name(run)
        if name in runs:
            raise ConfigError(f"config key 'channel.sweep' lists the run {name} twice "
                              "(runs and grid overlap); allowed: each run once")
        runs[name] = run
    if not runs:
        raise ConfigError("config key 'channel.sweep' has no runs; allowed: a list 'runs' "
                          "and/or a 'grid'")
    return runs


def run_row(name: str, m: dict, status: dict) -> dict:
    """One run of channel_metrics.json: its parameters, its numerics' health and, per tracer
    group, alpha, u_F, u_P, u_S, Re, Re_P, Ga, Fr, Lambda and the mode."""
    run = m["parameters"]
    phys = run["physics"]
    return {"name": name, "nu_m2_s": phys["nu_m2_s"], "tracer_nu_m2_s": phys["tracer_nu_m2_s"],
            "level_m": run["geometry"]["level_m"], "wave": run["wave"]["wave"],
            "wave_speed_m_s": m["wave_speed_m_s"], "period_s": m["period_s"],
            "waves": run["waves"], "uplift_m": m["uplift_m"],
            "deleted_overflow": m["deleted_overflow"],
            "max_compression": status.get("max_compression"),
            "max_compressed_fraction": status.get("max_compressed_fraction"),
            "wall_seconds": status.get("wall_seconds"),
            "config_hash": status.get("config_hash"), "code_version": status.get("code_version"),
            "lammps_version": status.get("lammps_version"),
            "tracer_groups": {k: {q: g[q] for q in GROUPS} | {
                "pocket": int(k),
                "counts_after_last_wave": g["counts_after_wave"][str(g["fit_waves_total"])],
                "pet_profile_last_wave": g["pet_profile_last_wave"],
                "x_F_m": g["x_F_m"]} for k, g in m["tracer_groups"].items()}}


def _pairs(rows: list[dict], key: str) -> list[tuple[dict, dict]]:
    """Pairs of runs that differ in `key` only (the first value as listed is the reference)."""
    others = [k for k in ("nu_m2_s", "level_m", "wave_speed_m_s", "wave", "tracer_nu_m2_s")
              if k != key]
    out = []
    for a, b in itertools.combinations(rows, 2):
        if all(_same(a[k], b[k]) for k in others) and not _same(a[key], b[key]):
            out.append((a, b))
    return out


def _same(x, y) -> bool:
    if isinstance(x, float) and isinstance(y, float):
        return math.isclose(x, y, rel_tol=1e-9)
    return x == y


def findings(rows: list[dict]) -> dict:
    """What the paper reads across its sweep, on ours (pocket-0 tracers unless said):
    u_F / u_P by Re (Figure 9: u_P approximates u_F for Re > 1, u_F < u_P for Re < 1), old vs
    new wave (Figure 11), matched vs mismatched tracer viscosity (Figure 13) and the fifth
    pocket against the first (Figure 12)."""
    g0 = [(r, r["tracer_groups"]["0"]) for r in rows if "0" in r["tracer_groups"]]

    def ratio_range(sel):
        q = [g["u_F_m_s"] / g["u_P_m_s"] for _, g in sel if g["u_P_m_s"] > 0]
        return {"runs": len(sel), "runs_with_alpha_above_0": len(q),
                "u_F_over_u_P_min": min(q) if q else None,
                "u_F_over_u_P_max": max(q) if q else None,
                "u_F_over_u_P_median": statistics.median(q) if q else None,
                "runs_with_u_F_below_u_P": sum(v < 1 for v in q)}
    out = {"Re_above_1": ratio_range([x for x in g0 if x[1]["Re"] > 1]),
           "Re_below_1": ratio_range([x for x in g0 if x[1]["Re"] <= 1]),
           "modes": {m: sum(g["mode"] == m for _, g in g0)
                     for m in ("pouring", "effective surfing", "ineffective surfing")}}

    def compare(key, label_a, label_b, is_a, pocket="0"):
        res = []
        for a, b in _pairs(rows, key):
            if not is_a(a):
                a, b = b, a
            if pocket in a["tracer_groups"] and pocket in b["tracer_groups"]:
                ga, gb = a["tracer_groups"][pocket], b["tracer_groups"][pocket]
                res.append({label_a: a["name"], label_b: b["name"], "pocket": int(pocket),
                            f"u_F_{label_a}_m_s": ga["u_F_m_s"],
                            f"u_F_{label_b}_m_s": gb["u_F_m_s"],
                            f"alpha_{label_a}": ga["alpha"], f"alpha_{label_b}": gb["alpha"],
                            f"left_{label_a}": _left(ga), f"left_{label_b}": _left(gb)})
        return res
    is_old = lambda r: r["wave"] == "old"  # noqa: E731
    out["old_vs_new_wave"] = [c for p in ("0", "5") for c in compare("wave", "old", "new", is_old, p)]
    out["tracer_viscosity"] = compare("tracer_nu_m2_s", "matched", "mismatched",
                                      lambda r: not r["tracer_nu_m2_s"])
    by_name = {r["name"]: r for r in rows}
    for c in out["tracer_viscosity"]:
        c["viscosity_ratio"] = by_name[c["mismatched"]]["nu_m2_s"] / \
            by_name[c["mismatched"]]["tracer_nu_m2_s"]
    out["pocket5_vs_pocket0"] = [
        {"run": r["name"], "alpha_0": r["tracer_groups"]["0"]["alpha"],
         "alpha_5": r["tracer_groups"]["5"]["alpha"],
         "left_pocket_0": _left(r["tracer_groups"]["0"]),
         "left_pocket_5": _left(r["tracer_groups"]["5"])}
        for r in rows if {"0", "5"} <= set(r["tracer_groups"])]
    return out


def _left(group: dict) -> float:
    """Fraction of a group's tracers out of their starting pocket after the last wave."""
    counts = group["counts_after_last_wave"]
    total = sum(counts)
    return 1.0 - counts[group["pocket"]] / total if total else float("nan")
