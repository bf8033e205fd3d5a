"""Phase-contrast MRI in DICOM, in and out of the measured-data-set format (issue 9;
docs/observation.md section 6). Plumbing only: every number comes from the headers.

Read (`import_series`): one directory per slice, holding the phase and magnitude images of
all its dynamics, as classic single-frame MR Image objects (one file per image) or enhanced
multi-frame MR Image objects (one file per image kind, a frame per dynamic). Per frame:

- kind: ImageType value 3 `P` / `M` (classic) or ComplexImageComponent `PHASE` / `MAGNITUDE`
  (enhanced, MR Image Frame Type Sequence); anything else is not a PC image and is refused;
- velocity: rescaled value R = stored x RescaleSlope + RescaleIntercept (the Pixel Value
  Transformation Sequence in enhanced objects); R is the velocity in cm/s when RescaleType
  (0028,1054) is `CM/S`, otherwise a phase whose full rescaled range +-2^BitsStored spans
  +-VENC: v = VENC R / 2^BitsStored (Siemens: 12 bits stored 0 ... 4095, slope 2, intercept
  -4096, so R runs -4096 ... 4094);
- VENC: Velocity Encoding Maximum Value (0018,9217), in the MR Velocity Encoding Sequence
  (0018,9197) or at the top level; where a vendor keeps it in a private tag, `venc_cm_s`
  supplies it and the manifest says so;
- geometry: ImagePositionPatient, ImageOrientationPatient, PixelSpacing, SliceThickness (per
  frame or shared functional groups); every image of a slice must agree;
- time: TriggerTime (ms after the wave-start trigger; classic) or Temporal Position Time
  Offset (s; enhanced Frame Content Sequence) -> dynamic centre times, the duration their
  spacing;
- ROI: voxels whose magnitude is >= 0.5 of the full-voxel signal (the 99th percentile of the
  slice's magnitude), as the synthetic scanner's rule.

Write (`export_dataset`): a measured data set as such DICOM series (both kinds), for the tests
and for labs that want to load our synthetic data into their own tools.
"""
from __future__ import annotations

import datetime
from pathlib import Path

import numpy as np

from .measured import MeasuredDataError

MR_STORAGE = "1.2.840.10008.5.1.4.1.1.4"
ENHANCED_MR_STORAGE = "1.2.840.10008.5.1.4.1.1.4.1"
BITS = 12
ROI_FRACTION = 0.5


class DicomImportError(MeasuredDataError):
    """A DICOM series that cannot be imported: the message names the file and the tag."""


# ---------------------------------------------------------------- writing (tests, export)

def _uid(root: str, *parts: int) -> str:
    return root + ".".join(str(p) for p in parts)


def _base(ds, study_uid: str, series_uid: str, frame_uid: str) -> None:
    ds.PatientName, ds.PatientID, ds.Modality = "DCM^phantom", "dcmdt", "MR"
    ds.StudyInstanceUID, ds.SeriesInstanceUID = study_uid, series_uid
    ds.FrameOfReferenceUID = frame_uid
    ds.StudyDate = ds.SeriesDate = "20260101"
    ds.Manufacturer = "dcmdt synthetic PC-MRI"
    ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = 16, BITS, BITS - 1


def _stored_phase(v_cm_s: np.ndarray, venc: float) -> tuple[np.ndarray, float, float]:
    """Stored values 0 ... 2^BITS - 1 with slope 2, intercept -2^BITS (the Siemens layout):
    R = v / VENC 2^BITS, one stored step = VENC / 2^(BITS - 1)."""
    full = 2 ** BITS
    r = np.clip(np.nan_to_num(v_cm_s, nan=0.0) / venc * full, -full, full - 2)
    stored = np.round((r + full) / 2.0).astype(np.uint16)
    return stored, 2.0, -float(full)


def _stored_magnitude(m: np.ndarray) -> tuple[np.ndarray, float, float]:
    top = 2 ** BITS - 1
    return np.round(np.clip(m, 0, 1) * top).astype(np.uint16), 1.0 / top, 0.0


