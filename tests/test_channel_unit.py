"""The 2D channel's wave tables and propagation model (issue 7; Alexiadis, Tables 1-3,
eqs. 1-11): pure numpy, checked against the paper's printed tables and closed forms."""
from __future__ import annotations

import math

import numpy as np
import pytest

from dcmdt.channel import analysis as an
from dcmdt.channel.wave import ChannelWave, subperiods_per_wave, wave_table

# the explicit rows of the paper's tables (pockets 0 ... 5; Table 1 prints 0 ... 4)
TABLE_1 = [[0, 0, 0, 0, 0], [1, -1, 0, 0, 0], [1, 0, 0, 0, 0], [0, 1, -1, 0, 0],
           [0, 1, 0, 0, 0], [0, 0, 1, -1, 0], [0, 0, 1, 0, 0]]
TABLE_3 = [[0, 0, 0, 0, 0, 0], [1, -1, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], [1, 1, -1, 0, 0, 0],
           [1, 1, 0, 0, 0, 0], [1, 1, 1, -1, 0, 0], [0, 1, 1, 0, 0, 0], [0, 1, 1, 1, -1, 0],
           [0, 0, 1, 1, 0, 0], [0, 0, 1, 1, 1, -1]]


def test_generated_tables_equal_the_papers_cell_by_cell():
    old, new = wave_table(9, "old"), wave_table(9, "new")
    assert old.shape == new.shape == (23, 10)
    np.testing.assert_array_equal(old[:7, :5], TABLE_1)
    np.testing.assert_array_equal(new[:10, :6], TABLE_3)


@pytest.mark.parametrize("wave,hold", [("old", 2), ("new", 5)])
def test_every_pocket_runs_the_haustrum_dynamics_shifted_by_two_subperiods(wave, hold):
    t = wave_table(9, wave)
    for k in range(1, 10):
        col = t[:, k]
        start = 2 * k - 1
        expected = [-1, 0] + [1] * hold
        got = col[start:start + 2 + hold].tolist()
        assert got == expected[:len(got)], (k, got)
        assert not col[:start].any()                   # at rest before its turn
    assert t[1:1 + hold, 0].tolist() == [1] * hold      # pocket 0: no relaxation, the wall


def test_period_and_speed():
    assert subperiods_per_wave(9) == 23
    w = ChannelWave(n_last=9, subperiod_s=0.5, pocket_length_m=0.02)
    assert w.period_s == pytest.approx(11.5)
    assert w.speed_m_s == pytest.approx(10 * 0.02 / 11.5)          # eq. 1
    assert ChannelWave.for_speed(w.speed_m_s).subperiod_s == pytest.approx(0.5)
    np.testing.assert_array_equal(w.state(0.75), w.table()[1])
    np.testing.assert_array_equal(w.state(11.5 + 0.75), w.table()[1])   # waves repeat


def test_bad_wave_and_n_are_rejected_by_name():
    with pytest.raises(ValueError, match="wave has value 'fast'"):
        wave_table(9, "fast")
    with pytest.raises(ValueError, match="N has value 0"):
        wave_table(0)


@pytest.mark.parametrize("alpha", [0.05, 0.1, 0.3, 0.6, 0.9])
def test_pouring_series_equals_closed_form(alpha):
    assert an.pouring_series(alpha, 9, 0.02) == pytest.approx(
        an.pouring_closed_form(alpha, 9, 0.02), rel=1e-12)


def test_pouring_approximation_error_for_n_9():
    """Eq. 7 drops (N + 1) alpha^(N+1) - N alpha^(N+2): negligible at the paper's alpha ~ 0.1
    (9e-9 relative), 1.4e-4 at 0.3, 1.1 % at 0.5, 60 % at 0.8 (the numbers docs/channel.md
    quotes)."""
    assert abs(an.pouring_approximation_error(0.1, 9)) < 1e-8
    exact_05 = (0.5 - 10 * 0.5 ** 10 + 9 * 0.5 ** 11) / 0.5
    assert an.pouring_approximation_error(0.5, 9) == pytest.approx(1.0 / exact_05 - 1, rel=1e-9)
    assert an.pouring_approximation_error(0.5, 9) == pytest.approx(0.0109, abs=1e-4)
    assert an.pouring_approximation_error(0.8, 9) == pytest.approx(0.602, abs=1e-3)


def test_pouring_and_surfing_velocities():
    """alpha 0.1, N 9: u_S is about one order of magnitude above u_P (section 4.2)."""
    vw = 0.0145
    up, us = an.pouring_velocity(0.1, vw, 9), an.surfing_velocity(0.1, vw)
    assert up == pytest.approx(0.1 / 0.9 * vw / 10)
    assert us / up == pytest.approx((1 - 0.1) * 10)          # (1 - alpha)(N + 1) = 9


def test_groups():
    g = an.groups(u_front_m_s=1e-3, nu_m2_s=1e-6, uplift_m=0.01, level_m=0.0081,
                  wave_speed_m_s=0.0145)
    assert g.Re == pytest.approx(20.0)
    assert g.Ga == pytest.approx(1e-6 * 9.81 / 1e-12)
    assert g.Fr == pytest.approx(0.0145 / math.sqrt(9.81 * 0.01))
    assert g.Lambda == pytest.approx(0.01 / 0.0081)


