"""The kernel analysis behind the clustering diagnosis (dcmdt.kernels, docs/engine.md 7),
checked against exact transforms and the known positive-definiteness results."""
from __future__ import annotations

import numpy as np
import pytest

from dcmdt import kernels


def test_fourier_transform_of_the_top_hat_is_exact():
    # a uniform ball: 3 (sin x - x cos x) / x^3
    kh = np.array([0.5, 2.0, 7.0, 15.0])
    exact = 3 * (np.sin(kh) - kh * np.cos(kh)) / kh ** 3
    got = kernels.fourier_3d(lambda q: np.where(q < 1, 1.0, 0.0), kh, samples=20001)
    assert got == pytest.approx(exact, abs=2e-4)


def test_lucy_is_not_positive_definite_in_3d_and_wendland_is():
    kh = np.linspace(0.05, 60.0, 3000)
    lucy = kernels.fourier_3d(kernels.lucy, kh)
    wend = kernels.fourier_3d(kernels.wendland_c2, kh)
    assert lucy.min() < -1e-3              # -0.17 % of its integral
    assert wend.min() > -1e-6              # zero within the quadrature's error


def test_cluster_prediction_at_the_support_of_the_measured_clusters():
    """At 2.4 spacings, the default support until 2026-12-22, where the clusters were measured."""
    pred = kernels.cluster_prediction(2.4)
    assert pred["kh_min"] == pytest.approx(10.23, abs=0.05)
    # clusters ~1.5 spacings apart holding ~3 particles (measured in the twin: clusters of 3-4)
    assert pred["wavelength_over_spacing"] == pytest.approx(1.47, abs=0.02)
    assert 3.0 < pred["particles_per_cluster"] < 3.5


def test_density_kernels_are_normalised_as_the_plugin_writes_them():
    """The constants of dcmdt/plugin (sph/rhosum's quartic 2.1541870227, Wendland's 21/(2 pi))
    against the exact integrals: int_0^1 q^2 (1 - q^2)^4 dq = 1/3 - 4/5 + 6/7 - 4/9 + 1/11 and
    int_0^1 q^2 (1 - q)^4 (1 + 4q) dq = 1/42."""
    quartic = 1 / (4 * np.pi * (1 / 3 - 4 / 5 + 6 / 7 - 4 / 9 + 1 / 11))
    assert kernels.normalisation_3d(kernels.quartic) == pytest.approx(quartic, rel=1e-9)
    assert quartic == pytest.approx(2.1541870227086614782, rel=1e-15)
    assert kernels.normalisation_3d(kernels.wendland_c2) == pytest.approx(21 / (2 * np.pi), rel=1e-9)


def test_lattice_density_tends_to_one_with_the_support():
    """A normalised smooth kernel summed over a lattice converges to its integral: at 6 spacings
    within 1e-3 of rho0; at the engine's 2.4 the quartic reads 0.64 % and Wendland 1.75 % high
    (the start the Wendland scheme's fluid mass corrects, config.NumericsParams)."""
    for kernel in ("lucy", "wendland"):
        assert kernels.lattice_density(kernel, 6.0) == pytest.approx(1.0, abs=1e-3)
    assert kernels.lattice_density("lucy", 2.4) == pytest.approx(1.0064, abs=1e-4)
    assert kernels.lattice_density("wendland", 2.4) == pytest.approx(1.0175, abs=1e-4)


def test_wall_fill_scale_matches_a_flat_wall_in_the_continuum():
    """A wall that fills the kernel (docs/engine.md 7): the factor on a wall particle's mass that
    makes the walls give a first-layer particle the density the fluid beyond the boundary would.
    Checked on a nearly flat wall (a cylinder of radius 2000 spacings) of densely spaced wall
    particles, where both of the function's sums have independent forms: the fluid beyond the
    boundary (half a spacing away) is half of the lattice sum less its own layer, by the
    lattice's mirror symmetry, and a wall of areal density 1/a^2 at distance d gives
    (2 pi / a^2) C / H^3 int_d^H W(r/H) r dr. Tolerance 1 %: the continuum integral against
    the wall lattice's discrete sum at a = s / 4, and the cylinder's curvature (< 0.1 %)."""
    s, support, wall_support, standoff = 1.0, 2.0, 3.5, 2.5
    a, radius = 0.25, 2000.0
    per_ring = int(round(2 * np.pi * radius / a))
    ring = 2 * np.pi * radius / per_ring          # the arc spacing, = a to 1e-6
    ratio = 3.0                                    # wall mass over fluid mass
    got = kernels.wall_fill_scale("lucy", s, support, wall_support, standoff, radius, per_ring,
                                  ring, ratio, samples=2)
    shape = kernels.quartic
    c = kernels.normalisation_3d(shape)
    g = np.arange(-2, 3) * s
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    w = c * shape(np.sqrt(X ** 2 + Y ** 2 + Z ** 2) / support) / support ** 3
    missing = 0.5 * (w.sum() - w[:, :, 2].sum())
    r = np.linspace(standoff, wall_support, 20001)
    walls = (2 * np.pi / (a * ring)) * c / wall_support ** 3 * np.trapezoid(
        shape(r / wall_support) * r, r) * ratio
    assert abs(got - missing / walls) < 0.01 * (missing / walls)
