"""Workflow jobs that wrap the command line (used by workflow/scripts/; plumbing only).

A simulation job keeps its run directory apart from its Snakemake output, a marker file
written only once the run is complete: a killed job leaves the directory with its checkpoints
(no marker), and the re-run resumes from the last one instead of starting again.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from .cluster import LAUNCHER_ENV
from .jsonio import write_json


def _environment(launcher: str) -> dict:
    """The job's environment: the MPI launcher its rule's `mpi` resource names (dcmdt.cluster)."""
    return {**os.environ, LAUNCHER_ENV: launcher}


def simulate_job(run_dir: Path, args: list[str], marker: Path, log: Path,
                 launcher: str = "mpiexec") -> dict:
    """Run `dcmdt simulate ARGS --out RUN_DIR` (fresh, resumed, or already complete) and write
    the marker (a copy of the run's final status) when the run is complete."""
    run_dir, marker, log = Path(run_dir), Path(marker), Path(log)
    log.parent.mkdir(parents=True, exist_ok=True)
    status_path = run_dir / "run.json"
    status = json.loads(status_path.read_text()) if status_path.exists() else None
    cmd = [sys.executable, "-m", "dcmdt.cli", "simulate", *args, "--out", str(run_dir)]
    if status is None and run_dir.exists():
        shutil.rmtree(run_dir)            # a directory without run.json holds nothing to keep
    if status is not None and status.get("status") == "complete":
        action = "complete already"
    else:
        if status is not None:
            cmd.append("--resume")
        action = "resumed" if status is not None else "started"
        with open(log, "a") as fh:
            fh.write(f"$ {' '.join(cmd)}\n")
            fh.flush()
            proc = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT,
                                  env=_environment(launcher))
        if proc.returncode != 0:
            raise SystemExit(f"dcmdt simulate failed (exit {proc.returncode}); see {log} and "
                             f"{run_dir / 'simulate.log'}")
        status = json.loads(status_path.read_text())
    with open(log, "a") as fh:
        fh.write(f"run {run_dir}: {action}; status {status.get('status')}\n")
    keep = {k: status.get(k) for k in ("status", "config_hash", "code_version", "lammps_version",
                                       "seed", "wall_seconds", "max_density_deviation",
                                       "clustered_particle_fraction", "leaked_particles",
                                       "lost_particles", "effects")}
    write_json(marker, {"run_dir": str(run_dir), **keep})
    return status


def command_job(cmd: list[str], log: Path, launcher: str = "mpiexec") -> None:
    """Run a dcmdt command, its output to the job's log; a failure names the log."""
    log = Path(log)
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "a") as fh:
        fh.write(f"$ dcmdt {' '.join(cmd)}\n")
        fh.flush()
        proc = subprocess.run([sys.executable, "-m", "dcmdt.cli", *cmd], stdout=fh,
                              stderr=subprocess.STDOUT, env=_environment(launcher))
    if proc.returncode != 0:
        raise SystemExit(f"dcmdt {cmd[0]} failed (exit {proc.returncode}); see {log}")
