"""Snakemake script: one simulation job (dcmdt.jobs.simulate_job), started by the MPI launcher
the rule's `mpi_launcher` resource names (mpiexec, or srun on SLURM)."""
from pathlib import Path

from dcmdt.jobs import simulate_job

sm = snakemake  # noqa: F821
simulate_job(Path(sm.params.run_dir), list(sm.params.args), Path(sm.output[0]), Path(sm.log[0]),
             getattr(sm.resources, "mpi_launcher", "mpiexec"))
