"""Snakemake script: install regenerated synthetic data sets into data_synthetic/<profile>/
(manifest + slice files; the forward model's settings and the truth go to truth.json, which the
workflow never reads) and say, per file, whether it is bit-identical to the committed one."""
import hashlib
import json
import shutil
from pathlib import Path

from dcmdt.jsonio import write_json

sm = snakemake  # noqa: F821
target = Path(sm.params.target)
report = {"profile": sm.params.profile, "config_hash": sm.params.config_hash,
          "truth_effects": list(sm.params.truth_effects), "noise_seeds": dict(sm.params.noise_seeds),
          "files": {}}
truth = {}
for cond, src in zip(sm.params.conditions, sm.input.data):
    src, dst = Path(src), target / cond
    dst.mkdir(parents=True, exist_ok=True)
    for f in sorted(src.iterdir()):
        if f.name.startswith("."):        # Snakemake's directory time stamp
            continue
        if f.name == "forward_model.json":
            truth[cond] = json.loads(f.read_text())
            continue
        new = hashlib.sha256(f.read_bytes()).hexdigest()
        old_path = dst / f.name
        old = hashlib.sha256(old_path.read_bytes()).hexdigest() if old_path.exists() else None
        report["files"][f"{cond}/{f.name}"] = {"sha256": new, "identical_to_committed": old == new
                                               if old else None}
        shutil.copyfile(f, old_path)
for cond, run in zip(sm.params.conditions, sm.input.runs):
    truth.setdefault(cond, {})["truth_run"] = json.loads(Path(run).read_text())
write_json(target / "truth.json", {"note": "the truth behind the synthetic data; never read by "
                                           "the workflow", **report, "runs": truth})
write_json(Path(sm.output[0]), report)
Path(sm.log[0]).write_text("\n".join(f"{k}: identical={v['identical_to_committed']}"
                                     for k, v in report["files"].items()) + "\n")
