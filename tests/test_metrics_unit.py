"""The twin's own slice metrics (dcmdt.metrics.particle_metrics) on a field with a known answer:
a linear shear flow on a lattice, for which the kernel-corrected SPH gradient is exact and the
flow rate is the midpoint rule of a linear integrand (exact)."""
from __future__ import annotations

import numpy as np
import pytest

from dcmdt.metrics import particle_metrics


def test_linear_shear_flow_gives_its_shear_rate_and_flow_rate():
    s, rho0, gamma, u0 = 0.004, 1017.0, 3.0, 0.01     # m, kg/m3, 1/s, m/s
    i = np.arange(-6, 6) + 0.5                          # x: two lattice layers inside |x| <= 4 mm
    j = np.arange(-4, 4) + 0.5                          # y: 8 columns
    k = np.arange(0, 6) + 0.5                           # z: 6 layers above z = 0
    X, Y, Z = np.meshgrid(i * s, j * s, k * s, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    vel = np.zeros_like(pos)
    vel[:, 0] = u0 + gamma * pos[:, 2]
    # a particle of mass 0.98 rho0 s^3 at density 0.98 rho0 has the volume s^3 (the volume is
    # mass / density: rho0 s^3 / density would be 2 % off)
    m = particle_metrics(pos, vel, np.full(len(pos), 0.98 * rho0), 0.0, 2 * s, s, 2.4 * s,
                         0.98 * rho0 * s ** 3)
    assert m["samples"] == 2 * 8 * 6
    # the corrected gradient is exact for a linear field, at the block's faces too; the bottom
    # layer (one particle per column) carries du/dz = gamma like every other
    assert m["bottom_wall_shear_rate_s"] == pytest.approx(gamma, rel=1e-6)
    assert m["max_shear_rate_s"] == pytest.approx(gamma, rel=1e-6)
    # flow rate: the cross-section 8 s x 6 s times the mean velocity u0 + gamma 3 s
    area = (8 * s) * (6 * s)
    assert m["flow_rate_ml_s"] == pytest.approx(area * (u0 + 3 * gamma * s) * 1e6, rel=1e-12)
