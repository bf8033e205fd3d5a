"""The health monitor's decisions on thermo rows (pure Python; no simulator needed, so none is
mocked: these rows are what LAMMPS prints, the monitor is what decides)."""
from __future__ import annotations

import math

from dcmdt.runner import Health, _parse_thermo


def row(step, atoms=1000, rho_min=1010.0, rho_max=1030.0, v_max=0.01, leaked=0):
    return {"step": step, "time_s": step * 1e-3, "atoms": atoms, "rho_min": rho_min,
            "rho_max": rho_max, "v_max": v_max, "leaked": leaked, "occlusion": [0.0] * 10}


def health():
    return Health(density_bound=0.05, rho0=1017.0, atoms0=1000, leak_tolerance=0, settle_steps=100)


def test_quiet_run_passes_and_tracks_deviation():
    h = health()
    assert h.check(row(50, rho_min=700.0)) is None        # settling: not judged, recorded
    assert h.check(row(200)) is None
    assert math.isclose(h.max_density_deviation_settled, 13.0 / 1017.0)
    assert h.max_density_deviation > 0.3


def test_each_cause_is_named_with_step_and_remedy():
    cases = [(row(300, atoms=998), "lost", "lost"), (row(300, leaked=3), "leaked", "leak"),
             (row(300, rho_max=1100.0), "density deviation", "density"),
             (row(300, v_max=float("nan")), "NaN", "nan")]
    for r, word, cause in cases:
        h = health()
        msg = h.check(r)
        assert word in msg and "300" in msg and "remedy" in msg, msg
        # the cause a caller acts on (the discovery's calibration stiffens c0 on "density")
        assert h.cause == cause and cause in Health.STOPS
    quiet = health()
    assert quiet.check(row(300)) is None and quiet.cause is None


def test_thermo_parsing():
    line = "  1200 0.5 5043 1010.2 1030.1 0.02 0 " + " ".join(["-0.002"] * 10) + " 12.5"
    r = _parse_thermo(line, 10)
    assert r["step"] == 1200 and r["atoms"] == 5043 and len(r["occlusion"]) == 10
    assert _parse_thermo("Loop time of 4.8 on 1 procs", 10) is None


def test_a_complete_run_of_another_configuration_is_not_reused(tmp_path):
    """ensure_run hands back a complete run only when its recorded config hash is this
    configuration's; a stale cache directory (another config) is refused by name, before any
    simulation starts (so no simulator is needed)."""
    import json

    import pytest

    from dcmdt.config import ConfigError, config_hash, load_config, resolve
    from dcmdt.runner import ensure_run

    cfg = load_config("test")
    run = tmp_path / "baseline"
    run.mkdir()
    (run / "run.json").write_text(json.dumps({"status": "complete", "config_hash": "0" * 16}))
    with pytest.raises(ConfigError, match="baseline.*another configuration"):
        ensure_run(resolve(cfg), cfg, run)
    (run / "run.json").write_text(json.dumps({"status": "complete",
                                              "config_hash": config_hash(cfg)}))
    status, ran = ensure_run(resolve(cfg), cfg, run)
    assert ran is False and status["config_hash"] == config_hash(cfg)



def test_a_run_is_reused_under_a_change_the_simulator_does_not_read(tmp_path):
    """A complete run is the run of every config that differs from its own only in the
    sections the simulator never reads (a discovery or workflow setting): reused, whether its
    run.json records the simulation hash or (a run made before it did) only its config.json;
    a change of any simulated key, or no config to compare, is refused as before. The run
    directory is written as simulate writes it, without a simulator: what is tested is
    ensure_run's decision alone."""
    import json

    import pytest

    from dcmdt.config import (ConfigError, config_hash, load_config, merge_overrides, resolve,
                              simulation_hash)
    from dcmdt.runner import ensure_run

    made = load_config("test")
    run = tmp_path / "baseline"
    run.mkdir()
    (run / "config.json").write_text(json.dumps({"config": made}))
    later = load_config("test", {"discovery": {"calibration_runs": 1},
                                 "workflow": {"noise_seed": 7}})
    assert config_hash(later) != config_hash(made)
    assert simulation_hash(later) == simulation_hash(made)
    for recorded in ({"status": "complete", "config_hash": config_hash(made),
                      "simulation_hash": simulation_hash(made)},
                     {"status": "complete", "config_hash": config_hash(made)}):
        (run / "run.json").write_text(json.dumps(recorded))
        status, ran = ensure_run(resolve(later), later, run)
        assert ran is False and status["config_hash"] == config_hash(made)
        other = merge_overrides(later, {"run": {"seed": int(made["run"]["seed"]) + 1}})
        with pytest.raises(ConfigError, match="baseline.*another configuration"):
            ensure_run(resolve(other), other, run)
    (run / "config.json").unlink()
    with pytest.raises(ConfigError, match="another configuration"):
        ensure_run(resolve(later), later, run)


