"""The channel sweep's plumbing and its cross-run reading (issue 7), without the simulator:
the runs a config names, the rule for a run directory the workflow finds, and the
u_F / u_P, old/new wave and tracer-viscosity comparisons on hand-made runs whose answers are
known."""
from __future__ import annotations

import json

import pytest

from dcmdt.channel import sweep
from dcmdt.channel.run import reusable
from dcmdt.config import ConfigError, load_config


def test_profiles_name_their_runs():
    """test: the old and new wave; quick: the reduced sweep; paper: 13 x 4 x 2 = 104 grid runs
    plus the mismatched tracer and the new wave. Every run gets the sweep's waves and tracers."""
    runs = {p: sweep.sweep_runs(load_config(p)) for p in ("test", "quick", "paper")}
    assert list(runs["test"]) == ["nu1.0e-04_L0.81_V10_old", "nu1.0e-04_L0.81_V10_new"]
    assert len(runs["paper"]) == 104 + 2
    assert sum(r["wave"] == "old" and not r["tracer_nu_m2_s"]
               for r in runs["paper"].values()) == 104
    q = runs["quick"]
    assert "nu5.0e-04_L0.81_V10_old_tnu1.0e-05" in q
    assert all(r["waves"] == 6 and r["tracer_pockets"] == [0, 5] for r in q.values())


def test_bad_sweep_stops_with_the_key():
    cfg = load_config("test")
    cfg["channel"]["sweep"]["runs"] = [{"viscosity": 1e-4}]
    with pytest.raises(ConfigError, match=r"channel\.sweep\.runs\[0\]\.viscosity.*allowed: nu_m2_s"):
        sweep.sweep_runs(cfg)
    cfg["channel"]["sweep"]["runs"] = [{}, {"nu_m2_s": 1e-4}]      # the base run twice
    with pytest.raises(ConfigError, match="twice"):
        sweep.sweep_runs(cfg)
    with pytest.raises(ConfigError, match=r"channel\.sweep.*grid"):
        load_config("test", {"channel": {"sweep": {"grid": {"nu_m2_s": []}}}})


def test_run_directory_rule(tmp_path):
    """Complete and of this config: kept. Part-way (killed), of another config, or made before
    the frames fell on the wave ends (no `wave_end_steps`: its last wave would go unread):
    discarded, so that a partial run is never taken for a complete one."""
    run = tmp_path / "r"
    assert reusable(run, "abc") == (False, "started")
    run.mkdir()
    (run / "run.json").write_text(json.dumps({"status": "complete", "config_hash": "abc"}))
    keep, why = reusable(run, "abc")
    assert not keep and not run.exists() and "last wave unread" in why
    run.mkdir()
    (run / "run.json").write_text(json.dumps({"status": "complete", "config_hash": "abc",
                                              "wave_end_steps": [2500, 19167]}))
    assert reusable(run, "abc")[0] and run.exists()
    keep, why = reusable(run, "xyz")
    assert not keep and not run.exists() and "config hash abc" in why
    run.mkdir()
    (run / "run.json").write_text(json.dumps({"status": "running", "config_hash": "abc"}))
    keep, why = reusable(run, "abc")
    assert not keep and not run.exists() and "status running" in why


def _row(name, nu, u_f, alpha, wave="old", tracer_nu=None, v_w=0.1, left=(90, 6, 4)):
    u_p = alpha / (1 - alpha) * v_w / 10
    g = {"alpha": alpha, "u_F_m_s": u_f, "u_P_m_s": u_p, "Re": 0.02 * u_f / nu,
         "Re_P": 0.02 * u_p / nu, "mode": "pouring", "pocket": 0,
         "counts_after_last_wave": list(left) + [0] * 8, "x_F_m": {"t_s": [0], "x_F_m": [0]}}
    return {"name": name, "nu_m2_s": nu, "tracer_nu_m2_s": tracer_nu, "level_m": 0.0081,
            "wave": wave, "wave_speed_m_s": v_w, "tracer_groups": {"0": g}}


def test_findings_read_the_runs_as_the_paper_does():
    """u_F / u_P split at Re = 1; pairs found by the one parameter they differ in, oriented
    old -> new and matched -> mismatched whatever their listed order."""
    rows = [_row("new", 1e-4, 0.004, 0.2, wave="new", left=(50, 30, 20)),
            _row("base", 1e-4, 0.006, 0.2),                  # Re 1.2, u_F / u_P = 2.4
            _row("slow", 5e-4, 0.001, 0.2),                  # Re 0.04, u_F / u_P = 0.4
            _row("mis", 5e-4, 0.0005, 0.2, tracer_nu=1e-5)]  # Re 0.02, 0.2
    f = sweep.findings(rows)
    assert f["Re_above_1"]["runs"] == 1
    assert f["Re_above_1"]["u_F_over_u_P_min"] == pytest.approx(0.006 / (0.25 * 0.01))
    assert f["Re_below_1"]["runs"] == 3 and f["Re_below_1"]["runs_with_u_F_below_u_P"] == 2
    (w,) = f["old_vs_new_wave"]
    assert (w["old"], w["new"]) == ("base", "new")
    assert w["left_old"] == pytest.approx(0.10) and w["left_new"] == pytest.approx(0.50)
    (t,) = f["tracer_viscosity"]
    assert (t["matched"], t["mismatched"]) == ("slow", "mis")
    assert t["viscosity_ratio"] == pytest.approx(50)
