"""Geometry counts against the paper, and the PPW schedule against its definition."""
from __future__ import annotations


import numpy as np
import pytest

from dcmdt import geometry as geo
from dcmdt.config import load_config, resolve
from dcmdt.motility import ppw_schedule


def build(profile: str, fill: float):
    p = resolve(load_config(profile, {"run": {"fill": fill}}))
    return p, geo.build(p.geometry, p.numerics, p.fluid.volume_ml)


@pytest.mark.parametrize("fill, paper_count", [(0.6, 11507), (0.8, 18076)])
def test_paper_resolution_counts(fill, paper_count):
    """Schütt 2022, Table 2 and 4: 975 membrane particles; fluid counts within 3 %."""
    p, parts = build("paper", fill)
    assert parts.membrane_particles == 975
    assert parts.fluid_particles == pytest.approx(paper_count, rel=0.03)
    # membrane of the compartment: 39 rings x 25; three fixed rows of 39
    assert parts.count(geo.DRIVEN) + parts.count(geo.PASSIVE) == 975 - 3 * 39


def test_fluid_inside_lumen_and_compartment():
    p, parts = build("quick", 0.8)
    f = parts.position_m[parts.atom_type == geo.FLUID]
    r = np.hypot(f[:, 1], f[:, 2])
    assert r.max() <= p.geometry.lumen_radius_m
    assert f[:, 0].min() > 0 and f[:, 0].max() < p.geometry.weir_x_m
    # the fluid starts at least (rc - 0.8 s) from every wall particle (no initial overlap)
    wall = parts.position_m[parts.atom_type != geo.FLUID]
    from scipy.spatial import cKDTree
    d, _ = cKDTree(wall).query(f)
    assert d.min() >= p.numerics.wall_cutoff_m - 0.8 * parts.fluid_spacing_m


def test_segments_and_fixed_rows():
    p, parts = build("test", 0.6)
    seg = parts.segment[parts.atom_type == geo.DRIVEN]
    counts = np.bincount(seg)[1:]
    # 3 rings x (25 - 3 fixed rows) driven particles per segment
    assert list(counts) == [3 * (25 - 3)] * 10


def test_hydrostatic_density_balances_tait():
    """rho(z) from the Tait EOS reproduces P = rho0 g (level - z)."""
    rho0, c0, g = 1017.0, 5.0, 9.81
    z = np.linspace(-0.02, 0.0, 5)
    rho = geo.hydrostatic_density(z, 0.0, rho0, c0, g)
    pressure = c0 ** 2 * rho0 / 7 * ((rho / rho0) ** 7 - 1)
    assert np.allclose(pressure, rho0 * g * (0.0 - z), rtol=1e-10)


@pytest.mark.parametrize("speed", ["slow", "fast"])
def test_ppw_schedule(speed):
    p = resolve(load_config("quick", {"run": {"speed": speed}}))
    sch = ppw_schedule(p.motility, p.geometry)
    delay = p.geometry.segment_length_m / p.motility.speed_m_s
    for k in range(1, 11):
        ev = sch.events(k)
        assert ev["relaxation"] == -0.2 and ev["contraction"] == 0.6
        assert sch.target(ev["contracted_s"], k) == pytest.approx(0.6)
        # consecutive segments are one segment delay apart: the wave travels at its speed
        if k > 1:
            assert ev["contracted_s"] - sch.events(k - 1)["contracted_s"] == pytest.approx(delay)
    # while segment k contracts, segment k+1 relaxes (2D paper, Table 1)
    t = np.linspace(0, sch.end_s, 2000)
    contracting = np.gradient(sch.target(t, 3)) > 1e-6
    # relaxation = occlusion falling below neutral (not the slow return from contraction)
    relaxing_next = (np.gradient(sch.target(t, 4)) < -1e-6) & (sch.target(t, 4) <= 0)
    assert (contracting & relaxing_next).sum() >= 0.9 * relaxing_next.sum()
    # slow relaxation back to neutral takes longer than the contraction
    assert p.motility.slow_relax_phase > p.motility.contract_phase
