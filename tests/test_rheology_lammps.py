"""Shear-thinning rheology (issue 3, item 1) against the analytical steady pipe flow.

A straight pipe built by the twin's wall rules, periodic along its axis, driven by a body force,
at 2 mm fluid spacing (10 particles per radius) with the Morris coefficient calibrated at that
spacing: a power-law fluid's mean over centreline velocity is (n+1)/(3n+1) (Newtonian 1/2),
whatever K. The apparent viscosity tau(r)/|du/dr|, with tau = f r / 2 from the force balance,
is an independent rheometer reading of eta(gd). About 2 min per flow on 2 cores.
"""
from __future__ import annotations

import numpy as np
import pytest

from dcmdt.effects import effect_override
from dcmdt.verification import pipe_flow, pipe_params, power_law_pipe_ratio

pytestmark = [pytest.mark.lammps, pytest.mark.slow]


# The pipe at the kernel support of 2.4 spacings, where its wall gives Poiseuille at 2 mm and its
# Morris coefficients were pinned (dcmdt.verification.PIPE_MORRIS_2MM): this verifies the
# rheology classes, which do not depend on the support. At the default's 2.0 spacings (since
# 2026-12-22) the same Newtonian pipe, with the 2.4-pinned coefficients, read mean/centreline
# 0.430 (a thicker layer held at the wall; docs/extensions.md), not 0.5.
SUPPORT = {"numerics": {"consistent": {"h_over_spacing": 2.4}}}


def _pipe(fluid, model):
    p, _ = pipe_params(fluid, overrides={**effect_override(f"rheology={model}"), **SUPPORT})
    return p, pipe_flow(p, relax_times=6, average_s=1.0, length_rings=6, ranks=2)


# HIVIS (n 0.74): its power law is told from the Newtonian control beyond every tolerance below
# (mean/centreline 0.540 against 0.5, log-slope -0.26 against 0). LOVIS's (n 0.87: 0.518,
# -0.13) lies within about one tolerance of Newtonian, so it adds little, at 2.5 times HIVIS's
# cost (its slower viscous development); it passed these checks in every suite run until
# 2026-12-16 and is run by `python benchmarks/pipe_flow.py --fluid LOVIS --spacing 0.002
# --rheology power_law --length-rings 6` (and `newtonian`), the same flows.
@pytest.fixture(scope="module", params=["HIVIS"])
def pipes(request):
    return {"newtonian": _pipe(request.param, "newtonian"),
            "power_law": _pipe(request.param, "power_law")}


def _core(p, r):
    radius = np.array(r["profile_r_m"]) / p.geometry.lumen_radius_m
    use = (radius > 0.3) & (radius < 0.9)        # away from the centre (gd -> 0) and the wall
    return np.array(r["shear_rate_s"])[use], np.array(r["apparent_viscosity_pa_s"])[use]


def test_newtonian_control_is_poiseuille(pipes):
    _, r = pipes["newtonian"]
    assert r["ratio"] == pytest.approx(0.5, rel=0.03)


def test_power_law_mean_over_centreline_velocity(pipes):
    p, r = pipes["power_law"]
    n = p.effects.rheology.n
    assert r["ratio_expected"] == pytest.approx(power_law_pipe_ratio(n))
    assert r["ratio"] == pytest.approx(power_law_pipe_ratio(n), rel=0.03)


def test_apparent_viscosity_follows_the_power_law(pipes):
    """Between 0.3 R and 0.9 R the log-slope of tau/|du/dr| against gd is n - 1 (within 0.1),
    and its level relative to K gd^(n-1) is the Newtonian control's level relative to its
    viscosity (within 15 %): the classes carry the baseline's calibration, whatever the
    scheme's viscosity in this flow is (docs/extensions.md: it differs from the Kolmogorov
    calibration by 10-20 %)."""
    p, r = pipes["power_law"]
    rh = p.effects.rheology
    gd, eta = _core(p, r)
    slope = np.polyfit(np.log(gd), np.log(eta), 1)[0]
    assert slope == pytest.approx(rh.n - 1.0, abs=0.1)
    level = np.median(eta / (rh.K_pa_s_n * gd ** (rh.n - 1.0)))
    pn, rn = pipes["newtonian"]
    _, eta_n = _core(pn, rn)
    level_n = np.median(eta_n) / pn.fluid.viscosity_pa_s
    assert level == pytest.approx(level_n, rel=0.15)
