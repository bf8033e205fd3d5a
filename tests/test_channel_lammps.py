"""The 2D channel in real LAMMPS (issue 7), through its Snakemake target: the `test`
profile's sweep, the old and the new wave side by side (one wave each at V_w = 10 cm/s,
nu = 1e-4 m^2/s, L = 8.1 mm; about 1 min on 2 cores, 3.5 min on a machine three times
slower). The old wave's run is checked against conservation and the wave's own definition,
the sweep's outputs against what the issue asks of channel_metrics.json and the report
section."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from dcmdt.channel.geometry import ChannelGeometry

from .conftest import ROOT

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

SNAKEMAKE = [sys.executable, "-m", "snakemake", "--cores", "2", "channel", "--config",
             "profile=test"]


@pytest.fixture(scope="module")
def sweep():
    shutil.rmtree(ROOT / "results/test/channel", ignore_errors=True)
    for f in ("channel_metrics.json", "channel.html"):
        (ROOT / "reports/test" / f).unlink(missing_ok=True)
    first = subprocess.run(SNAKEMAKE, cwd=ROOT, capture_output=True, text=True, timeout=1200)
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-3000:]
    again = subprocess.run([*SNAKEMAKE, "-n"], cwd=ROOT, capture_output=True, text=True)
    return json.loads((ROOT / "reports/test/channel_metrics.json").read_text()), again


@pytest.fixture(scope="module")
def channel_run(sweep):
    out = ROOT / "results/test/channel/nu1.0e-04_L0.81_V10_old"
    return out, json.loads((out / "run.json").read_text()), \
        json.loads((out / "channel_metrics.json").read_text())


def test_sweep_outputs_every_quantity_and_nothing_twice(sweep):
    """channel_metrics.json: per run its parameters, provenance and, per tracer group, alpha,
    u_F, u_P, u_S, Re, Re_P, Ga, Fr, Lambda and the mode (Re_P = b u_P / nu); the old/new pair
    is found; the report section is written; a second invocation has nothing to do."""
    metrics, again = sweep
    names = [r["name"] for r in metrics["runs"]]
    assert names == ["nu1.0e-04_L0.81_V10_old", "nu1.0e-04_L0.81_V10_new"]
    for r in metrics["runs"]:
        assert r["config_hash"] and r["code_version"] and r["lammps_version"]
        for g in r["tracer_groups"].values():
            assert {"alpha", "u_F_m_s", "u_P_m_s", "u_S_m_s", "Re", "Re_P", "Ga", "Fr", "Lambda",
                    "mode"} <= set(g)
            assert g["Re_P"] == pytest.approx(0.02 * g["u_P_m_s"] / r["nu_m2_s"])
            assert g["Lambda"] == pytest.approx(r["uplift_m"] / r["level_m"])
    assert {(c["old"], c["new"]) for c in metrics["findings"]["old_vs_new_wave"]} == \
        {("nu1.0e-04_L0.81_V10_old", "nu1.0e-04_L0.81_V10_new")}
    page = (ROOT / "reports/test/channel.html").read_text()
    for heading in ("Re against Re_P", "Old against new wave", "Where we deviate", "Provenance"):
        assert heading in page
    assert "Nothing to be done" in again.stdout + again.stderr


def test_mass_bookkeeping_holds_on_every_row(channel_run):
    """Fluid in the pockets + deleted overflow = initial fluid, always (and something did
    overflow: the wave lifts fluid over the weir)."""
    out, status, _ = channel_run
    th = pd.read_csv(out / "thermo.csv")
    assert (th.fluid + th.deleted == status["fluid_particles"]).all()
    assert th.deleted.iloc[-1] > 0


def test_no_fluid_below_the_membrane(channel_run):
    """In every frame, no fluid particle lies below the membrane as it is then (its lowest
    layer, binned along x): a leak would also break the bookkeeping, through the bottom."""
    out, status, _ = channel_run
    g = ChannelGeometry(**status["parameters"]["geometry"])
    b, dm = g.pocket_length_m, g.membrane_spacing_m
    edges = np.arange(-b / 2, (g.n_last + 0.5) * b + dm, dm)
    for f in sorted((out / "frames").glob("fluid.*.txt")):
        fl = np.loadtxt(f, skiprows=9, ndmin=2)
        mem = np.loadtxt(f.with_name(f.name.replace("fluid", "membrane")), skiprows=9, ndmin=2)
        idx = np.digitize(mem[:, 2], edges)
        lowest = np.full(len(edges) + 1, np.inf)
        np.minimum.at(lowest, idx, mem[:, 3])
        x, y = fl[:, 2], fl[:, 3]
        k = np.digitize(x, edges)
        inside = (x > -b / 2 + dm) & (x < (g.n_last + 0.5) * b - dm) & np.isfinite(lowest[k])
        assert not (inside & (y < lowest[k])).any(), f.name


def test_pockets_lift_by_the_target_in_the_waves_order(channel_run):
    """Each pocket's centre rises by the configured uplift (1 cm within 15 %), pocket k at its
    sub-periods 2k + 1, 2k + 2 (Table 1): the times of the highest lift follow 2 t_w apart."""
    out, status, _ = channel_run
    assert status["uplift_m"] == pytest.approx(0.01, rel=0.15)
    th = pd.read_csv(out / "thermo.csv")
    w = status["parameters"]["wave"]
    settle = status["settle_steps"] * status["dt_s"]
    first = th[(th.time_s > settle) & (th.time_s < settle + w["period_s"])]
    t_peak = [first.time_s.iloc[int(np.argmax(first[f"lift_{k}_m"].to_numpy()))] - settle
              for k in range(1, 9)]
    np.testing.assert_allclose(np.diff(t_peak), 2 * w["subperiod_s"], rtol=0.25)


def test_tracer_accounting_and_analysis(channel_run):
    """Tracers per pocket + overflowed = tracers, after every wave; alpha, u_P, u_S follow
    eqs. 8 and 11 from the measured alpha; Re < 1 is not classified as effective surfing."""
    _, status, m = channel_run
    g0 = m["tracer_groups"]["0"]
    n_p = g0["tracers"]
    for counts in g0["counts_after_wave"].values():
        assert sum(counts) == n_p
    a, vw = g0["alpha"], m["wave_speed_m_s"]
    assert 0 < a < 1
    assert g0["u_P_m_s"] == pytest.approx(a / (1 - a) * vw / 10)
    assert g0["u_S_m_s"] == pytest.approx(a * vw)
    if g0["Re"] < 1:
        assert g0["mode"] != "effective surfing"
