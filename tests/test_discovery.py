"""Discovery with the real simulator on the committed single-effect data sets (issue 6):
data_synthetic/discovery_test/<case>/ were made by `dcmdt synth` (test profile, fast wave,
LOVIS, fill 0.6, 8 s, slices 1-3, 0.5 s dynamics; seeds and effects in each truth.json).

All cases share one simulation directory: the baseline, the replicate and the seven signature
runs are made once, then each named effect costs one or two calibration runs. The truth is
read only to score (dcmdt.discovery_bench); the discovery never sees it.

Measured (docs/discovery.md): every effect is named and every null case answers none; the
calibration meets its tolerance and halves the held-out TSS for the timing offset and the tilt,
not yet for the occlusion scale and the rheology (chaotic particle noise of the 4 mm twin makes
the chi2 of single calibration runs noisy): that part is a strict expected failure below.
"""
from __future__ import annotations

import pytest

from dcmdt.discovery_bench import score

from .conftest import ROOT

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

CASES = sorted((ROOT / "data_synthetic" / "discovery_test").iterdir())
# calibrated theta within this of the truth (theta: rheology 1 - n; occlusion scale - 1;
# timing s; tilt degrees): a quarter to a half of the smaller magnitude tested
TOLERANCE = {"rheology": 0.12, "timing_offset_s": 0.25, "occlusion_scale": 0.06, "tilt_deg": 2.5}
CALIBRATED = ("timing_offset_s", "tilt_deg")      # effects whose calibration is held to it


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    out = tmp_path_factory.mktemp("discovery")
    result = score(CASES, "test", out, out / "runs", log=lambda m: None)
    return {r["case"]: r for r in result["cases"]}


def _calibrated(r: dict) -> bool:
    return (abs(r["theta"] - r["true_theta"]) <= TOLERANCE[r["true_effect"]]
            and r["tss_after"] <= 0.5 * r["tss_before"])


@pytest.mark.parametrize("case", [c.name for c in CASES])
def test_discovery_names_the_hidden_effect(scored, case):
    r = scored[case]
    assert r["named"] == r["true_effect"], r
    if r["true_effect"] == "none":
        assert r["warning"] is None and r["theta"] is None
        return
    assert r["theta"] * r["true_theta"] > 0, r          # the right direction
    if r["true_effect"] in CALIBRATED:
        # within the tolerance, and the gap on the held-out dynamics at least halves
        assert _calibrated(r), r


@pytest.mark.xfail(strict=True, reason="occlusion scale and rheology: the simulator calibration "
                   "misses the tolerance or the 50 % TSS reduction in 3 of 4 cases (measured; "
                   "docs/discovery.md)")
def test_every_effect_is_calibrated_and_halves_the_gap(scored):
    assert all(_calibrated(r) for r in scored.values() if r["true_effect"] != "none")