def export_dataset(data, out: Path, kind: str = "classic", venc_in_header: bool = True) -> list[Path]:
    """The measured data set `data` (dcmdt.measured.MeasuredDataSet) as PC-MRI DICOM, one
    directory per slice under `out`; returns the slice directories."""
    import pydicom
    from pydicom.dataset import Dataset, FileMetaDataset
    from pydicom.sequence import Sequence
    from pydicom.uid import ExplicitVRLittleEndian
    if kind not in ("classic", "enhanced"):
        raise ValueError(f"kind {kind!r}; allowed: classic, enhanced")
    root = "1.2.826.0.1.3680043.10.1455."
    prot, man = data.protocol, data.manifest
    venc = float(prot["venc_cm_s"])
    times = np.asarray(prot["dynamic_times_s"], float)
    dirs = []
    for s_i, entry in enumerate(man["slices"]):
        seg = entry["segment"]
        sl = data.slices[seg]
        d = Path(out) / f"seg{seg:02d}"
        d.mkdir(parents=True, exist_ok=True)
        dirs.append(d)
        pos = [round(c * 1000.0, 4) for c in entry["image_position_m"]]
        orient = list(entry["row_direction"]) + list(entry["column_direction"])
        mag = sl.magnitude if sl.magnitude is not None else sl.roi.astype(np.float32)
        study, frame = _uid(root, 1), _uid(root, 2)
        images = {"P": [_stored_phase(sl.velocity_cm_s[t], venc) for t in range(len(times))],
                  "M": [_stored_magnitude(mag[t]) for t in range(len(times))]}
        for k_i, (tag, frames) in enumerate(images.items()):
            series = _uid(root, 3, s_i, k_i)

            def new(sop_class, instance):
                meta = FileMetaDataset()
                meta.MediaStorageSOPClassUID, meta.MediaStorageSOPInstanceUID = sop_class, instance
                meta.TransferSyntaxUID = ExplicitVRLittleEndian
                ds = Dataset()
                ds.file_meta = meta
                ds.SOPClassUID, ds.SOPInstanceUID = sop_class, instance
                _base(ds, study, series, frame)
                ds.Rows, ds.Columns = frames[0][0].shape
                ds.PixelRepresentation = 0
                return ds

            def venc_seq():
                item = Dataset()
                item.VelocityEncodingDirection = [1.0, 0.0, 0.0]
                item.VelocityEncodingMinimumValue = -venc
                item.VelocityEncodingMaximumValue = venc
                return Sequence([item])
            if kind == "classic":
                for t, (stored, slope, icpt) in enumerate(frames):
                    ds = new(MR_STORAGE, _uid(root, 4, s_i, k_i, t))
                    ds.ImageType = ["ORIGINAL", "PRIMARY", tag, "ND"]
                    ds.ImagePositionPatient, ds.ImageOrientationPatient = pos, orient
                    ds.PixelSpacing = list(prot["voxel_size_mm"])
                    ds.SliceThickness = prot["slice_thickness_mm"]
                    ds.TriggerTime = round(float(times[t]) * 1000.0, 3)
                    ds.InstanceNumber = t + 1
                    ds.RescaleSlope, ds.RescaleIntercept = slope, icpt
                    if tag == "P" and venc_in_header:
                        ds.MRVelocityEncodingSequence = venc_seq()
                    ds.PixelData = stored.tobytes()
                    pydicom.dcmwrite(d / f"{tag}_{t:03d}.dcm", ds, enforce_file_format=True)
            else:
                ds = new(ENHANCED_MR_STORAGE, _uid(root, 5, s_i, k_i))
                ds.ImageType = ["ORIGINAL", "PRIMARY", "VELOCITY" if tag == "P" else "M", "NONE"]
                ds.NumberOfFrames = len(frames)
                shared = Dataset()
                pm = Dataset()
                pm.PixelSpacing, pm.SliceThickness = list(prot["voxel_size_mm"]), \
                    prot["slice_thickness_mm"]
                po = Dataset()
                po.ImageOrientationPatient = orient
                shared.PixelMeasuresSequence, shared.PlaneOrientationSequence = \
                    Sequence([pm]), Sequence([po])
                if tag == "P" and venc_in_header:
                    shared.MRVelocityEncodingSequence = venc_seq()
                ds.SharedFunctionalGroupsSequence = Sequence([shared])
                per = []
                for t, (_, slope, icpt) in enumerate(frames):
                    fg = Dataset()
                    pp = Dataset()
                    pp.ImagePositionPatient = pos
                    fc = Dataset()
                    fc.TemporalPositionTimeOffset = float(times[t])
                    fc.FrameAcquisitionNumber = t + 1
                    ft = Dataset()
                    ft.FrameType = ["ORIGINAL", "PRIMARY", "VELOCITY" if tag == "P" else "M",
                                    "NONE"]
                    ft.ComplexImageComponent = "PHASE" if tag == "P" else "MAGNITUDE"
                    pv = Dataset()
                    pv.RescaleSlope, pv.RescaleIntercept, pv.RescaleType = slope, icpt, "US"
                    fg.PlanePositionSequence, fg.FrameContentSequence = Sequence([pp]), \
                        Sequence([fc])
                    fg.MRImageFrameTypeSequence = Sequence([ft])
                    fg.PixelValueTransformationSequence = Sequence([pv])
                    per.append(fg)
                ds.PerFrameFunctionalGroupsSequence = Sequence(per)
                ds.PixelData = np.stack([f[0] for f in frames]).tobytes()
                pydicom.dcmwrite(d / f"{tag}_enhanced.dcm", ds, enforce_file_format=True)
    return dirs


