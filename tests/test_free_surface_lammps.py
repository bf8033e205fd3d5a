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

