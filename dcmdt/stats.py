"""Comparison statistics of the validation study (SPEC 3): TSS, main effects, ANOVA, USP II.

Inputs are the tidy tables of `dcmdt.metrics` (metrics.csv, contraction.csv) of the twin runs
and of the measured data sets, one per design point.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

FACTORS = ("speed", "fluid", "fill")
HIGH = {"speed": "fast", "fluid": "HIVIS"}       # fill: the larger level is high

# USP II paddle apparatus, tablet-surface shear rate vs paddle speed (Hopgood and Barker 2018,
# the paper's ref. 50): ~9 1/s at 25 rpm, 21.4 at 50, ~36 at 100 (SPEC 3).
USPII_RPM = (0.0, 25.0, 50.0, 100.0)
USPII_SHEAR_S = (0.0, 9.0, 21.4, 36.0)


def window_means(table: pd.DataFrame, times_s: np.ndarray, width_s: float,
                 column: str = "mean_velocity_cm_s") -> np.ndarray:
    """Mean of `column` over each window [t - w/2, t + w/2] (the rows are at interval
    mid-times, so the mean of the rows inside a window is the window mean)."""
    t = table["time_s"].to_numpy()
    v = table[column].to_numpy()
    out = []
    for tc in times_s:
        inside = (t > tc - width_s / 2) & (t < tc + width_s / 2)
        out.append(float(np.mean(v[inside])) if inside.any() else float("nan"))
    return np.asarray(out)


def tss(model: np.ndarray, measured: np.ndarray) -> float:
    """Total sum of squares TSS = sum_i (y_i - x_i)^2 (Schutt 2022, eq. 22), over the
    measurement's time points where both exist."""
    ok = np.isfinite(model) & np.isfinite(measured)
    return float(np.sum((model[ok] - measured[ok]) ** 2))


def high_level(factor: str, levels) -> object:
    if factor == "fill":
        return max(levels)
    return HIGH[factor]


def main_effects(design: pd.DataFrame, response: str) -> dict:
    """Per factor: mean response at each level (N = 4 each in the 2^3 design) and the effect,
    mean at the high level (fast, HIVIS, the larger fill) minus mean at the low level."""
    out = {}
    for f in FACTORS:
        levels = sorted(design[f].unique(), key=str)
        hi = high_level(f, levels)
        lo = [lv for lv in levels if lv != hi][0]
        m_hi = float(design.loc[design[f] == hi, response].mean())
        m_lo = float(design.loc[design[f] == lo, response].mean())
        out[f] = {"low": lo, "high": hi, "mean_low": m_lo, "mean_high": m_hi,
                  "effect": m_hi - m_lo,
                  "n_per_level": int((design[f] == hi).sum())}
    return out


def anova(design: pd.DataFrame, response: str) -> dict:
    """Main-effects ANOVA (statsmodels OLS, response ~ speed + fluid + fill, type II sums of
    squares): with the 8 runs of the 2^3 design it leaves 4 residual degrees of freedom (the
    interactions pooled into the error, SPEC 3). Returns per factor F, p and the effect."""
    import statsmodels.api as sm
    from statsmodels.formula.api import ols
    d = design[[*FACTORS, response]].copy()
    d["fill"] = d["fill"].astype(str)
    if d[response].isna().any():
        raise ValueError(f"ANOVA response {response!r} is missing for "
                         f"{int(d[response].isna().sum())} design points")
    fit = ols(f"{response} ~ C(speed) + C(fluid) + C(fill)", data=d).fit()
    table = sm.stats.anova_lm(fit, typ=2)
    effects = main_effects(design, response)
    out = {"residual_df": float(fit.df_resid)}
    for f in FACTORS:
        row = table.loc[f"C({f})"]
        out[f] = {"F": float(row["F"]), "p": float(row["PR(>F)"]),
                  "effect": effects[f]["effect"], "sum_sq": float(row["sum_sq"])}
    out["residual_sum_sq"] = float(table.loc["Residual", "sum_sq"])
    return out


def equivalent_rpm(shear_rate_s: float) -> float:
    """USP II paddle speed with the same tablet-surface shear rate: piecewise linear through the
    reference points (and through 0 at 0 rpm); beyond 100 rpm the last segment's slope."""
    if shear_rate_s is None or not math.isfinite(shear_rate_s):   # none measured
        return float("nan")
    x, y = USPII_SHEAR_S, USPII_RPM
    if shear_rate_s <= x[-1]:
        return float(np.interp(shear_rate_s, x, y))
    slope = (y[-1] - y[-2]) / (x[-1] - x[-2])
    return float(y[-1] + slope * (shear_rate_s - x[-1]))
