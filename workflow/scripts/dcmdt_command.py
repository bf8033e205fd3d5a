"""Snakemake script: one dcmdt command (params.cmd), logged (dcmdt.jobs.command_job), its MPI
runs started by the launcher the rule's `mpi_launcher` resource names (mpiexec, or srun on SLURM)."""
from pathlib import Path

from dcmdt.jobs import command_job

sm = snakemake  # noqa: F821
command_job(list(sm.params.cmd), Path(sm.log[0]), getattr(sm.resources, "mpi_launcher", "mpiexec"))