def test_the_sections_the_simulator_does_not_read_leave_the_parameters_unchanged():
    """config.NOT_SIMULATED is what a run's reuse leaves out of its identity: changing any
    key of those sections must leave the typed parameters, all a run is made from, as they
    were (and a change of a simulated key must not)."""
    from dcmdt.config import NOT_SIMULATED, load_config, resolve

    base = resolve(load_config("quick")).to_dict()
    changed = load_config("quick", {"discovery": {"calibration_runs": 1, "replicates": 2,
                                                  "signature_seeds": 1},
                                    "workflow": {"slices": [2, 6], "ranks": 3,
                                                 "noise_seed": 99},
                                    "channel": {"geometry": {"pockets": 6}}})
    assert set(NOT_SIMULATED) == {"workflow", "discovery", "channel"}
    assert resolve(changed).to_dict() == base
    assert resolve(load_config("quick", {"run": {"duration_s": 7.0}})).to_dict() != base

def test_a_failed_run_is_not_run_again_by_the_code_that_failed_it(tmp_path, monkeypatch):
    """A run of this configuration that the health monitor stopped, made by this committed code,
    this LAMMPS and this rank count, stops again with its recorded cause and step (a resumption
    would repeat the same deterministic stop); otherwise -- uncommitted or other code, other
    ranks, a LAMMPS ended from outside (no health cause) -- it is resumed as before. The
    simulator is replaced by a recorder: what is tested is only whether ensure_run calls it,
    and with what."""
    import json

    import pytest

    from dcmdt import runner
    from dcmdt.config import ConfigError, config_hash, load_config, resolve

    cfg = load_config("test")
    clean = {"dcmdt_version": "0", "code_version": "a" * 40, "lammps_version": "22 Jul 2025",
             "python": "3"}
    calls = []
    monkeypatch.setattr(runner, "simulate", lambda p, c, out, ranks, resume, quiet:
                        calls.append(resume) or {"status": "complete"})
    run = tmp_path / "probe"
    run.mkdir()
    failure = ("density deviation 0.052 beyond its bound 0.05 at step 12180; likely remedy: "
               "a higher speed of sound (c0_m_s) or a smaller time step")

    def record(**over):
        (run / "run.json").write_text(json.dumps(
            {"status": "failed", "config_hash": config_hash(cfg), "failure": failure,
             "failure_cause": "density", "ranks": 1, **clean, **over}))

    record()
    monkeypatch.setattr(runner, "code_provenance", lambda: dict(clean))
    with pytest.raises(runner.SimulationUnstable, match="step 12180.*remove") as stop:
        runner.ensure_run(resolve(cfg), cfg, run)
    assert stop.value.cause == "density" and calls == []
    # another commit, LAMMPS or rank count, uncommitted changes, or LAMMPS killed from outside:
    # resumed, as an interrupted run
    for over, now in [({"code_version": "b" * 40}, clean),
                      ({"lammps_version": "2 Aug 2023"}, clean),
                      ({"ranks": 2}, clean),
                      ({"failure_cause": None, "failure": "LAMMPS exited with code 2"}, clean),
                      ({}, dict(clean, code_version="a" * 40 + "-dirty"))]:
        record(**over)
        monkeypatch.setattr(runner, "code_provenance", lambda now=now: dict(now))
        status, ran = runner.ensure_run(resolve(cfg), cfg, run)
        assert ran and calls[-1] is True
    assert len(calls) == 5
    # a failed run of another configuration is refused by name, as a complete one is
    record(config_hash="0" * 16)
    with pytest.raises(ConfigError, match="probe.*failed run of another configuration"):
        runner.ensure_run(resolve(cfg), cfg, run)
