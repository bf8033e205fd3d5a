"""The standing wave's reading (dcmdt.verification.damped_cosine_fit) against signals whose
frequency and decay are known exactly."""
from __future__ import annotations

import numpy as np
import pytest

from dcmdt.verification import damped_cosine_fit


@pytest.mark.parametrize("omega, decay, phase, rel, dabs", [
    (25.3, 0.23, 0.0, 0.005, 0.1), (32.0, 2.1, 1.1, 0.005, 0.1), (26.0, -0.2, 2.0, 0.005, 0.1),
    # decaying at 7 1/s the signal sinks below the noise after ~0.4 s (three periods)
    (12.0, 7.0, -0.4, 0.02, 0.5)])
def test_damped_cosine_fit_recovers_frequency_and_decay(omega, decay, phase, rel, dabs):
    """Sampled as the standing wave is (every 5 ms over 1.2 s), with noise of 5 % of the
    amplitude and an offset: omega within 0.5 % and the decay within 0.1 1/s (the refined
    grid's steps are 0.25 % of the guess and 0.1 1/s); 2 % and 0.5 1/s where the signal
    decays into the noise within 0.4 s."""
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 1.2, 0.005)
    y = 1e-3 * np.exp(-decay * t) * np.cos(omega * t + phase) + 2e-5
    y += 5e-5 * rng.standard_normal(t.size)
    fit = damped_cosine_fit(t, y, omega_guess=25.3)
    assert fit["omega_rad_s"] == pytest.approx(omega, rel=rel)
    assert fit["decay_per_s"] == pytest.approx(decay, abs=dabs)
    assert fit["explained"] > 0.9


def test_damped_cosine_fit_of_a_creeping_mode_has_no_oscillation():
    """A mode that relaxes without oscillating (the over-damped surface of docs/engine.md 7)
    is not read as a wave at the guessed frequency: the fit finds a frequency far below it or
    a decay far above the viscous one."""
    t = np.arange(0.0, 1.2, 0.005)
    y = -1.6e-3 * t / 0.15 * np.exp(1.0 - t / 0.15)
    fit = damped_cosine_fit(t, y, omega_guess=25.3)
    assert fit["omega_rad_s"] < 0.6 * 25.3 or fit["decay_per_s"] > 5.0
