"""Snakemake script: one simulation job (dcmdt.jobs.simulate_job)."""
from pathlib import Path

from dcmdt.jobs import simulate_job

simulate_job(Path(snakemake.params.run_dir), list(snakemake.params.args),  # noqa: F821
             Path(snakemake.output[0]), Path(snakemake.log[0]))  # noqa: F821
