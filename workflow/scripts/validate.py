"""Snakemake script: TSS, main effects, ANOVA and USP II of the design (dcmdt.validation)."""
import sys
from pathlib import Path

from dcmdt import validation
from dcmdt.jsonio import write_json
from dcmdt.validation import condition_named

sm = snakemake  # noqa: F821
sys.stderr = open(sm.log[0], "w")
wf = sm.params.workflow
conds = [condition_named(wf, c) for c in sm.params.conditions]
# inputs are listed in the order of the conditions: <metrics dir>/metrics.csv
twin = {c.name: Path(p).parent for c, p in zip(conds, sm.input.twin)}
measured = {c.name: Path(p).parent for c, p in zip(conds, sm.input.measured)}
result, tables = validation.assemble(conds, twin, measured, wf["slices"], wf["response_segment"],
                                     window_s=2.0, profile=sm.params.profile)
tables["tss"].to_csv(sm.output.tss, index=False)
tables["design"].to_csv(sm.output.design, index=False)
write_json(Path(sm.output.metrics), result)
