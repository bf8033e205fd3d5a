"""Discovery with the real simulator on the committed single-effect data sets (issue 6):
data_synthetic/discovery_test/<case>/ were made by `dcmdt synth` (test profile, fast wave,
LOVIS, fill 0.6, 8 s, slices 1-3, 0.5 s dynamics; seeds and effects in each truth.json).

The suite's library (`dcmdt discover --candidates`) is three of the four effects the cases hide
(timing, occlusion, tilt) and the scanner's background offset (no run): nine of the eleven cases
(the two rheology cases need the rheology candidate, and the library's other weak candidates
cost two runs each and mirrored pairs: `python benchmarks/discovery.py --profile test` runs the
whole library on all eleven; measured there with the former default: 10 of 11 named, none on
the nulls;
docs/discovery.md). All cases share one simulation directory: the baseline (the workflow's
run of the same config, when tests/test_workflow.py left it), the three replicates, the three
signature runs, and a mirrored probe (at two seeds, side by side) where a candidate in
contention has theta of the other sign than its probe; then the calibrated case costs one or
two calibration runs (each alone, on one rank: every discovery run is, docs/discovery.md).
The truth is read only to score (dcmdt.discovery_bench); the discovery never sees it.

Measured (docs/discovery.md, 2026-12-22, the default numerics of that day and the cases remade
by them): every null case answers none (best delta BIC -1.6, -3.4, -2.4), and every effect is
named, the weakest, occlusion x 1.15, with delta BIC 25.1 against its threshold 11.8 (theta
+0.10 for +0.15). With the former default (support 2.4, no hydrostatic subtraction; its twin
twice as noisy at this profile) that case sat at the edge of the twin's noise and was named in
one realisation of three; it is held to being named now. The calibration is held to its
tolerance and to a closed gap on the held-out dynamics: the chi2 of all observables at least
halves, and so does the TSS's excess over the noise floor (the TSS a perfect model scores:
twice the twin's run-to-run variance from the baseline and three replicates, plus the
scanner's noise; 0.071 cm^2/s^2 here, 0.40 with the former default) — or the TSS reaches the
floor.
"""
from __future__ import annotations

import pytest

from dcmdt.discovery_bench import score, truth_of

from .conftest import ROOT

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

# Every case is named (two magnitudes of each effect, three null seeds: no run beyond the
# shared ones, but a mirrored probe where a candidate's estimate has the other sign than its
# probe). Calibration runs are made for timing 0.5 s; the others are named only (`dcmdt
# discover --name-only`). `python benchmarks/discovery.py --profile test` calibrates all eight
# effect cases with the whole library (tilt 5 deg, occlusion x 0.75 and rheology n 0.3, also
# calibrated here until 2026-12-16, met their checks in every suite run until then: they, the
# rheology cases and five of the eight candidates left the suite to keep its time within CI's
# on a machine three times slower than usual: docs/discovery.md).
LIBRARY = ("timing_offset_s", "occlusion_scale", "tilt_deg", "mri_background_offset")
CASES = [c for c in sorted((ROOT / "data_synthetic" / "discovery_test").iterdir())
         if truth_of(c)["effect"] in LIBRARY + ("none",)]
CALIBRATED = ("timing_0.5",)


# The baseline's config is the workflow's fast_LOVIS_fill0.6 run's (test profile, 8 s, the
# config's seed, one rank): when tests/test_workflow.py (run before this module: conftest) left
# it complete, it is the baseline here, and the discovery reuses it as it reuses any complete
# run of its config (else it is simulated).
WORKFLOW_RUN = ROOT / "results/test/twin_runs/fast_LOVIS_fill0.6"


@pytest.fixture(scope="module")
def discovery_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("discovery")


@pytest.fixture(scope="module")
def scored(discovery_dir):
    import shutil
    out = discovery_dir
    if (WORKFLOW_RUN.parent / f"{WORKFLOW_RUN.name}.done").exists():
        shutil.copytree(WORKFLOW_RUN, out / "runs" / "fast_LOVIS_fill0.6" / "baseline")
    name_only = frozenset(c.name for c in CASES if c.name not in CALIBRATED)
    result = score(CASES, "test", out, out / "runs", log=lambda m: None, name_only=name_only,
                   library=LIBRARY)
    return {r["case"]: r for r in result["cases"]}




@pytest.mark.parametrize("case", [c.name for c in CASES])
def test_discovery_names_the_hidden_effect(scored, case):
    r = scored[case]
    assert r["named"] == r["true_effect"], r
    if r["true_effect"] == "none":
        assert r["warning"] is None and r["theta"] is None
        return
    assert r["theta"] * r["true_theta"] > 0, r          # the right direction
    assert r["calibrated"] == (case in CALIBRATED), r


