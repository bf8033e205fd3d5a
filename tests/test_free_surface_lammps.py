"""The twin's free surface against linear water-wave theory: a standing gravity wave
(dcmdt.verification.standing_wave) oscillates at omega = sqrt(g k tanh kH), the answer known
independently of any SPH choice. Measured at the paper's 2.35 mm (docs/engine.md 7, "A free
surface below the level has no weight")."""
from __future__ import annotations

import pytest

from dcmdt.config import load_config, resolve
from dcmdt.verification import standing_wave

pytestmark = pytest.mark.lammps


def _params(level: str):
    return resolve(load_config("paper", {
        "run": {"fluid": "LOVIS", "numerics": "consistent"},
        "numerics": {"consistent": {"hydrostatic_level": level}}}))


def test_standing_wave_with_the_surface_level_oscillates_at_the_theory_frequency():
    """With the subtraction's level following the free surface the wave's frequency is
    linear theory's within 6 % (measured +3 % at c0 = 5 m/s, +2 % at 10) and it neither
    decays faster than 2.5 1/s nor grows faster than 0.5 1/s (viscous theory: 0.23 1/s;
    measured -0.1 to 0.0)."""
    r = standing_wave(_params("surface"), ranks=2)
    assert r["omega_ratio"] == pytest.approx(1.0, abs=0.06)
    assert -0.5 <= r["decay_per_s"] <= 2.5
    assert r["explained"] > 0.9



@pytest.mark.parametrize("profile, density", [("paper", "summation"), ("quick", "continuity")])
def test_standing_wave_with_the_surface_traction_oscillates_at_the_theory_frequency(profile,
                                                                                   density):
    """With the weightless fluid whose free surface carries its weight as a potential
    (`hydrostatic_level: traction`, docs/engine.md 7) the wave's frequency is linear theory's
    within 5 % (measured on one rank: -0.4 % with the summation density at the paper's 2.35 mm,
    -2.2 % with the continuity density at quick's 4 mm) and its decay stays below 3 1/s
    (viscous theory 0.22-0.23; measured 1.8 and 0.8 1/s); the default's fixed level creeps
    at 0.57 x and 0.24 x."""
    p = resolve(load_config(profile, {
        "run": {"fluid": "LOVIS", "numerics": "consistent"},
        "numerics": {"consistent": {"hydrostatic_level": "traction", "density": density}}}))
    # quick: the wave's box at 4 mm (benchmarks/standing_wave.py --profile quick), whose
    # continuity coefficients the profile carries
    box = {"wavelength_cells": 24, "depth_cells": 8} if profile == "quick" else {}
    r = standing_wave(p, ranks=2, **box)
    assert r["omega_ratio"] == pytest.approx(1.0, abs=0.05)
    assert -0.5 <= r["decay_per_s"] <= 3.0
    assert r["explained"] > 0.9
