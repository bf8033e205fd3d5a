"""Model extensions (issue 3) without LAMMPS: parsing, validation, the identity when off, and
the signatures that follow from the parameters alone (schedules, particle counts, viscosity
law, the strain-rate estimator of the rheology classes)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dcmdt import geometry as geo
from dcmdt import lammps_input as li
from dcmdt.config import merge_overrides as _merge
from dcmdt.config import ConfigError, load_config, motility_preset, resolve
from dcmdt.effects import EffectError, effect_override
from dcmdt.motility import schedule_for
from dcmdt.rheology import classes_for, shear_rate_of, velocity_gradient

from .conftest import run_cli


def params(*effects: str, profile: str = "quick", **run):
    o: dict = {"run": run} if run else {}
    for e in effects:
        o = _merge(o, effect_override(e))
    return resolve(load_config(profile, o))


def lammps_files(p, tmp_path):
    particles = geo.build(p.geometry, p.numerics, p.fluid.volume_ml,
                          p.run.initial_jitter_over_spacing, p.run.seed, p.fluid.gravity_direction)
    plan = li.make_plan(p)
    sch = schedule_for(p.motility, p.geometry, t0=p.numerics.settle_s)
    li.write_data(tmp_path / "system.data", particles, p)
    return (li.input_script(p, particles, sch, plan, "system.data", 0),
            (tmp_path / "system.data").read_text())


def test_all_extensions_off_is_the_baseline(tmp_path):
    """Every extension given explicitly at its identity value: the same parameters and the
    same LAMMPS input and data, byte for byte, as the baseline (so identical results: the
    engine is deterministic, docs/engine.md)."""
    base = params()
    off = params("rheology=newtonian", "timing_offset_s=0", "occlusion_scale=1",
                 "segment_irregularity=0", "tilt_deg=0", "membrane_stiffness_scale=1",
                 "fill_error=0", "adaptive_tone=false")
    assert off.effects.active() == [] and base.effects.active() == []
    assert dataclasses.asdict(off) == dataclasses.asdict(base)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    assert lammps_files(base, tmp_path / "a") == lammps_files(off, tmp_path / "b")


@pytest.mark.parametrize("effect, key", [
    ("rheology.n=0", "effects.rheology.n"),
    ("rheology.n=-0.5", "effects.rheology.n"),
    ("rheology.K=-0.1", "effects.rheology.K_pa_s_n"),
    ("tilt_deg=95", "effects.tilt_deg"),
    ("tilt_deg=-91", "effects.tilt_deg"),
    ("occlusion_scale=0", "effects.occlusion_scale"),
    ("fill_error=0.7", "effects.fill_error"),
    ("rheology=bingham", "effects.rheology.model"),
])
def test_invalid_values_name_the_key(effect, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        params(effect)


def test_caps_in_the_wrong_order_are_rejected():
    with pytest.raises(ConfigError, match="eta_min_pa_s < eta_max_pa_s"):
        params("rheology=power_law", "rheology.eta_min=0.5", "rheology.eta_max=0.1")


def test_unknown_extension_name_is_rejected_with_the_allowed_names():
    with pytest.raises(EffectError, match="allowed: NAME=VALUE with NAME one of .*tilt_deg"):
        effect_override("viscosity_scale=2")


def test_cli_rejects_before_any_run(tmp_path):
    out = tmp_path / "never"
    proc = run_cli("simulate", "--profile", "test", "--effect", "tilt_deg=120", "--out", str(out),
                   check=False)
    assert proc.returncode == 2
    assert "effects.tilt_deg" in proc.stderr and "<= 90" in proc.stderr
    assert not out.exists()
    proc = run_cli("simulate", "--profile", "test", "--effect", "nonsense=1", "--out", str(out),
                   check=False)
    assert proc.returncode == 2 and "allowed: NAME=VALUE" in proc.stderr


def test_timing_offset_shifts_every_segment_exactly():
    base, late = params(), params("timing_offset_s=1.5")
    sb = schedule_for(base.motility, base.geometry)
    sl = schedule_for(late.motility, late.geometry)
    for k in range(1, 11):
        for key in ("relax_start_s", "relaxed_s", "contracted_s", "released_s"):
            assert sl.events(k)[key] - sb.events(k)[key] == pytest.approx(1.5, abs=1e-9)


def test_negative_offset_beyond_the_wave_start_is_rejected():
    with pytest.raises(ConfigError, match="effects.timing_offset_s"):
        params("timing_offset_s=-1")


def test_adaptive_tone_with_a_wave_needs_the_stiffer_fluid():
    """A full lumen closed at the flexure: a contraction compresses the content, which at
    c0 = 5 m/s crosses the density bound (measured, docs/extensions.md). Refused before a run,
    naming the key and what is allowed; at rest, or at 10 m/s, accepted."""
    with pytest.raises(ConfigError, match=r"numerics\.consistent\.c0_m_s.*allowed: c0_m_s >= 10"):
        params("adaptive_tone=true")
    assert _adaptive_at_rest().effects.adaptive_tone
    # `dcmdt geometry` has no wave: its parameters skip the run's checks
    assert resolve(load_config("quick", effect_override("adaptive_tone=true")),
                   for_run=False).effects.adaptive_tone
    o = _merge(effect_override("adaptive_tone=true"), {"numerics": {"consistent": {"c0_m_s": 10}}})
    assert resolve(load_config("quick", o)).effects.adaptive_tone


def test_occlusion_scale_and_irregularity_scale_the_contraction():
    p = params("occlusion_scale=0.8")
    sch = schedule_for(p.motility, p.geometry)
    assert all(sch.events(k)["contraction"] == pytest.approx(0.48) for k in range(1, 11))
    assert all(sch.events(k)["relaxation"] == pytest.approx(-0.20) for k in range(1, 11))
    q = params("segment_irregularity=0.05", "segment_irregularity.seed=7")
    f = np.array(q.motility.segment_factors)
    assert f.shape == (10,) and (np.abs(f - 1) <= 0.05).all() and f.std() > 0.005
    assert params("segment_irregularity=0.05", "segment_irregularity.seed=7"
                  ).motility.segment_factors == tuple(f)       # seeded: reproducible
    sch = schedule_for(q.motility, q.geometry)
    assert [sch.events(k)["contraction"] for k in range(1, 11)] == pytest.approx(0.6 * f)
    explicit = params("segment_irregularity=" + ",".join(["1.1"] * 5 + ["0.9"] * 5))
    assert explicit.motility.segment_factors == (1.1,) * 5 + (0.9,) * 5


def test_irregularity_list_must_have_one_factor_per_segment():
    with pytest.raises(ConfigError, match="one per segment"):
        params("segment_irregularity=1.1,0.9")


def test_fill_error_changes_the_particle_count_accordingly():
    base = geo.build((p0 := params()).geometry, p0.numerics, p0.fluid.volume_ml)
    p1 = params("fill_error=0.1")
    more = geo.build(p1.geometry, p1.numerics, p1.fluid.volume_ml)
    assert more.fluid_particles / base.fluid_particles == pytest.approx(1.1, abs=1.0 / 2341)


def test_tilt_rotates_gravity_and_fills_level():
    p = params("tilt_deg=10")
    gx, gy, gz = p.fluid.gravity_direction
    assert (gx, gy, gz) == pytest.approx((-math.sin(math.radians(10)), 0, -math.cos(math.radians(10))))
    parts = geo.build(p.geometry, p.numerics, p.fluid.volume_ml,
                      gravity_direction=p.fluid.gravity_direction)
    fluid = parts.position_m[parts.atom_type == geo.FLUID]
    level = geo.fluid_height(fluid, p.fluid.gravity_direction)
    # filled from the bottom up against gravity: no particle higher than the level
    assert level.max() <= parts.fluid_level_z_m
    # the flexure end raised: the fluid gathers at the caecum end
    flat = geo.build(p.geometry, p.numerics, p.fluid.volume_ml)
    assert fluid[:, 0].mean() < flat.position_m[flat.atom_type == geo.FLUID, 0].mean() - 0.01
    stand = params("tilt_deg=90")
    assert stand.fluid.gravity_direction == (-1.0, 0.0, 0.0)


def test_stiffness_scale_scales_tether_and_bonds():
    base, stiff = params(), params("membrane_stiffness_scale=4")
    assert stiff.membrane.drive_stiffness_n_m == pytest.approx(4 * base.membrane.drive_stiffness_n_m)
    assert stiff.membrane.k_bond_n_m == pytest.approx(4 * base.membrane.k_bond_n_m)
    assert stiff.membrane.drive_damping_kg_s == pytest.approx(2 * base.membrane.drive_damping_kg_s)


def _adaptive_at_rest():
    """adaptive_tone on a run that ends before the wave (a wave needs c0 >= 10 m/s)."""
    o = _merge(effect_override("adaptive_tone=true"), {"motility": {"start_s": 10.0},
                                                       "run": {"duration_s": 1.0}})
    return resolve(load_config("quick", o))


def test_adaptive_tone_shrinks_the_lumen_to_the_content():
    p = _adaptive_at_rest()
    g = p.geometry
    parts = geo.build(g, p.numerics, p.fluid.volume_ml)
    cutoff = load_config("quick")["numerics"]["wall"]["cutoff_over_ring_spacing"]
    capacity = geo.lattice_capacity(g, p.numerics.fluid_spacing_m, cutoff)
    smaller = geo.lattice_capacity(g, p.numerics.fluid_spacing_m, cutoff, g.lumen_radius_m - 1e-4)
    # the smallest lumen (0.1 mm steps) whose lattice holds the content (at 4 mm spacing the
    # lattice grows by whole rings of sites: 90 % of it is filled at fill 0.6)
    assert smaller < parts.fluid_particles <= capacity
    assert parts.fluid_particles / capacity > 0.85
    assert g.lumen_radius_m < 0.8 * params().geometry.lumen_radius_m


def test_motility_patterns_are_data():
    retro = resolve(load_config("quick", motility_preset("retrograde")))
    s = schedule_for(retro.motility, retro.geometry)
    assert s.events(10)["relax_start_s"] == pytest.approx(0.0)
    assert s.events(1)["relax_start_s"] > s.events(2)["relax_start_s"] > 0
    rep = resolve(load_config("quick", motility_preset("repeated")))
    s = schedule_for(rep.motility, rep.geometry)
    one = schedule_for(dataclasses.replace(rep.motility, waves=1), rep.geometry)
    period = one.end_s + 20.0
    for k in (1, 6):
        t = np.arange(0, s.end_s, 0.05)
        occ = s.target(t, k)
        peaks = t[1:-1][(occ[1:-1] > occ[:-2]) & (occ[1:-1] >= occ[2:]) & (occ[1:-1] > 0.59)]
        peaks = peaks[np.concatenate([[True], np.diff(peaks) > 1.0])]
        assert len(peaks) == 3
        assert np.diff(peaks) == pytest.approx([period, period], abs=0.06)
    haps = resolve(load_config("quick", motility_preset("haps")))
    assert schedule_for(haps.motility, haps.geometry).events(3)["contraction"] == pytest.approx(0.85)
    with pytest.raises(ConfigError, match="--motility"):
        motility_preset("peristaltic_rush")


def test_power_law_viscosity_inside_and_at_the_caps():
    p = params("rheology=power_law", fluid="HIVIS")
    r = p.effects.rheology
    assert (r.K_pa_s_n, r.n) == (0.20, 0.74)              # the fluid's measured K, n
    gd = np.array([0.1, 1.0, 10.0])
    assert r.viscosity(gd) == pytest.approx(0.20 * gd ** (0.74 - 1.0))
    assert r.viscosity(1e-9) == pytest.approx(r.eta_max_pa_s)
    assert r.viscosity(1e9) == pytest.approx(r.eta_min_pa_s)
    c = params("rheology=cross", "rheology.eta0=0.5", "rheology.eta_inf=0.01",
               "rheology.lambda=2", "rheology.m=0.6").effects.rheology
    assert c.viscosity(1.0) == pytest.approx(0.01 + 0.49 / (1 + 2 ** 0.6))


def test_viscosity_classes_keep_the_power_law_shape():
    p = params("rheology=power_law", fluid="HIVIS")
    c = classes_for(p)
    eta = np.array(c.eta_pa_s)
    assert eta[0] == pytest.approx(0.2 * 100 ** -0.26) and eta[-1] == pytest.approx(0.2 * 0.01 ** -0.26)
    scale = p.numerics.morris_viscosity_pa_s / p.fluid.viscosity_pa_s
    assert np.array(c.morris_pa_s) == pytest.approx(eta * scale)
    # nearest class in log: within half a class step
    step = math.log(eta[1] / eta[0])
    probe = np.exp(np.linspace(math.log(eta[0]), math.log(eta[-1]), 200))
    assert np.abs(np.log(eta[c.classify(probe)] / probe)).max() <= step / 2 + 1e-9
    assert classes_for(params()) is None


def test_strain_rate_estimator_is_exact_for_linear_flow_at_a_free_surface():
    s = 0.004
    g = np.arange(-6, 7) * s
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    x = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    x = x[x[:, 2] <= 0.0]                        # a free surface at z = 0 (truncated kernel)
    v = np.zeros_like(x)
    v[:, 0] = 2.0 * x[:, 2] + 0.3                # simple shear du/dz = 2 1/s
    gd = shear_rate_of(velocity_gradient(x, v, np.full(len(x), s ** 3), len(x), 2.4 * s))
    interior = np.abs(x[:, :2]).max(axis=1) < 4 * s     # away from the block's cut sides
    assert gd[interior] == pytest.approx(2.0, rel=1e-9)
