"""Discovery with the real simulator on the committed single-effect data sets (issue 6):
data_synthetic/discovery_test/<case>/ were made by `dcmdt synth` (test profile, fast wave,
LOVIS, fill 0.6, 8 s, slices 1-3, 0.5 s dynamics; seeds and effects in each truth.json).

All cases share one simulation directory: the baseline, the replicate and the seven signature
runs are made once, then each named effect costs one calibration run. The truth is read only
to score (dcmdt.discovery_bench); the discovery never sees it.
"""
from __future__ import annotations

import pytest

from dcmdt.discovery_bench import score

from .conftest import ROOT

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

CASES = sorted((ROOT / "data_synthetic" / "discovery_test").iterdir())
# calibrated theta within this of the truth (theta: rheology 1 - n; occlusion scale - 1;
# timing s; tilt degrees): about 1/4 of the larger magnitude, the spread of the linear
# estimate under the twin's chaotic noise (docs/discovery.md)
TOLERANCE = {"rheology": 0.12, "timing_offset_s": 0.25, "occlusion_scale": 0.08, "tilt_deg": 3.0}


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    out = tmp_path_factory.mktemp("discovery")
    return {r["case"]: r for r in score(CASES, "test", out, out / "runs", log=lambda m: None)["cases"]}


@pytest.mark.parametrize("case", [c.name for c in CASES])
def test_discovery_names_the_hidden_effect(scored, case):
    r = scored[case]
    assert r["named"] == r["true_effect"], r
    if r["true_effect"] == "none":
        assert r["warning"] is None
        return
    assert abs(r["theta"] - r["true_theta"]) <= TOLERANCE[r["true_effect"]], r
    # the gap on the held-out dynamics at least halves
    assert r["tss_after"] <= 0.5 * r["tss_before"], r
