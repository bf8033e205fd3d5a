"""`dcmdt synth` (issue 6): a measurement from a truth model that does not reveal the truth.

One real truth run (test profile, 0.5 s of fast wave after settling, two 0.25 s dynamics, one
slice) with a model extension and the scanner's background offset, both hidden: the data set
holds what a scanner hands over (manifest and slice files) and nothing that names them; the
truth, with the forward model's settings, is in truth.json beside it. (That `dcmdt synth`
reproduces the committed workflow data set bit for bit was measured by hand on 2026-12-21:
data_synthetic/test/fast_LOVIS_fill0.6's manifest and both slices, sha256-identical;
docs/discovery.md.)
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from dcmdt import measured

from .conftest import run_cli

pytestmark = pytest.mark.lammps

OFFSET_CM_S = 0.3


@pytest.fixture(scope="module")
def synthesized(tmp_path_factory):
    out = tmp_path_factory.mktemp("synth") / "data"
    proc = run_cli("synth", "--profile", "test", "--speed", "fast", "--fluid", "LOVIS",
                   "--fill", "0.6", "--effect", "tilt_deg=3",
                   "--effect", f"mri_background_offset={OFFSET_CM_S}", "--seed", "5",
                   "--duration", "0.5", "--dynamic-s", "0.25", "--segments", "1",
                   "--out", str(out), "--quiet")
    return out, json.loads(proc.stdout)


def test_the_data_set_holds_the_measurement_only(synthesized):
    out, printed = synthesized
    data = out / "fast_LOVIS_fill0.6"
    assert printed["data_sets"] == {"fast_LOVIS_fill0.6": str(data)}
    assert sorted(f.name for f in data.iterdir()) == ["manifest.json", "slice_seg01.npz"]
    text = (data / "manifest.json").read_text()
    for word in ("tilt", "offset", "effect", "truth", "truth_runs"):
        assert word not in text, word
    ds = measured.load(data)                      # what the discovery reads
    assert ds.condition["fluid"] == "LOVIS" and len(ds.protocol["dynamic_times_s"]) == 2


def test_the_truth_is_kept_beside_it(synthesized):
    out, _ = synthesized
    truth = json.loads((out / "truth.json").read_text())
    assert truth["effects"] == ["tilt_deg=3", f"mri_background_offset={OFFSET_CM_S}"]
    cond = truth["conditions"]["fast_LOVIS_fill0.6"]
    assert cond["forward_model"]["protocol"]["background_offset_cm_s"] == OFFSET_CM_S
    assert cond["scanner"]["background_offset_cm_s"] == OFFSET_CM_S
    assert cond["run_seed"] == 5 and cond["run_ranks"] == 1
    assert cond["noise_seed"] == cond["forward_model"]["protocol"]["seed"]
    run = json.loads((out / "truth_runs" / "fast_LOVIS_fill0.6" / "run.json").read_text())
    assert run["status"] == "complete" and run["parameters"]["effects"]["tilt_deg"] == 3.0


def test_the_offset_is_in_the_velocities_not_in_the_files(synthesized):
    """The hidden offset shows where a scanner's would, in the phase: the measured ROI-mean
    velocity of each dynamic minus the same truth run seen without offset and noise, over the
    same ROI, is the offset (the voxel noise, 0.0064 cm/s per voxel, averages to < 0.001 over
    an ROI of hundreds of voxels; bound 0.01 cm/s)."""
    import dataclasses

    from dcmdt import observation
    out, _ = synthesized
    ds = measured.load(out / "fast_LOVIS_fill0.6")
    fm = json.loads((out / "truth.json").read_text())["conditions"]["fast_LOVIS_fill0.6"]
    names = {f.name for f in dataclasses.fields(observation.Protocol)}
    settings = {k: tuple(v) if isinstance(v, list) else v
                for k, v in fm["forward_model"]["protocol"].items() if k in names}
    clean = observation.Protocol(**{**settings, "background_offset_cm_s": 0.0, "noise": False})
    twin = observation.observe_run(out / "truth_runs" / "fast_LOVIS_fill0.6", clean)[1]
    seen = ds.slices[1]
    for d in range(seen.velocity_cm_s.shape[0]):
        roi = seen.roi[d]
        assert roi.sum() > 100
        gap = np.mean(seen.velocity_cm_s[d][roi]) - np.mean(twin["velocity_cm_s"][d][roi])
        assert abs(gap - OFFSET_CM_S) < 0.01, (d, gap)


def test_a_bad_effect_stops_before_any_run(tmp_path):
    proc = run_cli("synth", "--profile", "test", "--speed", "fast", "--fluid", "LOVIS",
                   "--fill", "0.6", "--effect", "tilt_deg=steep", "--out",
                   str(tmp_path / "d"), check=False)
    assert proc.returncode != 0
    assert "tilt_deg" in proc.stderr and "steep" in proc.stderr and "number" in proc.stderr
    assert not (tmp_path / "d").exists()
