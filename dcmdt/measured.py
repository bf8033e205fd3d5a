"""The measured data set: the on-disk format shared by the synthetic DCM and a real scanner.

A data set is a directory:

    manifest.json          format, protocol, condition, slices, provenance, file checksums
    slice_seg02.npz        per slice (segment 2, 6, 10 ...):
                             velocity_cm_s  float32 (dynamics, rows, cols), NaN outside the ROI
                             roi            bool    (dynamics, rows, cols), the lumen ROI
                             magnitude      float32 (dynamics, rows, cols), optional

manifest.json (format_version 1):

    {"format": "dcmdt-measured", "format_version": 1, "kind": "maps",
     "protocol": {"venc_cm_s": 3.0, "voxel_size_mm": [1.1, 1.1], "matrix": [101, 101],
                  "slice_thickness_mm": 8.0, "encoding": "through-plane, +x antegrade",
                  "dynamic_duration_s": 2.0, "dynamic_times_s": [1.0, 3.0, ...],
                  "time_origin": "wave start", "noise_at_rest_cm_s": {"mean": .., "std": ..}},
     "condition": {"speed": "slow", "speed_cm_s": 0.4, "fluid": "LOVIS", "fill": 0.6},
     "slices": [{"segment": 2, "file": "slice_seg02.npz", "position_x_m": 0.0377,
                 "image_position_m": [x, y, z] of voxel (row 0, col 0),
                 "row_direction": [0, 1, 0], "column_direction": [0, 0, -1]}, ...],
     "provenance": {...}, "files_sha256": {"slice_seg02.npz": "..."}}

`row_direction` is the direction in which the column index grows along a row and
`column_direction` the one in which the row index grows (DICOM's Image Orientation order).
Velocity: through-plane, positive = antegrade (+x, caecum to hepatic flexure).
The manifest records protocol and condition only: nothing about the model that made the data.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .jsonio import write_json

FORMAT = "dcmdt-measured"
FORMAT_VERSION = 1
SPEEDS = ("slow", "fast")
FLUIDS = ("LOVIS", "HIVIS")


class MeasuredDataError(ValueError):
    """A malformed data set: the message names the file and the field."""


@dataclass(frozen=True)
class SliceData:
    segment: int
    position_x_m: float
    velocity_cm_s: np.ndarray     # (D, rows, cols), NaN outside the ROI
    roi: np.ndarray               # (D, rows, cols) bool
    magnitude: np.ndarray | None


@dataclass(frozen=True)
class MeasuredDataSet:
    path: Path
    manifest: dict
    slices: dict[int, SliceData]       # velocity maps (kind "maps"); empty for "metrics"
    table: "object | None" = None      # kind "metrics": the time series (pandas DataFrame)

    @property
    def kind(self) -> str:
        return self.manifest["kind"]

    @property
    def protocol(self) -> dict:
        return self.manifest["protocol"]

    @property
    def condition(self) -> dict:
        return self.manifest["condition"]

    @property
    def dynamic_times_s(self) -> np.ndarray:
        if self.table is not None:
            return np.unique(self.table["time_s"].to_numpy(dtype=float))
        return np.asarray(self.protocol["dynamic_times_s"], dtype=float)

    @property
    def voxel_m(self) -> float:
        return self.protocol["voxel_size_mm"][0] / 1000.0


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_npz(path: Path, **arrays: np.ndarray) -> None:
    """A compressed .npz (readable by np.load) whose bytes depend on the arrays only: fixed
    zip timestamps, so a regenerated data set is bit-identical to the committed one."""
    import io
    import zipfile
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for key, arr in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.ascontiguousarray(arr), allow_pickle=False)
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, buf.getvalue())


def write(out: Path, protocol: dict, condition: dict, slices: dict[int, dict],
          slice_x_m: dict[int, float], provenance: dict, image_position: dict[int, list],
          orientation: dict[int, list] | None = None) -> Path:
    """Write a data set; `slices[seg]` holds velocity_cm_s, roi, magnitude arrays;
    `orientation[seg]` the six direction cosines (row, then column direction; default the
    scanner's transverse slice of the colon, [0, 1, 0, 0, 0, -1]). The manifest is written
    last, after the slice files and their checksums: a directory without a manifest is never a
    data set (an interrupted write is not taken for a complete one)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    manifest_path = out / "manifest.json"
    if manifest_path.exists():
        manifest_path.unlink()
    entries, sums = [], {}
    orient = orientation or {seg: [0.0, 1.0, 0.0, 0.0, 0.0, -1.0] for seg in slices}
    for seg in sorted(slices):
        name = f"slice_seg{seg:02d}.npz"
        arrays = slices[seg]
        tmp = out / (name + ".tmp.npz")
        write_npz(tmp, velocity_cm_s=arrays["velocity_cm_s"].astype(np.float32),
                  roi=arrays["roi"].astype(bool), magnitude=arrays["magnitude"].astype(np.float32))
        tmp.replace(out / name)
        sums[name] = sha256(out / name)
        entries.append({"segment": int(seg), "file": name,
                        "position_x_m": round(float(slice_x_m[seg]), 7),
                        "image_position_m": [round(float(c), 7) for c in image_position[seg]],
                        "row_direction": [float(c) for c in orient[seg][:3]],
                        "column_direction": [float(c) for c in orient[seg][3:]]})
    manifest = {"format": FORMAT, "format_version": FORMAT_VERSION, "kind": "maps",
                "protocol": protocol, "condition": condition, "slices": entries,
                "provenance": provenance, "files_sha256": sums}
    write_json(manifest_path, manifest)
    return out


def _need(d: dict, key: str, where: str, kind=None):
    if not isinstance(d, dict) or key not in d or d[key] is None:
        raise MeasuredDataError(f"{where}: field '{key}' is missing")
    v = d[key]
    if kind is not None and not isinstance(v, kind):
        raise MeasuredDataError(f"{where}: field '{key}' has value {v!r}; allowed: {kind}")
    return v


def _positive(d: dict, key: str, where: str) -> float:
    v = _need(d, key, where)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise MeasuredDataError(f"{where}: field '{key}' has value {v!r}; allowed: a number > 0")
    return float(v)


def _check_condition(manifest: dict, where: str) -> None:
    cond = _need(manifest, "condition", where, dict)
    cw = where + " condition"
    speed = _need(cond, "speed", cw, str)
    if speed not in SPEEDS:
        raise MeasuredDataError(f"{cw}: field 'speed' has value {speed!r}; allowed: {SPEEDS}")
    _positive(cond, "speed_cm_s", cw)
    fluid = _need(cond, "fluid", cw, str)
    if fluid not in FLUIDS:
        raise MeasuredDataError(f"{cw}: field 'fluid' has value {fluid!r}; allowed: {FLUIDS}")
    fill = _need(cond, "fill", cw)
    if not isinstance(fill, (int, float)) or not (0 < fill < 1):
        raise MeasuredDataError(f"{cw}: field 'fill' has value {fill!r}; allowed: (0, 1)")


METRICS_REQUIRED = ("time_s", "segment", "mean_velocity_cm_s")
METRICS_OPTIONAL = ("peak_velocity_cm_s", "bottom_wall_shear_rate_s")


def _load_metrics(path: Path, manifest: dict, verify_checksums: bool) -> MeasuredDataSet:
    """A metrics-only data set: manifest (kind "metrics", condition, protocol with the dynamic
    duration, the table's file) + a CSV of time_s, segment, mean_velocity_cm_s and, optional,
    peak_velocity_cm_s and bottom_wall_shear_rate_s (time origin: the wave start)."""
    import pandas as pd
    mpath = path / "manifest.json"
    where = str(mpath)
    prot = _need(manifest, "protocol", where, dict)
    _positive(prot, "dynamic_duration_s", where + " protocol")
    _check_condition(manifest, where)
    name = _need(manifest, "file", where, str)
    fpath = path / name
    if not fpath.exists():
        raise MeasuredDataError(f"{fpath}: missing (the table named in {mpath.name})")
    sums = manifest.get("files_sha256") or {}
    if verify_checksums and name in sums and sha256(fpath) != sums[name]:
        raise MeasuredDataError(f"{fpath}: checksum differs from files_sha256 in {mpath.name} "
                                "(the file was changed or truncated)")
    try:
        table = pd.read_csv(fpath)
    except Exception as exc:  # a foreign or truncated file
        raise MeasuredDataError(f"{fpath}: unreadable as CSV ({exc})") from None
    for col in METRICS_REQUIRED:
        if col not in table.columns:
            raise MeasuredDataError(f"{fpath}: column '{col}' is missing; required: "
                                    f"{', '.join(METRICS_REQUIRED)} (optional: "
                                    f"{', '.join(METRICS_OPTIONAL)})")
    extra = [c for c in table.columns if c not in METRICS_REQUIRED + METRICS_OPTIONAL]
    if extra:
        raise MeasuredDataError(f"{fpath}: column(s) {extra} unknown; allowed: "
                                f"{', '.join(METRICS_REQUIRED + METRICS_OPTIONAL)}")
    for col in table.columns:
        vals = pd.to_numeric(table[col], errors="coerce")
        # required columns: a number on every line; optional ones may be left empty
        bad = vals.isna() if col in METRICS_REQUIRED else vals.isna() & table[col].notna()
        if bad.any():
            line = int(np.flatnonzero(bad.to_numpy())[0]) + 2
            raise MeasuredDataError(f"{fpath}: column '{col}' has a missing or non-numeric "
                                    f"value at line {line}")
        table[col] = vals
    if (table.segment < 1).any() or (table.segment % 1 != 0).any():
        raise MeasuredDataError(f"{fpath}: column 'segment' holds values other than segment "
                                "numbers >= 1")
    table["segment"] = table.segment.astype(int)
    for seg, t in table.groupby("segment").time_s:
        if (np.diff(t.to_numpy()) <= 0).any():
            raise MeasuredDataError(f"{fpath}: column 'time_s' is not increasing for segment "
                                    f"{seg}")
    return MeasuredDataSet(path, manifest, {}, table)


def write_metrics_set(out: Path, condition: dict, table, dynamic_duration_s: float,
                      provenance: dict) -> Path:
    """A metrics-only data set from a table with the columns above; manifest written last."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cols = [c for c in METRICS_REQUIRED + METRICS_OPTIONAL if c in table.columns]
    table[cols].to_csv(out / "metrics.csv", index=False, float_format="%.6g")
    manifest = {"format": FORMAT, "format_version": FORMAT_VERSION, "kind": "metrics",
                "protocol": {"dynamic_duration_s": float(dynamic_duration_s),
                             "time_origin": "wave start", "columns": cols},
                "condition": condition, "file": "metrics.csv", "provenance": provenance,
                "files_sha256": {"metrics.csv": sha256(out / "metrics.csv")}}
    write_json(out / "manifest.json", manifest)
    return out


def load(path: str | Path, verify_checksums: bool = True) -> MeasuredDataSet:
    """Read and validate a measured data set; a malformed one raises MeasuredDataError naming
    the file and the field."""
    path = Path(path)
    mpath = path / "manifest.json"
    if not path.is_dir():
        raise MeasuredDataError(f"{path}: not a directory (a measured data set is a directory "
                                "with manifest.json)")
    if not mpath.exists():
        raise MeasuredDataError(f"{mpath}: missing (an incomplete or foreign directory)")
    try:
        manifest = json.loads(mpath.read_text())
    except json.JSONDecodeError as exc:
        raise MeasuredDataError(f"{mpath}: not valid JSON ({exc})") from None
    where = str(mpath)
    if manifest.get("format") != FORMAT:
        raise MeasuredDataError(f"{where}: field 'format' has value {manifest.get('format')!r}; "
                                f"allowed: {FORMAT!r}")
    if manifest.get("format_version") != FORMAT_VERSION:
        raise MeasuredDataError(f"{where}: field 'format_version' has value "
                                f"{manifest.get('format_version')!r}; allowed: {FORMAT_VERSION}")
    if manifest.get("kind") not in ("maps", "metrics"):
        raise MeasuredDataError(f"{where}: field 'kind' has value {manifest.get('kind')!r}; "
                                "allowed: 'maps', 'metrics'")
    if manifest["kind"] == "metrics":
        return _load_metrics(path, manifest, verify_checksums)
    prot = _need(manifest, "protocol", where, dict)
    pw = where + " protocol"
    venc = _positive(prot, "venc_cm_s", pw)
    vox = _need(prot, "voxel_size_mm", pw, list)
    if len(vox) != 2 or any(not isinstance(v, (int, float)) or v <= 0 for v in vox):
        raise MeasuredDataError(f"{pw}: field 'voxel_size_mm' has value {vox!r}; allowed: two "
                                "numbers > 0 (row, column spacing)")
    matrix = _need(prot, "matrix", pw, list)
    if len(matrix) != 2 or any(not isinstance(v, int) or v < 3 for v in matrix):
        raise MeasuredDataError(f"{pw}: field 'matrix' has value {matrix!r}; allowed: two "
                                "integers >= 3 (rows, columns)")
    _positive(prot, "slice_thickness_mm", pw)
    _positive(prot, "dynamic_duration_s", pw)
    times = _need(prot, "dynamic_times_s", pw, list)
    if not times or any(not isinstance(t, (int, float)) or not math.isfinite(t) for t in times):
        raise MeasuredDataError(f"{pw}: field 'dynamic_times_s' has value {times!r}; allowed: "
                                "a non-empty list of times in s")
    if any(b <= a for a, b in zip(times[:-1], times[1:])):
        raise MeasuredDataError(f"{pw}: field 'dynamic_times_s' is not increasing")
    _check_condition(manifest, where)
    entries = _need(manifest, "slices", where, list)
    if not entries:
        raise MeasuredDataError(f"{where}: field 'slices' is empty; allowed: one entry per slice")
    sums = manifest.get("files_sha256") or {}
    shape = (len(times), matrix[0], matrix[1])
    slices = {}
    for k, e in enumerate(entries):
        ew = f"{where} slices[{k}]"
        seg = _need(e, "segment", ew, int)
        name = _need(e, "file", ew, str)
        _need(e, "position_x_m", ew, (int, float))
        fpath = path / name
        if not fpath.exists():
            raise MeasuredDataError(f"{fpath}: missing (slice of segment {seg} named in "
                                    f"{mpath.name})")
        if verify_checksums and name in sums and sha256(fpath) != sums[name]:
            raise MeasuredDataError(f"{fpath}: checksum differs from files_sha256 in "
                                    f"{mpath.name} (the file was changed or truncated)")
        try:
            with np.load(fpath) as z:
                arrays = {key: z[key] for key in z.files}
        except Exception as exc:  # a truncated or foreign file
            raise MeasuredDataError(f"{fpath}: unreadable as .npz ({exc})") from None
        for key in ("velocity_cm_s", "roi"):
            if key not in arrays:
                raise MeasuredDataError(f"{fpath}: field '{key}' is missing")
            if arrays[key].shape != shape:
                raise MeasuredDataError(f"{fpath}: field '{key}' has shape {arrays[key].shape}; "
                                        f"allowed: {shape} (dynamics, rows, cols from "
                                        f"{mpath.name})")
        roi = arrays["roi"]
        if roi.dtype != bool:
            raise MeasuredDataError(f"{fpath}: field 'roi' has dtype {roi.dtype}; allowed: bool")
        v = arrays["velocity_cm_s"].astype(float)
        bad = roi & ~np.isfinite(v)
        if bad.any():
            d, i, j = (int(a[0]) for a in np.nonzero(bad))
            raise MeasuredDataError(f"{fpath}: field 'velocity_cm_s' has {int(bad.sum())} NaN or "
                                    f"infinite values inside the ROI (first: dynamic {d}, row "
                                    f"{i}, column {j})")
        if (np.abs(v[roi]) > venc * (1 + 1e-5)).any():
            raise MeasuredDataError(f"{fpath}: field 'velocity_cm_s' exceeds the VENC "
                                    f"({venc} cm/s) inside the ROI: not phase-contrast velocities")
        if seg in slices:
            raise MeasuredDataError(f"{ew}: field 'segment' {seg} appears twice")
        slices[seg] = SliceData(seg, float(e["position_x_m"]), np.where(roi, v, np.nan), roi,
                                arrays.get("magnitude"))
    return MeasuredDataSet(path, manifest, slices)
