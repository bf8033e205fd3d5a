"""Effective viscosity of the default scheme in a flow with a known answer (Kolmogorov flow:
u = F / (nu k^2) sin(k z)), with the calibrated Morris coefficients of the profiles; the
hydrostatic subtraction against Poiseuille and hydrostatics."""
from __future__ import annotations

import pytest

from dcmdt.config import load_config, resolve
from dcmdt.metrics import suspended_fluid
from dcmdt.verification import kolmogorov_viscosity, pipe_flow

from .conftest import simulate

pytestmark = pytest.mark.lammps


@pytest.mark.parametrize("fluid, tolerance", [
    ("HIVIS", 0.10),
    # LOVIS at 4 mm spacing sits near its minimum: with the default support of 2.0 spacings
    # (since 2026-12-22) 28.6 mPa s (+9.9 %), below which the particle noise the Morris term
    # no longer damps dissipates more; the former 2.4 spacings could not go below ~29.1
    # (+12 %) (docs/engine.md 4, 6e). The 10 %.
    ("LOVIS", 0.10),
])
def test_effective_viscosity(fluid, tolerance):
    p = resolve(load_config("quick", {"run": {"fluid": fluid}}))
    assert p.numerics.morris_from_config
    r = kolmogorov_viscosity(p, ranks=2)
    assert r["viscosity_effective_pa_s"] == pytest.approx(p.fluid.viscosity_pa_s, rel=tolerance)


def test_paper_numerics_viscosity_is_reported_not_assumed():
    """The paper's alpha (eq. 11) is used as printed; its effective viscosity is whatever the
    Kolmogorov flow says — it must at least be positive and finite."""
    p = resolve(load_config("quick", {"run": {"numerics": "paper", "fluid": "HIVIS"}}))
    r = kolmogorov_viscosity(p, spin_up_decay_times=1.0, average_decay_times=0.5, ranks=2)
    assert 0 < r["viscosity_effective_pa_s"] < 10 * p.fluid.viscosity_pa_s


def test_pipe_loaded_by_its_weight_flows_with_the_hydrostatic_subtraction():
    """A pipe of LOVIS carrying its own weight across it (g along -z, the twin's state: 0 Pa at
    the top to ~2 rho g R at the bottom), driven at the DCM's wall shear of 5 1/s: with
    `hydrostatic_subtraction` it flows like a fluid. Answer known independently: Poiseuille's
    mean velocity f R^2 / (8 eta) and u_mean / u_max = 1/2. Measured 2026-12-22: eta from the mean
    38.7 mPa s (target 26; 22.0 in the unloaded pipe, whose wall slips: u_mean/u_max 0.63), the
    ratio 0.38, at the support 2.4 spacings; at the default 2.0 (since 2026-12-22) 37.0 mPa s
    and 0.38; without the subtraction the same loaded pipe reads 3.5 Pa s and 0.18 at 2.4 (its
    particle arrangement holds a yield stress, docs/engine.md 7; at 2.0 no flow at all), and so
    does the subtraction with its level at the fluid's own surface (`hydrostatic_level:
    surface`: 229-827 Pa s here, 14.2 Pa s at the paper's 2.35 mm, where the default reads
    23.9 mPa s and 0.48; 2026-12-24). Bounds: eta within a factor 2 of the fluid's, the ratio
    >= 0.3 (the yielding schemes fail both by far; a plug sliding on the wall would read an eta
    far below the fluid's)."""
    hydro = {"consistent": {"hydrostatic_subtraction": True}}
    p = resolve(load_config("quick", {"run": {"fluid": "LOVIS"}, "numerics": hydro}))
    r = pipe_flow(p, gravity=True)
    eta = p.fluid.viscosity_pa_s
    assert 0.5 * eta < r["viscosity_from_mean_pa_s"] < 2.0 * eta
    assert r["ratio"] >= 0.3


def test_fluid_settles_level_behind_the_wave_with_the_hydrostatic_subtraction(tmp_path):
    """Hydrostatics: once a segment has contracted, squeezed its fluid up, and come back to
    rest, that fluid falls back to the level: a liquid at rest fills its vessel from the level
    down. The test profile, fast wave, 9 s (segment 1 released at 7.85 s), LOVIS fill 0.6,
    the subtraction on: at the last frame at most 1 % of the fluid in the segments at rest
    lies above the settled level + 2 spacings (`metrics.suspended_fluid`). Measured
    2026-12-22: none; the subtraction before that day, which gave every particle
    the hydrostatic body force also above the level (a film lifted there was weightless), left
    79 (4.2 %) clinging to the roof of segment 1 (13 % of the quick fluid after 48 s of the
    slow wave); the scheme without the subtraction leaves none. (The subtraction is the default
    since 2026-12-22; the run names it all the same.)"""
    out = tmp_path / "run"
    sets = ("--set", "numerics.consistent.hydrostatic_subtraction=true")
    simulate(out, "--profile", "test", "--speed", "fast", "--fluid", "LOVIS", "--fill", "0.6",
             "--duration", "9", "--ranks", "2", *sets)
    p = resolve(load_config("test", {"run": {"speed": "fast"},
                                     "numerics": {"consistent": {"hydrostatic_subtraction": True}}}))
    held = suspended_fluid(out, p)
    assert 1 in held["segments_at_rest"] and len(held["segments_at_rest"]) >= 5
    assert held["suspended_fluid_fraction"] <= 0.01, held
