"""Snakemake script: the channel sweep's channel_metrics.json and the report's channel section
(dcmdt.channel.sweep, dcmdt.channel.report)."""
import json
from pathlib import Path

from dcmdt.channel import report, sweep
from dcmdt.jsonio import write_json

sm = snakemake  # noqa: F821
rows = []
for name, path in zip(sm.params.names, sm.input):
    run_dir = Path(path).parent
    rows.append(sweep.run_row(name, json.loads(Path(path).read_text()),
                              json.loads((run_dir / "run.json").read_text())))
found = sweep.findings(rows)
write_json(Path(sm.output.metrics), {"profile": sm.params.profile,
                                     "config_hash": sm.params.config_hash,
                                     "runs": rows, "findings": found})
report.build(Path(sm.output.html), rows, found, sm.params.profile, sm.params.config_hash)
Path(sm.log[0]).write_text("\n".join(
    f"{r['name']}: " + ", ".join(f"pocket {k} alpha {g['alpha']:.3f} Re {g['Re']:.3g} {g['mode']}"
                                 for k, g in r["tracer_groups"].items()) for r in rows) + "\n")
