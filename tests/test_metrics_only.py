"""Metrics-only measured data sets (issue 9): a CSV of time series and a small manifest,
accepted wherever a measured data set is. The metrics of such a set equal those of the maps it
was made from, column by column; a malformed table is refused naming the file, the column and
the line."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from dcmdt import measured
from dcmdt.cli import main

from .conftest import ROOT

SRC = ROOT / "data_synthetic/test/slow_LOVIS_fill0.6"


@pytest.fixture()
def table(tmp_path):
    assert main(["metrics", "--measured", str(SRC), "--out", str(tmp_path / "maps")]) == 0
    return pd.read_csv(tmp_path / "maps" / "metrics.csv")


def _write(tmp_path, table, name="set"):
    return measured.write_metrics_set(tmp_path / name, measured.load(SRC).condition,
                                      table.copy(), 2.0, {"source": "test"})


def test_metrics_only_set_gives_the_maps_metrics(tmp_path, table):
    cols = ["time_s", "segment", "mean_velocity_cm_s", "peak_velocity_cm_s",
            "bottom_wall_shear_rate_s"]
    out = _write(tmp_path, table[cols])
    ds = measured.load(out)
    assert ds.kind == "metrics" and ds.slices == {}
    np.testing.assert_array_equal(ds.dynamic_times_s, measured.load(SRC).dynamic_times_s)
    assert main(["metrics", "--measured", str(out), "--out", str(tmp_path / "m")]) == 0
    got = pd.read_csv(tmp_path / "m" / "metrics.csv")
    for c in cols:
        np.testing.assert_allclose(got[c], table[c], rtol=1e-5)
    assert got.flow_rate_ml_s.isna().all()             # needs maps: not made up
    summary = pd.read_csv(tmp_path / "m" / "contraction.csv")
    ref = pd.read_csv(tmp_path / "maps" / "contraction.csv")
    np.testing.assert_allclose(summary.peak_antegrade_cm_s, ref.peak_antegrade_cm_s, rtol=1e-5)
    np.testing.assert_allclose(summary.mean_bottom_wall_shear_rate_contraction_s,
                               ref.mean_bottom_wall_shear_rate_contraction_s, rtol=1e-5)
    info = json.loads((tmp_path / "m" / "metrics.json").read_text())
    assert "metrics-only" in info["sources"]["measured"]


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.drop(columns="mean_velocity_cm_s"), "column 'mean_velocity_cm_s' is missing"),
    (lambda t: t.assign(colour="red"), "unknown"),
    (lambda t: t.assign(mean_velocity_cm_s=["x"] + list(t.mean_velocity_cm_s[1:])),
     "column 'mean_velocity_cm_s' has a missing or non-numeric value at line 2"),
    (lambda t: t.assign(time_s=t.time_s[::-1].to_numpy()), "'time_s' is not increasing"),
    (lambda t: t.assign(segment=0), "segment numbers >= 1"),
])
def test_malformed_table_is_refused(tmp_path, table, edit, words):
    t = table[["time_s", "segment", "mean_velocity_cm_s"]]
    out = _write(tmp_path, t)
    edit(t).to_csv(out / "metrics.csv", index=False)
    with pytest.raises(measured.MeasuredDataError, match="metrics.csv: .*" + words.replace(
            "(", r"\(").replace(")", r"\)")):
        measured.load(out, verify_checksums=False)
    with pytest.raises(measured.MeasuredDataError, match="checksum"):
        measured.load(out)


def test_discovery_says_it_needs_maps(tmp_path, table):
    from dcmdt.discovery import load_data_sets
    out = _write(tmp_path, table[["time_s", "segment", "mean_velocity_cm_s"]])
    with pytest.raises(measured.MeasuredDataError, match="kind.*'metrics'.*allowed for discovery"):
        load_data_sets(out)
