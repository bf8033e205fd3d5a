"""Each model extension's signature in a short real LAMMPS run on the `test` profile (issue 3).

Runs without a wave hold the wave back with `motility.start_s` (the fluid settles and rests).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from dcmdt import trajectory
from dcmdt.config import merge_overrides as _merge
from dcmdt.config import load_config, resolve
from dcmdt.effects import effect_override
from dcmdt.trajectory import read_dump

from .conftest import simulate, start_simulation

pytestmark = pytest.mark.lammps

AT_REST = ("--set", "motility.start_s=10", "--duration", "0.75")


def _params(*effects):
    o: dict = {"motility": {"start_s": 10.0}, "run": {"duration_s": 0.75}}     # AT_REST
    for e in effects:
        o = _merge(o, effect_override(e))
    return resolve(load_config("test", o))


def _crossing(out, segment, level, rising):
    """First time the achieved occlusion of `segment` crosses `level` (linear interpolation)."""
    wd = pd.read_csv(out / "wall_displacement.csv")
    d = wd[wd.segment == segment]
    t, o = d.time_s.to_numpy(), d.occlusion.to_numpy()
    hit = np.flatnonzero((o[:-1] < level) & (o[1:] >= level)) if rising else \
        np.flatnonzero((o[:-1] > level) & (o[1:] <= level))
    i = hit[0]
    return t[i] + (level - o[i]) * (t[i + 1] - t[i]) / (o[i + 1] - o[i])


def test_every_extension_off_gives_the_baseline_run_bit_for_bit(runs_dir):
    a = runs_dir / "fx_base"
    b = runs_dir / "fx_identity"
    simulate(a, "--profile", "test", "--duration", "0.25", "--ranks", "2")
    simulate(b, "--profile", "test", "--duration", "0.25", "--ranks", "2",
             "--effect", "rheology=newtonian", "--effect", "timing_offset_s=0",
             "--effect", "occlusion_scale=1", "--effect", "tilt_deg=0",
             "--effect", "membrane_stiffness_scale=1", "--effect", "fill_error=0")
    fa, fb = list(trajectory.frames(a, wave_only=False)), list(trajectory.frames(b, wave_only=False))
    assert len(fa) == len(fb) > 0
    for x, y in zip(fa, fb):
        assert np.array_equal(x.position_m, y.position_m)
        assert np.array_equal(x.velocity_m_s, y.velocity_m_s)


@pytest.fixture(scope="module")
def late_and_weak(runs_dir):
    """One run with both schedule effects, the wave 0.5 s late and its contractions x 0.8:
    the offset moves every target in time, the scale multiplies the contractions only (the
    relaxation stays at -0.2), so each effect is read where the other does not act."""
    out = runs_dir / "fx_offset_scaled"
    simulate(out, "--profile", "test", "--speed", "fast", "--duration", "5.5", "--ranks", "2",
             "--effect", "timing_offset_s=0.5", "--effect", "occlusion_scale=0.8")
    return out


def test_timing_offset_shifts_the_achieved_wall_motion(fast_run, late_and_weak):
    """Relaxations cross -0.1 0.5 s later; segment 1's contraction crosses its midpoint (-0.2
    to +0.6 in the baseline, to +0.48 at scale 0.8) 0.5 s later: a smoothstep and the wall's
    linear response to it reach half their amplitude at the same time whatever the amplitude."""
    base, _ = fast_run
    for seg, level, scaled, rising in ((1, -0.1, -0.1, False), (1, 0.2, 0.14, True),
                                       (2, -0.1, -0.1, False)):
        shift = _crossing(late_and_weak, seg, scaled, rising) - _crossing(base, seg, level, rising)
        assert shift == pytest.approx(0.5, abs=0.03), (seg, level)


def test_occlusion_scale_scales_the_achieved_peak(fast_run, late_and_weak):
    base, _ = fast_run
    peak = lambda d: pd.read_csv(d / "wall_displacement.csv").query("segment == 1").occlusion.max()
    assert peak(late_and_weak) == pytest.approx(0.48, abs=0.03)
    assert peak(late_and_weak) / peak(base) == pytest.approx(0.8, abs=0.04)


def _hydrostatic_com_x(p, volume_m3):
    """Centre of mass (x) of a level fluid volume in the tilted compartment, by quadrature:
    the region r <= R between the caecum cap's and the weir's boundaries below the plane
    -g_hat . r = H, with H such that the region holds the volume."""
    g = p.geometry
    offset = p.numerics.wall_cutoff_m - 0.5 * p.numerics.fluid_spacing_m
    R = g.lumen_radius_m
    dx, dyz = 1e-3, 5e-4
    x = np.arange(offset, g.weir_x_m - offset, dx) + dx / 2
    c = np.arange(-R, R, dyz) + dyz / 2
    Y, Z = np.meshgrid(c, c, indexing="ij")
    inside = Y ** 2 + Z ** 2 <= R * R
    z = Z[inside]
    gx, _, gz = p.fluid.gravity_direction
    height = -(gx * x[:, None] + gz * z[None, :])          # (nx, n_cells)
    cell = dx * dyz * dyz
    lo, hi = height.min(), height.max()
    for _ in range(60):
        H = 0.5 * (lo + hi)
        if (height <= H).sum() * cell < volume_m3:
            lo = H
        else:
            hi = H
    mask = height <= H
    return float((x[:, None] * mask).sum() / mask.sum())


@pytest.fixture(scope="module")
def at_rest(runs_dir):
    """The test profile at rest, no effect: the flat tank of the tilt test and the unit
    stiffness of the membrane test (an effect at its identity value is this run bit for bit:
    test_every_extension_off_gives_the_baseline_run_bit_for_bit)."""
    out = runs_dir / "fx_flat"
    simulate(out, "--profile", "test", "--ranks", "2", *AT_REST)
    return out


def test_tilt_moves_the_centre_of_mass_as_hydrostatics_says(at_rest, runs_dir):
    flat, tilted = at_rest, runs_dir / "fx_tilt"
    simulate(tilted, "--profile", "test", "--ranks", "2", *AT_REST, "--effect", "tilt_deg=3")
    com = lambda d: list(trajectory.frames(d, wave_only=False))[-1].position_m[:, 0].mean()
    p0, p3 = _params(), _params("tilt_deg=3")
    volume = p0.fluid.volume_ml * 1e-6
    expected = _hydrostatic_com_x(p3, volume) - _hydrostatic_com_x(p0, volume)
    measured = com(tilted) - com(flat)
    assert expected < -0.01                       # the flexure raised: fluid towards the caecum
    assert measured == pytest.approx(expected, rel=0.15)


def _max_sag(out, p):
    meta_dt = p.numerics.dt_s
    R_p = p.geometry.lumen_radius_m + p.numerics.wall_cutoff_m - 0.5 * p.numerics.fluid_spacing_m
    sag = 0.0
    for path in sorted((out / "ovito").glob("*.gz")):
        for step, cols, d in read_dump(path):
            if step * meta_dt < p.numerics.settle_s:
                continue
            c = {k: i for i, k in enumerate(cols)}
            mobile = np.isin(d[:, c["type"]], (2, 3))
            sag = max(sag, float((np.hypot(d[mobile, c["y"]], d[mobile, c["z"]]) - R_p).max()))
    return sag


def test_a_stiffer_membrane_sags_less(at_rest, runs_dir):
    soft, stiff = runs_dir / "fx_soft", at_rest                  # stiffness scale 1: at rest
    simulate(soft, "--profile", "test", "--ranks", "2", *AT_REST,
             "--effect", "membrane_stiffness_scale=0.25")
    s_soft = _max_sag(soft, _params("membrane_stiffness_scale=0.25"))
    s_stiff = _max_sag(stiff, _params())
    assert 0 < s_stiff < s_soft
    # a linear spring under the same load: 4x softer sags 4x more (+-35 %: the load spreads)
    assert s_soft / s_stiff == pytest.approx(4.0, rel=0.35)


ADAPTIVE = ("--profile", "test", "--ranks", "1", *AT_REST, "--effect", "adaptive_tone=true")


@pytest.fixture(scope="module")
def adaptive_runs(runs_dir):
    """The adaptive-tone run at rest (one rank), and beside it on the other core the same run
    killed after its first settling stage and resumed."""
    from .test_engine_lammps import _kill_after_checkpoint
    ref, out = runs_dir / "fx_adaptive", runs_dir / "fx_adaptive_resumed"
    ref_proc = start_simulation(ref, *ADAPTIVE)
    _kill_after_checkpoint(out, list(ADAPTIVE), 0)      # after the first settling stage
    resumed = simulate(out, *ADAPTIVE, "--resume")
    assert ref_proc.wait(timeout=1800) == 0
    return ref, json.loads((ref / "run.json").read_text()), out, resumed


def test_adaptive_tone_leaves_no_air_gap(adaptive_runs):
    out, run, _, _ = adaptive_runs
    p = _params("adaptive_tone=true")
    R0, s = p.geometry.lumen_radius_m, p.numerics.fluid_spacing_m
    tone = run["adaptive_tone"]
    R = tone["neutral_lumen_radius_m"]
    assert tone["initial_lumen_radius_m"] == R0
    assert R == pytest.approx(R0 * (1 - tone["tone_occlusion"]), abs=1e-6)
    # the lattice-sized start lumen leaves a gap (the settled fluid compacts: its top settles
    # ~9 mm below the top there, docs/extensions.md): the tone must have closed part of it
    # (measured: tone 0.248, 3.8 mm)
    assert R0 - R > s / 2
    last = list(trajectory.frames(out, wave_only=False))[-1]
    for seg in range(1, 11):
        x = p.geometry.segment_centre_x_m(seg)
        near = np.abs(last.position_m[:, 0] - x) < p.geometry.segment_length_m / 2
        top = last.position_m[near, 2].max()
        # no air gap: the top fluid layer's centre within one spacing of the lumen's top
        # (R - s/2, the soft wall's force-free distance) ...
        assert top >= R - 1.5 * s, seg
        # ... and not squeezed into the wall beyond it
        assert top <= R, seg
    # the tone stops at the content: the fluid is not compressed beyond the engine's bound
    assert run["density_deviation_p999"] <= 0.025
    # occlusion is measured against the adapted lumen: at rest it stays near zero
    wall = pd.read_csv(out / "wall_displacement.csv")
    assert wall["occlusion"].abs().max() < 0.03


def test_adaptive_tone_resumes_with_its_tone(adaptive_runs):
    """The tone the controller reached is state the restart files do not hold (a LAMMPS
    variable): killed during the adaptation and resumed, the run must carry it on and, on one
    rank, write exactly the frames of the uninterrupted run."""
    import gzip
    ref, meta, out, resumed = adaptive_runs
    assert 0 < resumed["resumed_from_step"] < round(meta["parameters"]["numerics"]["settle_s"]
                                                     / meta["parameters"]["numerics"]["dt_s"])
    assert resumed["adaptive_tone"] == meta["adaptive_tone"]
    names = sorted(p.name for p in (ref / "frames").glob("*.gz"))
    assert names == sorted(p.name for p in (out / "frames").glob("*.gz")) and len(names) > 2
    for name in names:
        assert gzip.decompress((ref / "frames" / name).read_bytes()) == \
            gzip.decompress((out / "frames" / name).read_bytes()), name
