"""JSON files written whole or not at all: every record of the project (run.json, checkpoint
lists, job markers, manifests, metrics) goes through `write_json`, so a reader never finds a
half-written file after a crash (the file is written beside its target, then renamed)."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np


def _plain(o):
    """numpy scalars and arrays as numbers and lists; anything else (paths) as text."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def write_json(path: Path, data) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_plain) + "\n")
    os.replace(tmp, path)