def test_front_velocity_detects_the_level_drop():
    """x_F sampled at wave ends: slope 1 mm/s for 4 waves, then 2 mm/s (fluid lost): the
    initial slope is returned with its window; a straight run uses every wave."""
    T = 10.0
    t = np.linspace(0, 8 * T, 801)
    straight = 1e-3 * t
    fit = an.front_velocity(t, straight, T)
    assert fit.u_front_m_s == pytest.approx(1e-3) and fit.waves_used == 8
    assert not fit.breakpoint_detected
    kinked = np.where(t <= 4 * T, 1e-3 * t, 4e-2 + 2e-3 * (t - 4 * T))
    fit = an.front_velocity(t, kinked, T)
    assert fit.u_front_m_s == pytest.approx(1e-3, rel=1e-9)
    assert fit.waves_used == 4 and fit.breakpoint_detected
    rng = np.random.default_rng(1)                    # pulses of +-20 %: no false knee
    noisy = np.interp(t, np.arange(9) * T,
                      np.concatenate([[0], np.cumsum(1e-2 * (1 + 0.2 * rng.uniform(-1, 1, 8)))]))
    fit = an.front_velocity(t, noisy, T)
    assert not fit.breakpoint_detected and fit.u_front_m_s == pytest.approx(1e-3, rel=0.1)


def test_alpha_from_first_pocket_inverts_the_pouring_model():
    n_p = 1000
    counts = n_p * (1 - 0.12) ** np.arange(1, 6)
    assert an.alpha_from_first_pocket(counts, n_p, 5) == pytest.approx(0.12, rel=1e-9)


def test_classification():
    assert an.classify(1.0, 1.1, reynolds=0.5) == "pouring"
    assert an.classify(3.0, 1.0, reynolds=5.0) == "effective surfing"
    assert an.classify(0.2, 1.0, reynolds=0.1) == "ineffective surfing"


def test_pocket_counts_and_pet_profile():
    b = 0.02
    x = np.array([0.0, 0.009, 0.011, 0.05, 0.18, 0.3])
    c = an.pocket_counts(x, 9, b, overflowed=2)
    assert c.tolist() == [2, 1, 0, 1, 0, 0, 0, 0, 0, 2, 2]      # 0.3 m clips to pocket 9
    assert c.sum() == len(x) + 2
    p = an.pet_profile(c[:-1], normalise_first=0.2)
    assert p[0] == pytest.approx(0.2) and p.sum() == pytest.approx(1.0)


def test_channel_config_is_checked_before_any_run():
    """A level at or below the folds and a tracer pocket outside the channel stop with the
    key, the value and what is allowed (dcmdt.channel.setup)."""
    from dcmdt.channel.setup import channel_run
    from dcmdt.config import ConfigError, load_config

    with pytest.raises(ConfigError, match=r"channel\.run\.level_m.*0\.003.*above the pocket depth"):
        channel_run(load_config("test", {"channel": {"run": {"level_m": 0.003}}}))
    with pytest.raises(ConfigError, match=r"channel\.run\.tracer_pockets.*\[0, 12\].*0 \.\.\. 9"):
        channel_run(load_config("test", {"channel": {"run": {"tracer_pockets": [0, 12]}}}))
    r = channel_run(load_config("test"))
    assert r.wave.period_s == pytest.approx(23 * r.wave.subperiod_s)
    assert r.wave.speed_m_s == pytest.approx(0.1)
    assert r.physics.push_force_n == pytest.approx(0.01 * 530.0)


def test_channel_geometry_has_no_overlaps_and_counts():
    """Particles at least 0.6 spacing apart, fluid clear of the walls by the repulsion range's
    spacing, tracers = the fluid of pocket 0, one bond/angle type per distinct rest value."""
    from scipy.spatial import cKDTree

    from dcmdt.channel.geometry import FLUID, ChannelGeometry, build
    g = ChannelGeometry()
    p = build(g, (0, 5))
    d, _ = cKDTree(p.position_m).query(p.position_m, k=2)
    assert d[:, 1].min() > 0.6 * g.membrane_spacing_m
    fluid = p.atom_type == FLUID
    dw, _ = cKDTree(p.position_m[~fluid]).query(p.position_m[fluid])
    assert dw.min() >= 0.999 * g.fluid_spacing_m
    x = p.position_m[:, 0]
    in0 = fluid & (np.abs(x) < g.pocket_length_m / 2)
    assert ((p.tracer == 1) == in0).all()
    assert (p.tracer == 2).sum() > 0
    assert p.bonds[:, 0].max() == len(p.bond_length_m)


@pytest.mark.parametrize("override", [{}, {"channel": {"run": {"wave_speed_m_s": 0.2}}},
                                      {"channel": {"run": {"output_interval_s": 0.07}}}])
def test_frames_fall_on_the_wave_start_and_every_wave_end(override):
    """The frame schedule of a channel run (dcmdt.channel.lammps): every output interval, and
    on the settling's end and every wave's end (within one step of j T_w), at the stable time
    step; the dump's next-step expression, evaluated as LAMMPS does after each frame, visits
    exactly those steps."""
    from dcmdt.channel.lammps import _frame_schedule, clock
    from dcmdt.channel.setup import channel_run
    from dcmdt.config import load_config

    r = channel_run(load_config("test", override))
    c = clock(r.geometry, r.physics, r.wave, 3, r.output_interval_s)
    assert c.dt_s == r.physics.dt_s(r.geometry)
    assert c.wave_ends[0] == c.settle and c.wave_ends[-1] == c.total and len(c.wave_ends) == 4
    for j, e in enumerate(c.wave_ends):
        assert abs((e - c.settle) * c.dt_s - j * r.wave.period_s) <= c.dt_s
    expr = _frame_schedule(c)
    step, visited = 0, [0]
    while True:
        step = int(eval(expr, {"floor": math.floor, "step": step,
                               "ternary": lambda x, y, z: y if x else z}))
        if step > c.total:
            break
        visited.append(step)
    expected = sorted(set(range(0, c.total + 1, c.output_every)) | set(c.wave_ends))
    assert visited == expected