# ---------------------------------------------------------------- reading

def _frames(path: Path, ds) -> list[dict]:
    """Every frame of one file: kind, geometry, time, rescale, VENC (None when absent)."""
    def first(seq_name, holder):
        seq = getattr(holder, seq_name, None)
        return seq[0] if seq else None

    def venc_of(holder):
        if holder is None:
            return None
        item = first("MRVelocityEncodingSequence", holder)
        for h in (item, holder):
            if h is not None and "VelocityEncodingMaximumValue" in h:
                return float(h.VelocityEncodingMaximumValue)
        return None

    def need(holder, keyword, tag):
        if holder is None or keyword not in holder:
            raise DicomImportError(f"{path}: tag {keyword} {tag} is missing")
        return holder.data_element(keyword).value

    bits = int(need(ds, "BitsStored", "(0028,0101)"))
    sop = str(getattr(ds, "SOPClassUID", ""))
    if sop == ENHANCED_MR_STORAGE or "PerFrameFunctionalGroupsSequence" in ds:
        shared = first("SharedFunctionalGroupsSequence", ds)
        arr = ds.pixel_array.reshape(int(ds.NumberOfFrames), int(ds.Rows), int(ds.Columns))
        out = []
        for i, fg in enumerate(ds.PerFrameFunctionalGroupsSequence):
            def grp(name):
                return first(name, fg) or (first(name, shared) if shared else None)
            ft = grp("MRImageFrameTypeSequence")
            comp = str(getattr(ft, "ComplexImageComponent", "")) if ft else ""
            kind = {"PHASE": "P", "MAGNITUDE": "M"}.get(comp)
            if kind is None:
                raise DicomImportError(f"{path}: frame {i + 1}: tag ComplexImageComponent "
                                       f"(0008,9208) has value {comp!r}; allowed: PHASE, "
                                       "MAGNITUDE (not a phase-contrast image)")
            pv = grp("PixelValueTransformationSequence")
            pm, po, pp = grp("PixelMeasuresSequence"), grp("PlaneOrientationSequence"), \
                grp("PlanePositionSequence")
            fc = grp("FrameContentSequence")
            out.append({
                "kind": kind, "pixels": arr[i],
                "slope": float(getattr(pv, "RescaleSlope", 1.0)) if pv else 1.0,
                "intercept": float(getattr(pv, "RescaleIntercept", 0.0)) if pv else 0.0,
                "rescale_type": str(getattr(pv, "RescaleType", "")) if pv else "",
                "position": [float(v) for v in need(pp, "ImagePositionPatient", "(0020,0032)")],
                "orientation": [float(v) for v in need(po, "ImageOrientationPatient",
                                                       "(0020,0037)")],
                "spacing": [float(v) for v in need(pm, "PixelSpacing", "(0028,0030)")],
                "thickness": float(need(pm, "SliceThickness", "(0018,0050)")),
                "time_s": float(need(fc, "TemporalPositionTimeOffset", "(0020,930D)")),
                "venc": venc_of(fg) or venc_of(shared), "bits": bits,
                "series": str(ds.SeriesInstanceUID), "frame": i + 1})
        return out
    image_type = [str(v) for v in getattr(ds, "ImageType", [])]
    kind = image_type[2] if len(image_type) > 2 and image_type[2] in ("P", "M") else None
    if kind is None:
        shown = "\\".join(image_type) or "none"
        raise DicomImportError(f"{path}: tag ImageType (0008,0008) has value {shown}; allowed: "
                               "value 3 P (phase) or M (magnitude): not a phase-contrast image")
    return [{"kind": kind, "pixels": ds.pixel_array,
             "slope": float(getattr(ds, "RescaleSlope", 1.0)),
             "intercept": float(getattr(ds, "RescaleIntercept", 0.0)),
             "rescale_type": str(getattr(ds, "RescaleType", "")),
             "position": [float(v) for v in need(ds, "ImagePositionPatient", "(0020,0032)")],
             "orientation": [float(v) for v in need(ds, "ImageOrientationPatient",
                                                    "(0020,0037)")],
             "spacing": [float(v) for v in need(ds, "PixelSpacing", "(0028,0030)")],
             "thickness": float(need(ds, "SliceThickness", "(0018,0050)")),
             "time_s": float(need(ds, "TriggerTime", "(0018,1060)")) / 1000.0,
             "venc": venc_of(ds), "bits": bits, "series": str(ds.SeriesInstanceUID),
             "frame": 1}]


