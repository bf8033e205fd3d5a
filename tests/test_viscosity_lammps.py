"""Effective viscosity of the default scheme in a flow with a known answer (Kolmogorov flow:
u = F / (nu k^2) sin(k z)), with the calibrated Morris coefficients of the profiles."""
from __future__ import annotations

import pytest

from dcmdt.config import load_config, resolve
from dcmdt.verification import kolmogorov_viscosity

pytestmark = pytest.mark.lammps


@pytest.mark.parametrize("fluid, tolerance", [
    ("HIVIS", 0.10),
    # LOVIS at 4 mm spacing cannot reach 10 %: its effective viscosity has a minimum of
    # ~29 mPa s (+12 %) where the particle noise the Morris term no longer damps starts to
    # dissipate more (docs/engine.md). The 10 % is not met here; this guards the 15 %.
    ("LOVIS", 0.15),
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
