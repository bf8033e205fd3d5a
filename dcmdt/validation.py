"""The validation study (SPEC 3, issue 5): design points, TSS, main effects, ANOVA, USP II,
`validation_metrics.json` and its regression check. Plumbing for the Snakemake workflow; the
statistics are `dcmdt.stats`, the metrics `dcmdt.metrics`.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from . import stats


@dataclass(frozen=True)
class Condition:
    speed: str
    fluid: str
    fill: float

    @property
    def name(self) -> str:
        return f"{self.speed}_{self.fluid}_fill{self.fill:g}"

    def as_dict(self) -> dict:
        return {"speed": self.speed, "fluid": self.fluid, "fill": self.fill}


def design(workflow_cfg: dict) -> list[Condition]:
    """The 2^3 full-factorial design of workflow.design, in a fixed order."""
    d = workflow_cfg["design"]
    return [Condition(s, f, float(v)) for s, f, v in itertools.product(d["speed"], d["fluid"],
                                                                       d["fill"])]


def condition_named(workflow_cfg: dict, name: str) -> Condition:
    for c in design(workflow_cfg):
        if c.name == name:
            return c
    raise KeyError(f"no design point named {name!r}; allowed: "
                   f"{[c.name for c in design(workflow_cfg)]}")


def _finite(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else round(float(x), 6)


def assemble(conditions: list[Condition], twin_dirs: dict[str, Path],
             measured_dirs: dict[str, Path], slices: list[int], response_segment: int,
             window_s: float, profile: str) -> tuple[dict, dict[str, pd.DataFrame]]:
    """validation_metrics.json content and the tables behind it, from each condition's
    `dcmdt metrics` directories (twin run: sources twin and twin_scanner; measured data set)."""
    rows, design_rows, tss_rows = [], [], []
    for c in conditions:
        tw = pd.read_csv(twin_dirs[c.name] / "metrics.csv")
        ms = pd.read_csv(measured_dirs[c.name] / "metrics.csv")
        tw_sum = pd.read_csv(twin_dirs[c.name] / "contraction.csv")
        ms_sum = pd.read_csv(measured_dirs[c.name] / "contraction.csv")
        for seg in slices:
            m = ms[ms.segment == seg].sort_values("time_s")
            times = m.time_s.to_numpy()
            x = m.mean_velocity_cm_s.to_numpy()
            y_twin = stats.window_means(tw[(tw.source == "twin") & (tw.segment == seg)], times,
                                        window_s)
            ys = tw[(tw.source == "twin_scanner") & (tw.segment == seg)].set_index("time_s")
            y_scan = ys.reindex(times).mean_velocity_cm_s.to_numpy()
            t_row = tw_sum[(tw_sum.source == "twin") & (tw_sum.segment == seg)].iloc[0]
            m_row = ms_sum[ms_sum.segment == seg].iloc[0]
            rec = {**c.as_dict(), "segment": int(seg),
                   "tss_mean_velocity": _finite(stats.tss(y_scan, x)),
                   "tss_mean_velocity_twin_resolution": _finite(stats.tss(y_twin, x)),
                   "dynamics": int(len(times)),
                   "peak_antegrade_cm_s": _finite(t_row.peak_antegrade_cm_s),
                   "peak_backflow_cm_s": _finite(t_row.peak_backflow_cm_s),
                   "peak_bottom_wall_shear_s": _finite(t_row.peak_bottom_wall_shear_rate_s),
                   "contraction_mean_bottom_wall_shear_s":
                       _finite(t_row.mean_bottom_wall_shear_rate_contraction_s),
                   "measured_peak_antegrade_cm_s": _finite(m_row.peak_antegrade_cm_s),
                   "measured_peak_backflow_cm_s": _finite(m_row.peak_backflow_cm_s),
                   "measured_peak_bottom_wall_shear_s": _finite(m_row.peak_bottom_wall_shear_rate_s),
                   "measured_contraction_mean_bottom_wall_shear_s":
                       _finite(m_row.mean_bottom_wall_shear_rate_contraction_s)}
            rows.append(rec)
            tss_rows.append({**c.as_dict(), "segment": int(seg),
                             "tss_twin_scanner": rec["tss_mean_velocity"],
                             "tss_twin_resolution": rec["tss_mean_velocity_twin_resolution"],
                             "dynamics": rec["dynamics"]})
            if seg == response_segment:
                design_rows.append({**c.as_dict(),
                                    "twin": rec["contraction_mean_bottom_wall_shear_s"],
                                    "measured": rec["measured_contraction_mean_bottom_wall_shear_s"],
                                    "twin_peak": rec["peak_bottom_wall_shear_s"],
                                    "measured_peak": rec["measured_peak_bottom_wall_shear_s"]})
    des = pd.DataFrame(design_rows)
    # a metrics-only measurement without wall shear rates has no response: its ANOVA and main
    # effects are skipped, and the report says so
    sources = [src for src in ("twin", "measured") if des[src].notna().all()]
    skipped = [] if "measured" in sources else [
        "measured ANOVA and main effects: the measured data sets carry no bottom-wall shear "
        f"rate at segment {response_segment} (metrics-only data without the wall-shear column)"]
    result = {"profile": profile, "response": f"mean bottom-wall shear rate during local "
                                              f"contraction at segment {response_segment} (1/s)",
              "conditions": rows,
              "anova": {src: stats.anova(des, src) if src in sources else None
                        for src in ("twin", "measured")},
              "main_effects": {src: stats.main_effects(des, src) if src in sources else None
                               for src in ("twin", "measured")},
              "skipped": skipped,
              "uspii": [{**{k: r[k] for k in ("speed", "fluid", "fill")},
                         "equivalent_rpm": _finite(stats.equivalent_rpm(r["measured_peak"])),
                         "peak_bottom_wall_shear_s": _finite(r["measured_peak"]),
                         "twin_equivalent_rpm": _finite(stats.equivalent_rpm(r["twin_peak"])),
                         "twin_peak_bottom_wall_shear_s": _finite(r["twin_peak"])}
                        for r in design_rows]}
    result["uspii_reaches_50rpm"] = {
        "measured": any((u["equivalent_rpm"] or 0) >= 50 for u in result["uspii"]),
        "twin": any((u["twin_equivalent_rpm"] or 0) >= 50 for u in result["uspii"])}
    return result, {"design": des, "tss": pd.DataFrame(tss_rows), "conditions": pd.DataFrame(rows)}


# --- regression against a golden file ---------------------------------------------------------

# (relative, absolute) tolerance per metric: twin runs repeat to round-off on one machine; the
# tolerances allow another CPU's floating point (chaotic particle noise) without hiding a change
# of the physics (e.g. a viscosity or a wave shifted by a few per cent).
TOLERANCES = {"tss_mean_velocity": (0.25, 0.02), "tss_mean_velocity_twin_resolution": (0.25, 0.02),
              "peak_antegrade_cm_s": (0.15, 0.03), "peak_backflow_cm_s": (0.15, 0.03),
              "peak_bottom_wall_shear_s": (0.15, 0.2),
              "contraction_mean_bottom_wall_shear_s": (0.15, 0.1),
              "measured_peak_antegrade_cm_s": (1e-6, 1e-6), "measured_peak_backflow_cm_s": (1e-6, 1e-6),
              "measured_peak_bottom_wall_shear_s": (1e-6, 1e-6),
              "measured_contraction_mean_bottom_wall_shear_s": (1e-6, 1e-6),
              "effect": (0.25, 0.1), "p": (0.0, 0.2), "equivalent_rpm": (0.15, 1.0),
              "twin_equivalent_rpm": (0.15, 1.0)}


def _close(new, old, rel: float, ab: float) -> bool:
    if old is None or new is None:
        return old is None and new is None
    return abs(new - old) <= ab + rel * abs(old)


def regression(new: dict, golden: dict) -> list[str]:
    """Every metric that moved beyond its tolerance, named (empty: the run reproduces)."""
    moved = []
    key = lambda r: (r["speed"], r["fluid"], float(r["fill"]), r.get("segment"))
    old_rows = {key(r): r for r in golden["conditions"]}
    new_rows = {key(r): r for r in new["conditions"]}
    for k in sorted(set(old_rows) | set(new_rows), key=str):
        if k not in new_rows or k not in old_rows:
            moved.append(f"condition {k}: {'missing' if k not in new_rows else 'new'}")
            continue
        for metric, (rel, ab) in TOLERANCES.items():
            if metric in old_rows[k] and not _close(new_rows[k].get(metric), old_rows[k][metric],
                                                    rel, ab):
                moved.append(f"conditions {k} {metric}: {old_rows[k][metric]} -> "
                             f"{new_rows[k].get(metric)} (tolerance {rel:g} rel + {ab:g})")
    for src in ("twin", "measured"):
        for f in stats.FACTORS:
            for metric in ("effect", "p"):
                rel, ab = TOLERANCES[metric]
                o, n = golden["anova"][src][f][metric], new["anova"][src][f][metric]
                if not _close(n, o, rel, ab):
                    moved.append(f"anova {src} {f} {metric}: {o} -> {n} "
                                 f"(tolerance {rel:g} rel + {ab:g})")
    old_u = {key({**u, "segment": None}): u for u in golden["uspii"]}
    for u in new["uspii"]:
        o = old_u.get(key({**u, "segment": None}))
        for metric in ("equivalent_rpm", "twin_equivalent_rpm"):
            rel, ab = TOLERANCES[metric]
            if o is not None and not _close(u.get(metric), o.get(metric), rel, ab):
                moved.append(f"uspii {key({**u, 'segment': None})[:3]} {metric}: "
                             f"{o.get(metric)} -> {u.get(metric)}")
    return moved