def read_slice(series_dir: Path, venc_cm_s: float | None = None) -> dict:
    """One slice's phase and magnitude frames -> velocity (cm/s), magnitude, ROI, times and
    geometry; every inconsistency raises DicomImportError naming the file and the tag."""
    import pydicom
    from pydicom.errors import InvalidDicomError
    if not Path(series_dir).is_dir():
        raise DicomImportError(f"{series_dir}: no such directory (SERIES_DIR: one slice's "
                               "PC-MRI series)")
    files = sorted(p for p in Path(series_dir).iterdir() if p.is_file())
    if not files:
        raise DicomImportError(f"{series_dir}: no files (a directory of one slice's PC-MRI "
                               "series)")
    frames = []
    for f in files:
        try:
            ds = pydicom.dcmread(f)
        except (InvalidDicomError, OSError) as exc:
            raise DicomImportError(f"{f}: not a DICOM file ({exc})") from None
        if str(getattr(ds, "Modality", "")) != "MR":
            raise DicomImportError(f"{f}: tag Modality (0008,0060) has value "
                                   f"{getattr(ds, 'Modality', None)!r}; allowed: 'MR'")
        frames += [dict(fr, file=f) for fr in _frames(f, ds)]
    ref = frames[0]
    for fr in frames[1:]:
        for key, tag, name in (("orientation", "(0020,0037)", "ImageOrientationPatient"),
                               ("spacing", "(0028,0030)", "PixelSpacing"),
                               ("position", "(0020,0032)", "ImagePositionPatient")):
            if not np.allclose(fr[key], ref[key], atol=1e-3):
                raise DicomImportError(
                    f"{fr['file']}: tag {name} {tag} is {fr[key]}, but {ref['file'].name} has "
                    f"{ref[key]}: inconsistent slice geometry (images of two slices or a moved "
                    "slice in one series directory; give each slice its own directory)")
        if abs(fr["thickness"] - ref["thickness"]) > 1e-3:
            raise DicomImportError(f"{fr['file']}: tag SliceThickness (0018,0050) is "
                                   f"{fr['thickness']}, but {ref['file'].name} has "
                                   f"{ref['thickness']}: inconsistent slice geometry")
        if fr["pixels"].shape != ref["pixels"].shape:
            raise DicomImportError(f"{fr['file']}: Rows x Columns {fr['pixels'].shape} differ "
                                   f"from {ref['file'].name} {ref['pixels'].shape}")
    phase = sorted((f for f in frames if f["kind"] == "P"), key=lambda f: f["time_s"])
    mag = sorted((f for f in frames if f["kind"] == "M"), key=lambda f: f["time_s"])
    if not phase or not mag:
        raise DicomImportError(f"{series_dir}: {'no phase' if not phase else 'no magnitude'} "
                               "images (ImageType P / M or ComplexImageComponent): a PC slice "
                               "needs both")
    series = {f["series"] for f in phase}
    if len(series) > 1:
        raise DicomImportError(f"{phase[-1]['file']}: tag SeriesInstanceUID (0020,000E): the "
                               f"phase images come from {len(series)} series (mixed series in "
                               "one directory)")
    t_p, t_m = [f["time_s"] for f in phase], [f["time_s"] for f in mag]
    if len(set(t_p)) != len(t_p) or not np.allclose(t_p, t_m, atol=1e-4):
        raise DicomImportError(f"{series_dir}: the phase and magnitude images do not pair up "
                               "one per dynamic by TriggerTime / TemporalPositionTimeOffset "
                               f"(phase {t_p}, magnitude {t_m})")
    vencs = {f["venc"] for f in phase}
    venc_source = "header (0018,9217)"
    if None in vencs:
        if venc_cm_s is None:
            f = next(f for f in phase if f["venc"] is None)
            raise DicomImportError(f"{f['file']}: tag VelocityEncodingMaximumValue (0018,9217) "
                                   "is missing (no VENC); give it with --venc (cm/s) where the "
                                   "vendor keeps it in a private tag")
        venc, venc_source = float(venc_cm_s), "--venc (not in the headers)"
    elif len(vencs) > 1:
        raise DicomImportError(f"{series_dir}: tag VelocityEncodingMaximumValue (0018,9217) "
                               f"differs between images: {sorted(vencs)}")
    else:
        venc = vencs.pop()
        if venc_cm_s is not None and abs(venc_cm_s - venc) > 1e-9:
            raise DicomImportError(f"{phase[0]['file']}: --venc {venc_cm_s} differs from tag "
                                   f"VelocityEncodingMaximumValue (0018,9217) {venc}")
    vel = []
    for f in phase:
        r = f["pixels"].astype(float) * f["slope"] + f["intercept"]
        vel.append(r if f["rescale_type"].upper() == "CM/S"
                   else venc * r / 2 ** f["bits"])
    m = np.stack([f["pixels"].astype(float) * f["slope"] + f["intercept"] for f in mag])
    # the full-voxel signal: the 99.9th percentile of the series' magnitude. The 99th read
    # 0.96 of it on a contracted slice whose fully wetted voxels are < 1 % of the frames (the
    # test profile's fast wave, HIVIS, segment 1, made 2026-12-22), which moved the ROI's edge
    # voxels; the 99.9th reproduces every committed data set's ROI exactly
    full = float(np.percentile(m, 99.9)) if m.max() > 0 else 1.0
    roi = m >= ROI_FRACTION * full
    times = np.array(t_p)
    return {"velocity_cm_s": np.where(roi, np.stack(vel), np.nan), "roi": roi,
            "magnitude": (m / full).astype(np.float32), "times_s": times,
            "venc_cm_s": venc, "venc_source": venc_source,
            "position_mm": ref["position"], "orientation": ref["orientation"],
            "spacing_mm": ref["spacing"], "thickness_mm": ref["thickness"],
            "files": [str(f["file"]) for f in frames]}


