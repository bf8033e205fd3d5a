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
