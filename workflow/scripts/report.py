"""Snakemake script: the HTML report and reports/<profile>/validation_metrics.json."""
import json
import shutil
import sys
from pathlib import Path

import pandas as pd

from dcmdt import report

sm = snakemake  # noqa: F821
sys.stderr = open(sm.log[0], "w")
conds = list(sm.params.conditions)
result = json.loads(Path(sm.input.metrics).read_text())
markers = dict(zip(conds, map(Path, sm.input.runs)))
walls = {c: Path(json.loads(m.read_text())["run_dir"]) / "wall_displacement.csv"
         for c, m in markers.items()}
report.build(Path(sm.output.html), result, pd.read_csv(sm.input.tss),
             {c: {"twin": Path(t).parent, "measured": Path(m).parent}
              for c, t, m in zip(conds, sm.input.twin, sm.input.measured)},
             markers, walls, dict(zip(conds, map(Path, sm.input.data))),
             sm.params.workflow, sm.params.profile, sm.params.config_hash)
shutil.copyfile(sm.input.metrics, sm.output.metrics)
