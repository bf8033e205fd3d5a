"""The workflow on a real single-node SLURM (issue 8): workflow/cluster/slurm-local starts
Debian's slurmctld, slurmd and munged on this machine (installing them as root if absent), and
the `test` profile goes through Snakemake's SLURM executor (workflow/profiles/slurm: sbatch,
srun as the MPI launcher) in a copy of the repository, so that its results are its own.

Checked: every job went through sbatch (SLURM job ids in the log); the report and validation
metrics equal the local run's (tests/golden/test, the local workflow's outputs, within the
regression check's tolerances); a job that fails on the cluster is reported with its log and
the re-run recomputes nothing that finished; a profile asking for more tasks than the node has,
or naming no partition on a cluster that requires one, stops before anything is submitted with
what to set. The eight twin runs are the local workflow's (tests/test_workflow.py, run before
this module), and the metrics of all but one of them: the observation of that run, the
validation and the report go through sbatch and must equal the golden file; a LAMMPS run
launched through sbatch and srun is the failure test's channel run (the launcher path every
simulation job takes: dcmdt.cluster). Alone, the module simulates all eight here.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import pytest

from dcmdt.validation import regression

from .conftest import ROOT

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

SCRIPT = ROOT / "workflow/cluster/slurm-local"
# The executor's first status check waits 40 s by default and each round without a finished
# job adds 10 s (polite on a shared cluster); on this one-node cluster the wait was most of the
# test's time, so the test checks from 5 s on.
PROFILE = ["--profile", "workflow/profiles/slurm", "--slurm-init-seconds-before-status-checks", "5"]
# The twin run whose metrics are recomputed through sbatch here (the observation job); until
# 2026-12-17 this run was simulated here as well, through sbatch and srun: 4 min of the suite on
# a machine three times slower than usual, for a launch the failure test's channel run also
# makes (through the same dcmdt.cluster launcher), and a run that equalled the local one.
REOBSERVED = "fast_LOVIS_fill0.6"
# The channel sweep's finished run of the failed-job test, taken from the local channel sweep
# when tests/test_channel_lammps.py made it in this session (else simulated here)
CHANNEL_DONE = "results/test/channel/nu1.0e-04_L0.81_V10_old"


@pytest.fixture(scope="module")
def cluster():
    if os.geteuid() != 0 and shutil.which("slurmctld") is None:
        pytest.skip("SLURM is not installed and installing it (apt-get) needs root")
    up = subprocess.run([str(SCRIPT), "start"], capture_output=True, text=True, timeout=900)
    assert up.returncode == 0, up.stdout + up.stderr
    yield
    subprocess.run([str(SCRIPT), "stop"], capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def repo(cluster, tmp_path_factory):
    """The repository's files (tracked and untracked, not ignored) in a directory of its own."""
    work = tmp_path_factory.mktemp("slurm") / "repo"
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.split("\n")
    for f in filter(None, files):
        if (ROOT / f).is_file():
            (work / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, work / f)
    local = ROOT / "results/test/twin_runs"
    done = sorted(local.glob("*.done")) if local.exists() else []
    if len(done) == 8:             # the local workflow's 8 runs, complete
        for marker in done:
            dest = work / "results/test/twin_runs"
            shutil.copytree(local / marker.stem, dest / marker.stem)
            shutil.copy2(marker, dest / marker.name)
            # and their metrics, and the measured sets' (their mtimes kept: up to date)
            for kind in ("twin", "measured"):
                src = ROOT / "results/test/metrics" / kind / marker.stem
                if (src / "metrics.csv").exists() and (kind, marker.stem) != ("twin", REOBSERVED):
                    shutil.copytree(src, work / "results/test/metrics" / kind / marker.stem)
    if (ROOT / CHANNEL_DONE / "channel_metrics.json").exists():
        shutil.copytree(ROOT / CHANNEL_DONE, work / CHANNEL_DONE)
    return work


def _snakemake(repo, *args, timeout=1800):
    return subprocess.run([sys.executable, "-m", "snakemake", *PROFILE, *args], cwd=repo,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def slurm_run(repo):
    run = _snakemake(repo, "--config", "profile=test")
    return run, run.stdout + run.stderr


def test_every_job_goes_through_sbatch(slurm_run, repo):
    run, log = slurm_run
    assert run.returncode == 0, log[-5000:]
    ids = set(re.findall(r"SLURM jobid (\d+)", log, flags=re.I))
    # the re-observed run's metrics, the validation and the report at least (every job when
    # the module runs alone)
    assert len(ids) >= 3, log[-3000:]
    assert ".snakemake/slurm_logs/rule_metrics_twin/" in log    # each job's SLURM log, named
    assert (repo / f"results/test/metrics/twin/{REOBSERVED}/metrics.csv").exists()


def test_outputs_equal_the_local_run(slurm_run, repo):
    run, log = slurm_run
    assert run.returncode == 0, log[-3000:]
    new = json.loads((repo / "reports/test/validation_metrics.json").read_text())
    golden = json.loads((ROOT / "tests/golden/test/validation_metrics.json").read_text())
    problems = regression(new, golden)
    assert not problems, "\n".join(problems)
    assert (repo / "reports/test/report.html").stat().st_size > 10_000


def test_a_failed_job_is_reported_and_the_rerun_keeps_what_finished(slurm_run, repo):
    """The channel sweep with an unstable run (nu = 1e-6 m^2/s at 1 mm spacing, the wave at
    1 m/s: fluid escapes through the torn membrane within 0.1 s of wave, ~25 s on a slow
    machine; at 10 cm/s it took ~65 s to drift in density) beside a finished one (the local
    sweep's, copied in): the failure names the rule and its log and the simulation's own
    message, the finished run is left as it was; dropping the unstable run, the re-run does
    not recompute the finished one."""
    bad = ["--keep-going", "channel", "--config", "profile=test",
           "channel={sweep: {runs: [{}, {nu_m2_s: 1.0e-6, wave_speed_m_s: 1.0}]}}"]
    first = _snakemake(repo, *bad, timeout=1200)
    out = first.stdout + first.stderr
    assert first.returncode != 0
    assert "Error in rule channel_run" in out and "nu1.0e-06" in out
    log = repo / "logs/test/channel/nu1.0e-06_L0.81_V100_old.log"
    assert "simulation stopped" in log.read_text()
    done = repo / CHANNEL_DONE / "channel_metrics.json"
    stamp = done.stat().st_mtime
    again = _snakemake(repo, "channel", "--config", "profile=test",
                       "channel={sweep: {runs: [{}]}}", timeout=1200)
    assert again.returncode == 0, (again.stdout + again.stderr)[-3000:]
    assert done.stat().st_mtime == stamp
    assert "channel_run" not in re.findall(r"rule (\w+):", again.stdout + again.stderr)


@pytest.mark.parametrize("args, words", [
    (["--config", "profile=test", "workflow={ranks: 64}"],
     ["64 MPI tasks", "has 2", "workflow.ranks"]),
    (["--config", "profile=test", "--default-resources", "mem_mb=1000"],
     ["no SLURM partition named", "slurm_partition=NAME", "dcmdt"]),
])
def test_a_profile_that_cannot_run_stops_before_submission(repo, args, words):
    out = _snakemake(repo, *args, "-F", timeout=300)
    text = out.stdout + out.stderr
    assert out.returncode != 0
    assert "nothing submitted" in text
    for w in words:
        assert w in text, text[-3000:]
    assert not re.search(r"SLURM jobid", text, flags=re.I)
