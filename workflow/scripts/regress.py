"""Snakemake script: compare validation metrics with the golden file; fail naming what moved."""
import json
import sys
from pathlib import Path

from dcmdt.validation import regression

sm = snakemake  # noqa: F821
new = json.loads(Path(sm.input.new).read_text())
golden = json.loads(Path(sm.input.golden).read_text())
moved = regression(new, golden)
Path(sm.log[0]).write_text("\n".join(moved) + "\n")
if moved:
    sys.exit("regression: metrics moved beyond tolerance:\n  " + "\n  ".join(moved))
Path(sm.output[0]).write_text(f"{len(new['conditions'])} condition rows and the ANOVA within "
                              f"tolerance of {sm.input.golden}\n")
