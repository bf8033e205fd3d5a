"""Bad input stops before any simulation starts, naming the key or argument, value and allowed."""
from __future__ import annotations

import json

import pytest

from dcmdt.config import ConfigError, load_config, resolve

from .conftest import run_cli


@pytest.mark.parametrize("overrides, words", [
    ({"run": {"fluid": "WATER"}}, ["run.fluid", "'WATER'", "LOVIS"]),
    ({"run": {"fill": 1.5}}, ["run.fill", "1.5", "< 1"]),
    ({"run": {"duration_s": -2}}, ["run.duration_s", "-2", "> 0"]),
    ({"run": {"speed": "medium"}}, ["run.speed", "'medium'", "fast", "slow"]),
    ({"membrane": {"drive_stiffnes_n_m": 3}}, ["membrane", "drive_stiffnes_n_m"]),
    ({"numerics": {"consistent": {"density": "magic"}}}, ["numerics.consistent.density", "magic",
                                                         "continuity", "summation"]),
    ({"geometry": {"fixed_row_indices": [0, 30]}}, ["geometry.fixed_row_indices", "30", "< particles_per_ring"]),
    ({"numerics": {"consistent": {"kernel": "cubic"}}}, ["numerics.consistent.kernel", "cubic",
                                                        "lucy", "wendland"]),
    ({"numerics": {"consistent": {"hydrostatic_level": "moving"}}},
     ["numerics.consistent.hydrostatic_level", "moving", "fixed", "surface"]),
    ({"numerics": {"consistent": {"rest_density": "compressed"}}},
     ["numerics.consistent.rest_density", "compressed", "hydrostatic", "uniform"]),
    ({"numerics": {"consistent": {"wall_fill_reach_over_spacing": -1}}},
     ["numerics.consistent.wall_fill_reach_over_spacing", "-1", ">= 0"]),
])
def test_invalid_config_names_key_value_and_allowed(overrides, words):
    with pytest.raises(ConfigError) as err:
        load_config("test", overrides)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


@pytest.mark.parametrize("key, value, words", [
    ("kernel", "wendland", ("numerics.paper.kernel", "'wendland'", "'monaghan'", "'lucy'")),
    ("hydrostatic_subtraction", True,
     ("numerics.paper.hydrostatic_subtraction", "True", "'monaghan'", "False")),
    ("density", "continuity", ("numerics.paper.density", "'continuity'", "'monaghan'",
                               "'summation'", "fix sph's own density kicks")),
])
def test_plugin_numerics_need_morris_viscosity_and_summation_density(key, value, words):
    """Wendland's kernel, the hydrostatic subtraction and the continuity density live in the
    plugin's density and Morris momentum styles only: the paper's numerics (Monaghan's
    viscosity) with any of them must stop at the config, not in LAMMPS."""
    cfg = load_config("test", {"run": {"numerics": "paper"},
                               "numerics": {"paper": {key: value}}})
    with pytest.raises(ConfigError) as err:
        resolve(cfg)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_a_surface_level_needs_the_hydrostatic_subtraction():
    """The surface level is the subtraction's level: asked for without the subtraction it
    stops at the config, naming the key, its value and what is allowed."""
    cfg = load_config("test", {"numerics": {"consistent": {"hydrostatic_subtraction": False,
                                                           "hydrostatic_level": "surface"}}})
    with pytest.raises(ConfigError) as err:
        resolve(cfg)
    for w in ("numerics.consistent.hydrostatic_level", "'surface'", "'fixed'",
              "hydrostatic_subtraction true"):
        assert w in str(err.value), (w, str(err.value))


@pytest.mark.parametrize("other", [{"hydrostatic_subtraction": False},
                                   {"hydrostatic_initial_density": True}])
def test_a_uniform_rest_density_needs_the_subtraction_and_an_uncompressed_start(other):
    """`rest_density: uniform` describes the subtracted fluid (rho0 at every depth at rest):
    without the subtraction, or with the start compressed by the fluid's weight, it stops at
    the config, naming the key, its value and what is allowed."""
    cfg = load_config("test", {"numerics": {"consistent": {"rest_density": "uniform", **other}}})
    with pytest.raises(ConfigError) as err:
        resolve(cfg)
    for w in ("numerics.consistent.rest_density", "'uniform'", "'hydrostatic'",
              "hydrostatic_subtraction true and hydrostatic_initial_density false"):
        assert w in str(err.value), (w, str(err.value))


@pytest.mark.parametrize("other", [{"hydrostatic_subtraction": False},
                                   {"density": "continuity"}])