@pytest.mark.parametrize("case", CALIBRATED)
def test_calibration_meets_its_tolerance_and_closes_the_gap(scored, case):
    """theta within dcmdt.discovery_bench.TOLERANCE, the TSS's excess over the noise floor
    halved (or the floor reached), the held-out chi2's excess over its noise level halved (the
    benchmark's `met`), and here the held-out chi2 itself halved as well (measured 2026-12-22:
    timing 0.5 s -> 0.525, chi2 707 -> 49, TSS 0.785 -> 0.027 against the floor 0.071)."""
    c = scored[case]["calibration_checks"]
    assert c["met"] and c["chi2_halved"], scored[case]
    # one effect in the data: the calibrated twin's residual names nothing further (the
    # whole library at test: none in all eight calibrated cases, docs/discovery.md)
    assert scored[case]["further_effect"] == "none", scored[case]
    # the twin before and after is the mean of runs at every pair seed (config
    # discovery.signature_seeds: 2), whatever the calibration's own seeds were
    assert scored[case]["verification_seeds"] == 2, scored[case]


def test_twin_observations_are_cached_exactly(scored, discovery_dir, tmp_path):
    """The data sets share one protocol: each shared run is observed once and read back
    from `observed/` bit for bit; a rerun of the run (another finish time) is observed anew."""
    import json
    import shutil

    import numpy as np

    from dcmdt import discovery
    base = discovery_dir / "runs" / "fast_LOVIS_fill0.6" / "baseline"
    files = sorted((base / "observed").iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz", files      # no partial file left
    ds = discovery.load_data_sets(CASES[0])[0]
    protocol = discovery.twin_protocol(ds, len(ds.dynamic_times_s))
    fresh_dir = tmp_path / "baseline"
    shutil.copytree(base, fresh_dir, ignore=shutil.ignore_patterns("observed"))
    fresh, cached = discovery.observe_twin(fresh_dir, protocol), discovery.observe_twin(base, protocol)
    for k in fresh.values:
        assert np.array_equal(fresh.values[k], cached.values[k], equal_nan=True), k
    for seg in fresh.velocity:
        assert np.array_equal(fresh.velocity[seg], cached.velocity[seg], equal_nan=True)
        assert np.array_equal(fresh.roi[seg], cached.roi[seg])
    meta = json.loads((fresh_dir / "run.json").read_text())
    key = discovery._observation_key(fresh_dir, protocol)
    meta["finished"] = "rerun"
    (fresh_dir / "run.json").write_text(json.dumps(meta))
    assert discovery._observation_key(fresh_dir, protocol) != key


def test_the_verdict_records_its_library(scored, discovery_dir):
    import json
    v = json.loads((discovery_dir / CASES[0].name / "verdict.json").read_text())
    assert v["library"] == list(LIBRARY)
    assert set(v["scores"]) <= set(LIBRARY)


def test_a_stated_model_at_the_calibrated_theta_scores_as_the_calibrated_twin(
        scored, discovery_dir, tmp_path):
    """`discover(reference=...)` (benchmarks/discovery.py --stated-truth) scores a stated model
    at the verification's seeds and the calibration's numerics: stated at the calibrated theta,
    it is the calibrated twin, run for run, so it reuses the verification's runs (no new run)
    and scores its held-out TSS and chi2, and its chi2 on the calibration dynamics, exactly;
    the verdict is otherwise the same."""
    from dcmdt import discovery
    case = next(c for c in CASES if c.name == CALIBRATED[0])
    first = scored[case.name]
    again = discovery.discover(case, "test", tmp_path / "again", runs=discovery_dir / "runs",
                               log=lambda m: None, library=LIBRARY,
                               reference={first["named"]: first["theta"]})
    stated = again["stated_model"]
    assert again["simulator_runs"]["run_this_call"] == 0, again["simulator_runs"]
    assert stated["effect"] == first["named"] and stated["runs"] == again["verification_seeds"]
    assert stated["tss_total"] == pytest.approx(again["tss_after_total"], abs=2e-6), stated
    assert stated["chi2_held_out"] == pytest.approx(again["chi2_after_held_out"], abs=0.01)
    assert stated["chi2_calibration_dynamics"] == pytest.approx(
        again["chi2_after_calibration_dynamics"], abs=0.01)
    assert (again["effect"], again["parameters"]["theta"]) == (first["named"], first["theta"])
