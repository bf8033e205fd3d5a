"""Snakemake script: the verdicts of every data set in one table (dcmdt.discovery.summary)."""
from pathlib import Path

from dcmdt.discovery import summary
from dcmdt.jsonio import write_json

sm = snakemake  # noqa: F821
table = summary([Path(p) for p in sm.input])
write_json(Path(sm.output[0]), table)
Path(sm.log[0]).write_text("\n".join(f"{r['data_set']}: {r['effect']} {r['parameters']}"
                                     for r in table["verdicts"]) + "\n")
