"""Snakemake script: one dcmdt command (params.cmd), logged (dcmdt.jobs.command_job)."""
from pathlib import Path

from dcmdt.jobs import command_job

command_job(list(snakemake.params.cmd), Path(snakemake.log[0]))  # noqa: F821
