"""Running the workflow on a SLURM cluster (issue 8; docs/cluster.md): the MPI launcher a job
uses and the checks made before anything is submitted. Plumbing only.

The launcher is named by the rules' resource `mpi_launcher` (`mpiexec` by default, `srun` in
workflow/profiles/slurm), which the job wrapper hands to the dcmdt command it runs through the
environment variable LAUNCHER_ENV (set by dcmdt.jobs for that process only; no user exports
it). Snakemake's own `mpi` resource only marks the jobs of several tasks (workflow/rules/
common.smk: mpi_job), as the SLURM executor wants: it allocates their tasks and lets the job
start them; a one-task job runs in the job step the executor makes, its one rank as it is.
"""
from __future__ import annotations

import os
import shutil
import subprocess

LAUNCHER_ENV = "DCMDT_MPI_LAUNCHER"
LAUNCHERS = ("mpiexec", "srun")


class ClusterError(ValueError):
    """A cluster setting that cannot work, said before any job is submitted."""


def launcher() -> str:
    name = os.environ.get(LAUNCHER_ENV, "mpiexec")
    if name not in LAUNCHERS:
        raise ClusterError(f"resource 'mpi_launcher' has value {name!r}; allowed: "
                           f"{', '.join(LAUNCHERS)} (set it in the profile's set-resources)")
    return name


def slurm_nodes() -> tuple[list[tuple[str, bool, int]], str]:
    """[(partition, is_default, largest node's CPUs)] from sinfo, and sinfo's error text."""
    if shutil.which("sinfo") is None:
        return [], "sinfo not found: is this a SLURM cluster (or is slurm-local started)?"
    proc = subprocess.run(["sinfo", "-h", "-o", "%P %c"], capture_output=True, text=True,
                          timeout=60)
    if proc.returncode != 0:
        return [], proc.stderr.strip()
    parts: dict[str, tuple[bool, int]] = {}
    for line in proc.stdout.split("\n"):
        if not line.strip():
            continue
        name, cpus = line.split()
        default = name.endswith("*")
        name = name.rstrip("*")
        n = int(cpus.rstrip("+"))
        was = parts.get(name, (default, 0))
        parts[name] = (default or was[0], max(n, was[1]))
    return [(k, d, c) for k, (d, c) in parts.items()], ""


def check_slurm_jobs(jobs: list[tuple[str, dict]],
                     partitions: list[tuple[str, bool, int]]) -> list[str]:
    """What stops a SLURM submission before it starts, one message per problem (naming the
    rules it concerns): no partition named on a cluster without a default one, a partition
    that does not exist, more MPI tasks x cpus per task than the partition's largest node has.
    `jobs`: (rule, resources) of the jobs to submit."""
    by_name = {p: (d, c) for p, d, c in partitions}
    default = next((p for p, d, _ in partitions if d), None)
    found: dict[str, list[str]] = {}
    for rule, res in jobs:
        part = res.get("slurm_partition") or default
        if part is None:
            msg = ("no SLURM partition named and the cluster has no default one; set "
                   "default-resources: slurm_partition=NAME in the profile "
                   "(workflow/profiles/slurm/config.yaml) or --default-resources "
                   f"slurm_partition=NAME (partitions here: {', '.join(by_name) or 'none'})")
        elif part not in by_name:
            msg = (f"SLURM partition {part!r} does not exist; allowed: "
                   f"{', '.join(by_name) or 'none'} (set slurm_partition in the profile)")
        else:
            tasks = int(res.get("tasks") or 1)
            cpt = int(res.get("cpus_per_task") or 1)
            cpus = by_name[part][1]
            if tasks * cpt <= cpus:
                continue
            msg = (f"{tasks} MPI tasks x {cpt} cpus per task = {tasks * cpt} CPUs, but the "
                   f"largest node of partition {part!r} has {cpus}; set workflow.ranks "
                   f"(simulations) or channel.sweep.ranks to at most {cpus // cpt} "
                   f"(--config workflow='{{ranks: {cpus // cpt}}}')")
        rules = found.setdefault(msg, [])
        if rule not in rules:
            rules.append(rule)
    return [f"rule{'s' if len(r) > 1 else ''} {', '.join(r)}: {m}" for m, r in found.items()]
