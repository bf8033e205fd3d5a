"""PC-MRI DICOM in (issue 9): the committed synthetic data sets written out as DICOM by the
tests themselves (classic single-frame and enhanced multi-frame MR objects) and imported back.

Known answers: the stored phase is 12 bits over +-VENC (slope 2, intercept -4096, the Siemens
layout), one step VENC / 2048, so a velocity comes back within half a step, VENC / 4096; the ROI, times and geometry come back exactly. The TSS of the
comparison cannot move by more than the import's own difference: TSS is a squared Euclidean
distance, so |sqrt(TSS(twin, imported)) - sqrt(TSS(twin, original))| <= sqrt(TSS(original,
imported)) for any twin series. Every defect is refused naming the file and the tag.
"""
from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pydicom
import pytest

from dcmdt import dicom_io, measured, stats
from dcmdt.cli import main
from dcmdt.config import load_config
from dcmdt.validation import design

from .conftest import ROOT

DATA = ROOT / "data_synthetic/test"
ONE = DATA / "fast_HIVIS_fill0.6"


def _import(dirs, out, venc=None, extra=()):
    args = ["import-dicom", *map(str, dirs), "--condition", "speed=fast,fluid=HIVIS,fill=0.6",
            "--out", str(out), "--profile", "test", *extra]
    if venc:
        args += ["--venc", str(venc)]
    return main(args)


@pytest.mark.parametrize("kind", ["classic", "enhanced"])
def test_round_trip_recovers_the_field(tmp_path, kind):
    src = measured.load(ONE)
    dirs = dicom_io.export_dataset(src, tmp_path / "dcm", kind)
    assert _import(dirs, tmp_path / "back") == 0
    back = measured.load(tmp_path / "back")
    venc = src.protocol["venc_cm_s"]
    assert back.protocol["venc_cm_s"] == venc
    assert back.manifest["provenance"]["venc_source"].startswith("header")
    assert back.protocol["dynamic_times_s"] == src.protocol["dynamic_times_s"]
    assert back.protocol["voxel_size_mm"] == src.protocol["voxel_size_mm"]
    assert back.protocol["slice_thickness_mm"] == src.protocol["slice_thickness_mm"]
    for e_src, e_back in zip(src.manifest["slices"], back.manifest["slices"]):
        assert e_back["segment"] == e_src["segment"]          # placed by its x position
        np.testing.assert_allclose(e_back["image_position_m"], e_src["image_position_m"],
                                   atol=1e-7)
        assert e_back["row_direction"] == e_src["row_direction"]
    for seg, s in src.slices.items():
        b = back.slices[seg]
        assert (b.roi == s.roi).all()
        err = np.abs(b.velocity_cm_s[s.roi] - s.velocity_cm_s[s.roi]).max()
        assert err <= venc / 4096 * (1 + 1e-6)


def test_missing_venc_is_refused_then_supplied(tmp_path):
    src = measured.load(ONE)
    dirs = dicom_io.export_dataset(src, tmp_path / "dcm", "classic", venc_in_header=False)
    with pytest.raises(dicom_io.DicomImportError,
                       match=r"P_000\.dcm: tag VelocityEncodingMaximumValue \(0018,9217\).*--venc"):
        dicom_io.read_slice(dirs[0])
    assert _import(dirs, tmp_path / "back", venc=src.protocol["venc_cm_s"]) == 0
    back = measured.load(tmp_path / "back")
    assert back.manifest["provenance"]["venc_source"] == "--venc (not in the headers)"


def _edit(path, **values):
    ds = pydicom.dcmread(path)
    for k, v in values.items():
        setattr(ds, k, v)
    ds.save_as(path)


