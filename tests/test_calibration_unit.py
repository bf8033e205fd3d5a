"""The Morris calibration's cache key (dcmdt.calibration) without the simulator: the numerics it
leaves out must be ones the calibration flow does not read, and what the flow reads must be in
it. The independent check is the flow's own LAMMPS input, written for both parameter sets."""
from __future__ import annotations

import dataclasses

import pytest

from dcmdt import calibration, lammps_plugin
from dcmdt.config import load_config, resolve
from dcmdt.verification import kolmogorov_input

# a changed value for each numerics field the key leaves out (not the coefficient itself)
CHANGED = {"settle_s": 0.3, "settle_damping_per_s": 7.0, "density_bound": 0.5,
           "drive_refresh_steps": 3, "hydrostatic_initial_density": True,
           "hydrostatic_level": "surface", "traction_softness_over_spacing": 2.0,
           "rest_density": "uniform"}


# the consistent numerics at the paper's resolution, on the stock styles: the hydrostatic
# subtraction (the default) exists in the plugin only, and the choice of styles is the same for
# both parameter sets compared, so it does not matter which
STOCK = {"run": {"numerics": "consistent"},
         "numerics": {"consistent": {"hydrostatic_subtraction": False}}}


@pytest.fixture
def stock_styles(fresh_choice):
    """The input's pair styles without building the plugin."""
    fresh_choice.setenv(lammps_plugin.SWITCH, "none")


def test_every_field_the_key_leaves_out_is_unread_by_the_flow(stock_styles):
    assert set(CHANGED) | {"morris_viscosity_pa_s", "morris_from_config",
                           "morris_effective_pa_s"} == set(calibration.NOT_IN_THE_KEY)
    p = resolve(load_config("paper", STOCK))
    for name, value in CHANGED.items():
        assert getattr(p.numerics, name) != value
        q = dataclasses.replace(p, numerics=dataclasses.replace(p.numerics, **{name: value}))
        assert kolmogorov_input(q) == kolmogorov_input(p), name
        assert calibration._key(q) == calibration._key(p), name


def test_what_the_flow_reads_changes_the_key(stock_styles):
    p = resolve(load_config("paper", STOCK))
    for name, value in {"c0_m_s": 2 * p.numerics.c0_m_s, "h_m": 1.1 * p.numerics.h_m,
                        "dt_s": 0.5 * p.numerics.dt_s,
                        "neighbor_skin_m": 2 * p.numerics.neighbor_skin_m}.items():
        q = dataclasses.replace(p, numerics=dataclasses.replace(p.numerics, **{name: value}))
        assert kolmogorov_input(q) != kolmogorov_input(p), name
        assert calibration._key(q) != calibration._key(p), name
