"""The validation workflow end to end on the `test` profile (issue 5): real Snakemake, real
LAMMPS, the committed synthetic data sets of data_synthetic/test/.

One workflow run (8 twin runs of 8-12 s on 2 cores, a few minutes), interrupted once during
its simulations and restarted: the restart resumes the interrupted run from its checkpoint and
recomputes nothing finished; a second restart has nothing to do; the report and the
validation metrics are complete and equal the golden file within its tolerances.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from dcmdt.validation import regression

from .conftest import ROOT

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

SNAKEMAKE = [sys.executable, "-m", "snakemake", "--cores", "2"]
PROFILE = ["--config", "profile=test"]


def _snakemake(*args: str, timeout: float = 1800) -> subprocess.CompletedProcess:
    return subprocess.run([*SNAKEMAKE, *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def workflow_run():
    import shutil
    for d in ("results/test/twin_runs", "results/test/metrics", "results/test/validation",
              "reports/test"):
        shutil.rmtree(ROOT / d, ignore_errors=True)
    # start, and interrupt once the first twin run has written a checkpoint
    proc = subprocess.Popen([*SNAKEMAKE, *PROFILE], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    runs = ROOT / "results/test/twin_runs"
    deadline = time.time() + 900
    interrupted = None
    while time.time() < deadline and proc.poll() is None:
        ck = sorted(runs.glob("*/checkpoints/ckpt_*.restart")) if runs.exists() else []
        if ck:
            interrupted = ck[0].parent.parent
            time.sleep(2)
            os.killpg(proc.pid, signal.SIGTERM)
            break
        time.sleep(1)
    proc.wait(timeout=120)
    assert interrupted is not None, "no checkpoint appeared before the workflow finished"
    assert not (runs / f"{interrupted.name}.done").exists()
    first = _snakemake(*PROFILE)
    assert first.returncode == 0, first.stdout[-4000:] + first.stderr[-4000:]
    second = _snakemake(*PROFILE)
    return {"interrupted": interrupted, "first": first, "second": second}


def test_restart_resumes_and_recomputes_nothing(workflow_run):
    log = ROOT / "logs/test/simulate" / f"twin_{workflow_run['interrupted'].name}.log"
    assert "resumed" in log.read_text()
    out = workflow_run["second"].stdout + workflow_run["second"].stderr
    assert workflow_run["second"].returncode == 0
    assert "Nothing to be done" in out


def test_report_and_metrics_complete(workflow_run):
    html = (ROOT / "reports/test/report.html").read_text()
    assert "data:image/png;base64," in html and "Where we deviate from the paper" in html
    vm = json.loads((ROOT / "reports/test/validation_metrics.json").read_text())
    assert vm["profile"] == "test"
    assert len(vm["conditions"]) == 8 * 2                 # 8 design points x slices 1, 2
    for r in vm["conditions"]:
        assert r["speed"] in ("slow", "fast") and r["fluid"] in ("LOVIS", "HIVIS")
        assert r["fill"] in (0.6, 0.8) and r["segment"] in (1, 2)
        for key in ("tss_mean_velocity", "peak_antegrade_cm_s", "peak_backflow_cm_s",
                    "peak_bottom_wall_shear_s", "contraction_mean_bottom_wall_shear_s"):
            assert key in r
    for src in ("twin", "measured"):
        for f in ("speed", "fluid", "fill"):
            assert 0.0 <= vm["anova"][src][f]["p"] <= 1.0
    assert {(u["speed"], u["fluid"], u["fill"]) for u in vm["uspii"]} == {
        (s, f, v) for s in ("slow", "fast") for f in ("LOVIS", "HIVIS") for v in (0.6, 0.8)}
    # every benchmark file a rule declared exists (cluster-ready resources are in the rules)
    assert len(list((ROOT / "results/test/benchmarks").glob("simulate_twin_*.tsv"))) == 8


def test_fast_wave_drives_stronger_backflow(workflow_run):
    """The physics the quick profile's flow benchmark checks at segment 6
    (benchmarks/flow_quick.py), here at the `test` profile's slices 1 and 2 of every fluid and
    fill: a wave that contracts a segment faster (fast, 0.8 cm/s against 0.4 cm/s) displaces
    its fluid faster, so the peak backflow of the local contraction episode is stronger
    (golden: fast 0.23-0.75 cm/s against slow 0.06-0.22 cm/s, at least 2x at every point)."""
    vm = json.loads((ROOT / "reports/test/validation_metrics.json").read_text())
    by = {(r["speed"], r["fluid"], r["fill"], r["segment"]): r["peak_backflow_cm_s"]
          for r in vm["conditions"]}
    pairs = [(by[("fast", *k[1:])], v) for k, v in by.items() if k[0] == "slow"]
    assert len(pairs) == 8
    for fast, slow in pairs:
        assert fast < 0 and slow < 0 and abs(fast) > abs(slow), (fast, slow)


def test_regression_against_golden(workflow_run):
    new = json.loads((ROOT / "reports/test/validation_metrics.json").read_text())
    golden = json.loads((ROOT / "tests/golden/test/validation_metrics.json").read_text())
    assert regression(new, golden) == []
    r = _snakemake("regress", *PROFILE)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]


def test_regression_names_what_moved():
    golden = json.loads((ROOT / "tests/golden/test/validation_metrics.json").read_text())
    moved = json.loads(json.dumps(golden))
    moved["conditions"][0]["peak_backflow_cm_s"] = (golden["conditions"][0]["peak_backflow_cm_s"]
                                                    or 0.0) - 1.0
    moved["anova"]["twin"]["fluid"]["effect"] += 10.0
    msgs = regression(moved, golden)
    assert any("peak_backflow_cm_s" in m for m in msgs)
    assert any("anova twin fluid effect" in m for m in msgs)


@pytest.mark.parametrize("override, key", [
    ("workflow={design: {speed: [slow, medium], fluid: [LOVIS, HIVIS], fill: [0.6, 0.8]}}",
     "workflow.design.speed"),
    ("workflow={duration_s: {slow: -5, fast: auto}}", "workflow.duration_s.slow"),
    ("run={seeed: 3}", "run"),
])
def test_bad_config_stops_before_any_job(override, key):
    r = subprocess.run([*SNAKEMAKE, "-n", "--config", "profile=test", override], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    out = r.stdout + r.stderr
    assert r.returncode != 0
    assert key in out, out[-2000:]
    assert "rule simulate" not in out


def test_the_workflow_is_lint_clean():
    """Issue 5: `snakemake --lint` is clean (it exits 1 with any lint: a helper function
    defined beside rules in channel.smk went unnoticed until this test)."""
    r = subprocess.run([sys.executable, "-m", "snakemake", "--lint"], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]


def test_workflow_runs_unchanged_on_imported_and_metrics_only_data(workflow_run, tmp_path):
    """Issue 9: the same workflow (`workflow.measured_dir`) on the synthetic DCM written out as
    DICOM and imported back (classic objects for the slow wave, enhanced for the fast), and on
    metrics-only data sets of its mean and peak velocities. Known answers: the imported set's
    TSS stays within the triangle-inequality bound of the golden one (sqrt TSS between original
    and imported <= 1e-3 cm/s; tests/test_dicom.py) and its ANOVA within 0.01; the
    metrics-only set keeps the TSS (mean velocity, 6 digits) and skips the ANOVA, which has no
    wall shear to read, and the report says so. Afterwards the default run is restored and
    again equals the golden file."""
    import pandas as pd

    from dcmdt import dicom_io, measured
    from dcmdt.cli import main
    from dcmdt.config import load_config
    from dcmdt.validation import design
    wf_cfg = load_config("test")["workflow"]
    golden = json.loads((ROOT / "tests/golden/test/validation_metrics.json").read_text())
    imported, metrics_only = tmp_path / "imported", tmp_path / "metrics_only"
    for c in design(wf_cfg):
        src = ROOT / "data_synthetic/test" / c.name
        dirs = dicom_io.export_dataset(measured.load(src), tmp_path / "dcm" / c.name,
                                       "classic" if c.speed == "slow" else "enhanced")
        assert main(["import-dicom", *map(str, dirs), "--condition",
                     f"speed={c.speed},fluid={c.fluid},fill={c.fill}",
                     "--out", str(imported / c.name), "--profile", "test"]) == 0
        assert main(["metrics", "--measured", str(src), "--out", str(tmp_path / "m" / c.name)]) == 0
        table = pd.read_csv(tmp_path / "m" / c.name / "metrics.csv")
        measured.write_metrics_set(metrics_only / c.name, measured.load(src).condition,
                                   table[["time_s", "segment", "mean_velocity_cm_s",
                                          "peak_velocity_cm_s"]].copy(), 2.0,
                                   {"source": "tests: dcmdt metrics of " + c.name})

    def run(measured_dir):
        args = [*PROFILE] + ([f"workflow={{measured_dir: {measured_dir}}}"] if measured_dir
                             else [])
        r = _snakemake(*args)
        assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
        return json.loads((ROOT / "reports/test/validation_metrics.json").read_text()), \
            (ROOT / "reports/test/report.html").read_text()

    def golden_row(r):
        return next(g for g in golden["conditions"] if all(
            g[k] == r[k] for k in ("speed", "fluid", "fill", "segment")))
    try:
        new, _ = run(imported)
        for r in new["conditions"]:
            g = golden_row(r)["tss_mean_velocity"]
            if g is not None:
                assert abs(r["tss_mean_velocity"] ** 0.5 - g ** 0.5) <= 1e-3, r
        for f in ("speed", "fluid", "fill"):
            assert new["anova"]["measured"][f]["effect"] == pytest.approx(
                golden["anova"]["measured"][f]["effect"], abs=0.01)
        new, page = run(metrics_only)
        assert new["anova"]["measured"] is None and new["anova"]["twin"] is not None
        assert "no bottom-wall shear" in new["skipped"][0] and "Skipped" in page
        for r in new["conditions"]:
            g = golden_row(r)["tss_mean_velocity"]
            if g is not None:
                assert r["tss_mean_velocity"] == pytest.approx(g, rel=1e-3, abs=1e-6), r
    finally:
        new, _ = run(None)
    assert regression(new, golden) == []