def test_inconsistent_geometry_mixed_series_and_non_pc_are_refused(tmp_path):
    src = measured.load(ONE)
    d = dicom_io.export_dataset(src, tmp_path / "dcm", "classic")[0]
    work = tmp_path / "w"
    shutil.copytree(d, work)
    _edit(work / "P_002.dcm", ImagePositionPatient=[20.0, -55.0, 55.0])
    with pytest.raises(dicom_io.DicomImportError,
                       match=r"P_002\.dcm: tag ImagePositionPatient \(0020,0032\).*inconsistent"):
        dicom_io.read_slice(work)
    shutil.rmtree(work)
    shutil.copytree(d, work)
    _edit(work / "P_001.dcm", SeriesInstanceUID="1.2.3.4")
    with pytest.raises(dicom_io.DicomImportError, match=r"SeriesInstanceUID \(0020,000E\).*mixed"):
        dicom_io.read_slice(work)
    shutil.rmtree(work)
    shutil.copytree(d, work)
    _edit(work / "M_000.dcm", ImageType=["DERIVED", "SECONDARY", "OTHER"])
    with pytest.raises(dicom_io.DicomImportError,
                       match=r"M_000\.dcm: tag ImageType \(0008,0008\).*not a phase-contrast"):
        dicom_io.read_slice(work)
    e = dicom_io.export_dataset(src, tmp_path / "dcm_e", "enhanced")[0]
    ds = pydicom.dcmread(e / "M_enhanced.dcm")
    ds.PerFrameFunctionalGroupsSequence[1].MRImageFrameTypeSequence[0].ComplexImageComponent = \
        "REAL"
    ds.save_as(e / "M_enhanced.dcm")
    with pytest.raises(dicom_io.DicomImportError,
                       match=r"M_enhanced\.dcm: frame 2: tag ComplexImageComponent \(0008,9208\)"):
        dicom_io.read_slice(e)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "x.dcm").write_text("not dicom")
    with pytest.raises(dicom_io.DicomImportError, match=r"x\.dcm: not a DICOM file"):
        dicom_io.read_slice(tmp_path / "junk")
    with pytest.raises(dicom_io.DicomImportError, match="nowhere: no such directory"):
        dicom_io.read_slice(tmp_path / "nowhere")


def _measured_summary(data_dir, out):
    assert main(["metrics", "--measured", str(data_dir), "--out", str(out)]) == 0
    return pd.read_csv(out / "metrics.csv"), pd.read_csv(out / "contraction.csv")


def test_tss_and_anova_survive_the_round_trip(tmp_path):
    """All 8 design points through DICOM (classic for the slow wave, enhanced for the fast):
    the mean-velocity series move by sqrt(TSS) <= 1e-3 cm/s, which bounds the change of the
    golden twin-vs-measured TSS (triangle inequality); the measured ANOVA of the response
    (contraction-mean bottom-wall shear at the response segment) keeps its effects within
    0.01 1/s and its p-values within 0.01."""
    wf = load_config("test")["workflow"]
    golden = json.loads((ROOT / "tests/golden/test/validation_metrics.json").read_text())
    rows = {"original": [], "imported": []}
    for c in design(wf):
        src = DATA / c.name
        dirs = dicom_io.export_dataset(measured.load(src), tmp_path / "dcm" / c.name,
                                       "classic" if c.speed == "slow" else "enhanced")
        cond = f"speed={c.speed},fluid={c.fluid},fill={c.fill}"
        assert main(["import-dicom", *map(str, dirs), "--condition", cond, "--out",
                     str(tmp_path / "imp" / c.name), "--profile", "test"]) == 0
        mo, co = _measured_summary(src, tmp_path / "m_o" / c.name)
        mi, ci = _measured_summary(tmp_path / "imp" / c.name, tmp_path / "m_i" / c.name)
        for seg in wf["slices"]:
            xo = mo[mo.segment == seg].sort_values("time_s").mean_velocity_cm_s.to_numpy()
            xi = mi[mi.segment == seg].sort_values("time_s").mean_velocity_cm_s.to_numpy()
            d = np.sqrt(stats.tss(xo, xi))
            assert d <= 1e-3, (c.name, seg, d)
            g = next(r for r in golden["conditions"] if r["speed"] == c.speed and
                     r["fluid"] == c.fluid and r["fill"] == c.fill and r["segment"] == seg)
            if g["tss_mean_velocity"] is not None:
                lo, hi = (max(np.sqrt(g["tss_mean_velocity"]) - d, 0) ** 2,
                          (np.sqrt(g["tss_mean_velocity"]) + d) ** 2)
                assert hi - lo <= 0.01 * g["tss_mean_velocity"] + 1e-5
        for name, table in (("original", co), ("imported", ci)):
            r = table[table.segment == wf["response_segment"]].iloc[0]
            rows[name].append({**c.as_dict(),
                               "measured": r.mean_bottom_wall_shear_rate_contraction_s})
    a = {k: stats.anova(pd.DataFrame(v), "measured") for k, v in rows.items()}
    for factor in stats.FACTORS:
        assert a["imported"][factor]["effect"] == pytest.approx(a["original"][factor]["effect"],
                                                                abs=0.01)
        assert a["imported"][factor]["p"] == pytest.approx(a["original"][factor]["p"], abs=0.01)
    # and the original's ANOVA is the workflow's own (the golden file)
    for factor in stats.FACTORS:
        assert a["original"][factor]["effect"] == pytest.approx(
            golden["anova"]["measured"][factor]["effect"], abs=1e-6)
