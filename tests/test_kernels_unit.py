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


def test_cluster_prediction_at_the_engine_support():
    pred = kernels.cluster_prediction(2.4)
    assert pred["kh_min"] == pytest.approx(10.23, abs=0.05)
    # clusters ~1.5 spacings apart holding ~3 particles (measured in the twin: clusters of 3-4)
    assert pred["wavelength_over_spacing"] == pytest.approx(1.47, abs=0.02)
    assert 3.0 < pred["particles_per_cluster"] < 3.5
