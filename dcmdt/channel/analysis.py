"""Mass propagation in the channel (Alexiadis, sections 2.4 and 4): front penetration and
velocity, the fraction alpha that leaves a pocket per haustrum period, the pouring and surfing
models, the dimensionless groups and the mode classification. Pure numpy: it reads tracer
positions, never the simulator.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

G_M_S2 = 9.81


def front_penetration(x_tracers_m: np.ndarray) -> float:
    """x_F = mean tracer position, measured from the centre of pocket 0 (eq. 2); tracers
    deleted by the overflow count at x_{N+1} = (N + 1) b (section 2.2), so pass them in."""
    return float(np.mean(x_tracers_m))


def pouring_series(alpha: float, n_last: int, b_m: float) -> float:
    """x_P = sum_{k=0}^{N} b k (1 - alpha) alpha^k (eq. 5), summed term by term."""
    return float(sum(b_m * k * (1.0 - alpha) * alpha ** k for k in range(n_last + 1)))


def pouring_closed_form(alpha: float, n_last: int, b_m: float) -> float:
    """x_P = b [alpha - (N + 1) alpha^(N+1) + N alpha^(N+2)] / (1 - alpha) (eq. 6)."""
    n = n_last
    return b_m * (alpha - (n + 1) * alpha ** (n + 1) + n * alpha ** (n + 2)) / (1.0 - alpha)


def pouring_approximation(alpha: float, b_m: float) -> float:
    """x_P ~ alpha / (1 - alpha) b (eq. 7, N -> infinity)."""
    return alpha / (1.0 - alpha) * b_m


def pouring_approximation_error(alpha: float, n_last: int) -> float:
    """Relative error of eq. 7 against the closed form eq. 6 (positive: eq. 7 over-predicts)."""
    exact = pouring_closed_form(alpha, n_last, 1.0)
    return (pouring_approximation(alpha, 1.0) - exact) / exact


def pouring_velocity(alpha: float, wave_speed_m_s: float, n_last: int) -> float:
    """u_P = alpha / (1 - alpha) V_w / (N + 1) (eq. 8)."""
    return alpha / (1.0 - alpha) * wave_speed_m_s / (n_last + 1)


def surfing_velocity(alpha: float, wave_speed_m_s: float) -> float:
    """u_S = alpha V_w (eq. 11)."""
    return alpha * wave_speed_m_s


@dataclass(frozen=True)
class Groups:
    Re: float
    Ga: float
    Fr: float
    Lambda: float


def groups(u_front_m_s: float, nu_m2_s: float, uplift_m: float, level_m: float,
           wave_speed_m_s: float, b_m: float = 0.02, g: float = G_M_S2) -> Groups:
    """Re = b u_F / nu, Ga = h^3 g / nu^2, Fr = V_w / sqrt(g h), Lambda = h / L (eq. 4)."""
    return Groups(Re=b_m * u_front_m_s / nu_m2_s, Ga=uplift_m ** 3 * g / nu_m2_s ** 2,
                  Fr=wave_speed_m_s / math.sqrt(g * uplift_m), Lambda=uplift_m / level_m)


@dataclass(frozen=True)
class FrontFit:
    """u_F from the initial linear part of x_F sampled at the end of every wave (the paper's
    convention, section 3.3), with the window that was detected."""
    u_front_m_s: float
    waves_used: int
    waves_total: int
    slope_all_m_s: float
    breakpoint_detected: bool


def front_velocity(t_s: np.ndarray, x_front_m: np.ndarray, period_s: float,
                   min_waves: int = 3, slope_change: float = 0.2,
                   slack_s: float = 0.0) -> FrontFit:
    """u_F: least-squares slope through the origin of x_F at t = j T_w over the initial
    linear part of the run (the paper's convention, section 3.3).

    x_F moves in pulses, one per wave, so it is sampled stroboscopically at the wave ends. The
    window is the whole run unless the slope changes: the level falls as fluid overflows
    (slope up) or the pockets become isolated pools (slope down; the paper's Figures 5b, c).
    Detection: a continuous two-piece line with its knee after wave k (k >= `min_waves`,
    at least two waves after it) is fitted for every k; the best knee is taken when the two
    slopes differ by more than `slope_change` (relative) and the knee removes at least half of
    the one-line misfit. A wave counts as complete when the run reaches its end within
    `slack_s` (a run's waves end on whole time steps: within one step of j T_w)."""
    t_s, x_front_m = np.asarray(t_s, float), np.asarray(x_front_m, float)
    n_waves = int(math.floor((t_s[-1] + slack_s) / period_s + 1e-9))
    if n_waves < 1:
        raise ValueError(f"run of {t_s[-1]:g} s holds no complete wave of {period_s:g} s")
    tj = np.arange(1, n_waves + 1) * period_s
    xj = np.interp(tj, t_s, x_front_m) - x_front_m[0]

    def through_origin(k: int) -> tuple[float, float]:
        s = float(tj[:k] @ xj[:k] / (tj[:k] @ tj[:k]))
        return s, float(((xj[:k] - s * tj[:k]) ** 2).sum())
    s_all, sse_all = through_origin(n_waves)
    best = None
    for k in range(min_waves, n_waves - 1):
        s1, sse1 = through_origin(k)
        dt, dx = tj[k:] - tj[k - 1], xj[k:] - s1 * tj[k - 1]
        s2 = float(dt @ dx / (dt @ dt))
        sse = sse1 + float(((dx - s2 * dt) ** 2).sum())
        if best is None or sse < best[0]:
            best = (sse, k, s1, s2)
    if best is not None:
        sse, k, s1, s2 = best
        if abs(s2 - s1) > slope_change * abs(s1) and sse <= 0.5 * sse_all:
            return FrontFit(s1, k, n_waves, s_all, True)
    return FrontFit(s_all, n_waves, n_waves, s_all, False)


def alpha_from_first_pocket(counts_pocket0: np.ndarray, n_tracers: int, waves: int) -> float:
    """alpha per haustrum period from the tracers still in pocket 0 after each wave: in the
    pouring model each wave moves a fraction alpha out of it, n_0(j) = (1 - alpha)^j n_P
    (Table 2); fitted on log n_0 over the first `waves` waves (through j = 0, n_P)."""
    n0 = np.asarray(counts_pocket0[:waves], float)
    j = np.arange(1, len(n0) + 1, dtype=float)
    keep = n0 > 0
    if not keep.any():
        return 1.0
    log_ratio = np.log(n0[keep] / n_tracers)
    return float(1.0 - math.exp(j[keep] @ log_ratio / (j[keep] @ j[keep])))


def classify(u_front_m_s: float, u_pouring_m_s: float, reynolds: float,
             pouring_band: float = 0.5) -> str:
    """The dominant propagation mode (section 4.4): `pouring` when u_F is within the band
    |ln(u_F / u_P)| <= ln(1 + pouring_band); otherwise surfing, `effective surfing` when
    Re > 1 (eq. 17) and `ineffective surfing` when not."""
    if u_pouring_m_s > 0 and u_front_m_s > 0 and \
            abs(math.log(u_front_m_s / u_pouring_m_s)) <= math.log(1.0 + pouring_band):
        return "pouring"
    return "effective surfing" if reynolds > 1.0 else "ineffective surfing"


def pocket_counts(x_m: np.ndarray, n_last: int, b_m: float, overflowed: int = 0) -> np.ndarray:
    """Tracers per pocket 0 ... N (pocket k spans (k - 1/2) b ... (k + 1/2) b around its centre
    k b) and, last, the overflow pocket N + 1 (deleted particles)."""
    idx = np.clip(np.floor(np.asarray(x_m) / b_m + 0.5).astype(int), 0, n_last)
    counts = np.bincount(idx, minlength=n_last + 1)[:n_last + 1]
    return np.append(counts, overflowed)


def pet_profile(counts: np.ndarray, normalise_first: float | None = None) -> np.ndarray:
    """PET-like concentration per pocket: counts / total; with `normalise_first`, pocket 0 is
    set to that value and the others rescaled to keep the total (the paper's Figure 4
    normalisation of N0, which its injection method cannot reproduce)."""
    c = np.asarray(counts, float)
    c = c / c.sum()
    if normalise_first is not None:
        rest = c[1:].sum()
        c = np.concatenate([[normalise_first], c[1:] * (1.0 - normalise_first) / rest])
    return c