def import_series(series_dirs: list[Path], condition: dict, out: Path,
                  segments: list[int] | None, segment_x_m: dict[int, float],
                  venc_cm_s: float | None = None) -> Path:
    """Slices (one directory each) -> a measured data set in `out` (dcmdt.measured.write)."""
    from . import measured
    slices = [read_slice(d, venc_cm_s) for d in series_dirs]
    ref = slices[0]
    for d, s in zip(series_dirs[1:], slices[1:]):
        for key, what in (("times_s", "dynamic times"), ("spacing_mm", "PixelSpacing"),
                          ("thickness_mm", "SliceThickness"), ("venc_cm_s", "VENC")):
            a, b = np.atleast_1d(s[key]), np.atleast_1d(ref[key])
            if a.shape != b.shape or not np.allclose(a, b, atol=1e-4):
                raise DicomImportError(f"{d}: {what} {s[key]} differ from {series_dirs[0]}'s "
                                       f"{ref[key]}: the slices of one data set share a "
                                       "protocol")
        if s["velocity_cm_s"].shape != ref["velocity_cm_s"].shape:
            raise DicomImportError(f"{d}: matrix {s['velocity_cm_s'].shape[1:]} differs from "
                                   f"{series_dirs[0]}'s {ref['velocity_cm_s'].shape[1:]}")
    xs = [s["position_mm"][0] / 1000.0 for s in slices]
    if segments is None:
        segments = [min(segment_x_m, key=lambda k: abs(segment_x_m[k] - x)) for x in xs]
    if len(segments) != len(slices) or len(set(segments)) != len(segments):
        raise DicomImportError(f"--segments {segments}: allowed: one distinct segment per "
                               f"series directory ({len(slices)})")
    times = ref["times_s"]
    rest = [s["velocity_cm_s"][0][s["roi"][0]] for s in slices]
    protocol = {"venc_cm_s": ref["venc_cm_s"], "voxel_size_mm": ref["spacing_mm"],
                "matrix": list(ref["velocity_cm_s"].shape[1:]),
                "slice_thickness_mm": ref["thickness_mm"],
                "encoding": "through-plane velocity, positive = antegrade (+x)",
                "dynamic_duration_s": float(np.median(np.diff(times))) if len(times) > 1
                else 1.0,
                "dynamic_times_s": [round(float(t), 6) for t in times],
                "time_origin": "wave start (TriggerTime / TemporalPositionTimeOffset)",
                "noise_at_rest_cm_s": {"mean": round(float(np.mean(np.concatenate(rest))), 6),
                                       "std": round(float(np.std(np.concatenate(rest))), 6)},
                "roi": f"voxels with magnitude >= {ROI_FRACTION} of the full-voxel signal "
                       "(99th percentile of the slice)"}
    arrays = {seg: {k: s[k] for k in ("velocity_cm_s", "roi", "magnitude")}
              for seg, s in zip(segments, slices)}
    provenance = {"source": "dcmdt import-dicom", "venc_source": ref["venc_source"],
                  "series_dirs": [str(d) for d in series_dirs],
                  "imported": datetime.datetime.now(datetime.timezone.utc).isoformat(
                      timespec="seconds")}
    return measured.write(out, protocol, condition, arrays,
                          {seg: x for seg, x in zip(segments, xs)}, provenance,
                          {seg: [c / 1000.0 for c in s["position_mm"]]
                           for seg, s in zip(segments, slices)},
                          {seg: s["orientation"] for seg, s in zip(segments, slices)})
