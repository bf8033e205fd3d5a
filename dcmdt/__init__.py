"""dcmdt: an open, validation-first digital twin of the Dynamic Colon Model."""
import os
from pathlib import Path

__version__ = "0.1.0"


def cache_dir(kind: str) -> Path:
    """Where dcmdt keeps what it made once and reuses (`kind`: viscosity calibrations, the
    compiled plugin): $XDG_CACHE_HOME/dcmdt/<kind>, or ~/.cache/dcmdt/<kind>."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "dcmdt" / kind