def test_a_wall_that_fills_the_kernel_needs_the_plugins_summation_density(other):
    """The walls' fill lives in the plugin's summation density and its momentum: without the
    subtraction (the stock styles may run) or with the continuity density it stops at the
    config, naming the key, its value and what is allowed."""
    cfg = load_config("test", {"numerics": {"consistent": {"wall_fill_reach_over_spacing": 1.0,
                                                           **other}}})
    with pytest.raises(ConfigError) as err:
        resolve(cfg)
    for w in ("numerics.consistent.wall_fill_reach_over_spacing", "1.0", "allowed: 0",
              "hydrostatic_subtraction true and density 'summation'"):
        assert w in str(err.value), (w, str(err.value))


def test_unknown_profile():
    with pytest.raises(ConfigError, match="profile 'nope' does not exist.*test"):
        load_config("nope")


@pytest.mark.parametrize("args, words", [
    (["--fluid", "WATER"], ["--fluid", "WATER", "LOVIS"]),
    (["--fill", "1.2"], ["--fill", "1.2", "(0, 1)"]),
    (["--fill", "0"], ["--fill", "'0'"]),
    (["--speed", "-0.4"], ["--speed", "-0.4", "slow, fast"]),
    (["--speed", "medium"], ["run.speed", "medium", "fast"]),
    (["--duration", "-5"], ["--duration", "-5", "> 0"]),
    (["--profile", "huge"], ["--profile", "huge", "quick"]),
    (["--ranks", "0"], ["--ranks", "'0'", ">= 1"]),
])
def test_invalid_cli_arguments_stop_before_lammps(tmp_path, args, words):
    out = tmp_path / "run"
    proc = run_cli("simulate", "--out", str(out), *args, check=False)
    assert proc.returncode == 2
    for w in words:
        assert w in proc.stderr, (w, proc.stderr)
    assert not out.exists(), "nothing may be written before the arguments are valid"


def test_out_directory_holding_something_else(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    proc = run_cli("simulate", "--profile", "test", "--out", str(tmp_path), check=False)
    assert proc.returncode == 2
    assert "--out" in proc.stderr and "non-empty" in proc.stderr
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_resume_without_a_run(tmp_path):
    proc = run_cli("simulate", "--profile", "test", "--resume", "--out", str(tmp_path / "x"),
                   check=False)
    assert proc.returncode == 2 and "--resume" in proc.stderr


def test_geometry_json():
    proc = run_cli("geometry", "--profile", "quick", "--fill", "0.6", "--json")
    data = json.loads(proc.stdout)
    for key in ("membrane_particles", "fluid_particles", "fluid_volume_ml"):
        assert key in data
    # fluid volume = particles x spacing^3 (a conservation check of the report itself)
    assert data["fluid_volume_ml"] == pytest.approx(
        data["fluid_particles"] * data["fluid_spacing_m"] ** 3 * 1e6, rel=1e-3)


def test_time_step_resolves_output_interval():
    cfg = load_config("quick")
    p = resolve(cfg)
    n = p.run.output_interval_s / p.numerics.dt_s
    assert abs(n - round(n)) < 1e-9
    # whole drive refreshes per output interval (exact resume), each 10 ms within 25 %
    k = p.numerics.drive_refresh_steps
    assert round(n) % k == 0 and 0.0075 <= k * p.numerics.dt_s <= 0.0125
    # acoustic CFL: dt <= cfl h / c0, and no more than 5 % below it (the fewest steps)
    limit = cfg["numerics"]["consistent"]["cfl"] * p.numerics.h_m / p.numerics.c0_m_s
    assert 0.95 * limit <= p.numerics.dt_s <= limit * (1 + 1e-12)


def test_snakemake_config_gets_its_types():
    """Snakemake's --config hands nested values over as strings (YAML base loader)."""
    from dcmdt.config import typed_overrides
    assert typed_overrides({"workflow": {"ranks": "64"}, "c": ["1.0e-6", "old", "null"]}) == \
        {"workflow": {"ranks": 64}, "c": [1e-6, "old", None]}


def test_set_reads_numbers_as_written():
    """`--set k=1e-05` is the number 1e-5 (YAML 1.1 alone reads an exponent without a dot as a
    string, which the schema then rejects); words and lists keep their YAML meaning."""
    from dcmdt.config import set_override
    assert set_override("channel.run.nu_m2_s=1e-05") == {"channel": {"run": {"nu_m2_s": 1e-5}}}
    assert set_override("a=2.5E+3") == {"a": 2500.0}
    assert set_override("a=old") == {"a": "old"} and set_override("a=[0, 5]") == {"a": [0, 5]}
    assert set_override('c={"runs": [{"nu_m2_s": 1e-06}]}') == {"c": {"runs": [{"nu_m2_s": 1e-6}]}}
    cfg = load_config("test", set_override("channel.run.tracer_nu_m2_s=1e-05"))
    assert cfg["channel"]["run"]["tracer_nu_m2_s"] == 1e-5
