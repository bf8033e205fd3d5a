"""Discovery without the simulator: the selection rule, the calibration step, the candidate
library and bad data sets (issue 6). The statistics are checked on residuals built from known
signatures plus seeded Gaussian noise, so the right answer is known exactly."""
from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from dcmdt import discovery, observation
from dcmdt.config import load_config, resolve
from dcmdt.effects import effect_override

from .conftest import ROOT, run_cli

BOUNDS = (-10.0, 10.0)


def _signatures(rng, n=60):
    base = {name: rng.normal(size=n) for name in ("a", "b", "c")}
    base["a_twin"] = base["a"] + 0.05 * rng.normal(size=n)       # nearly collinear with a
    return base


def test_select_names_the_hidden_signature_and_its_size():
    rng = np.random.default_rng(1)
    sig = {k: v for k, v in _signatures(rng).items() if k != "a_twin"}
    r = 0.8 * sig["b"] + rng.normal(size=60)                      # unit noise, as standardised
    sel = discovery.select(r, sig, {k: BOUNDS for k in sig}, bic_threshold=10, confound_chi2=4)
    assert sel["effect"] == "b"
    # least squares on 60 points of unit noise: SE of theta = 1/|s| ~ 0.13
    assert sel["scores"]["b"]["theta_linear"] == pytest.approx(0.8, abs=0.3)
    assert sel["confounded_with"] == []


def test_select_answers_none_on_noise_in_every_seed():
    """Noise alone: the BIC threshold of 10 (a likelihood-ratio p of ~1e-3 per candidate) must
    never name an effect over 200 seeds with 3 candidates."""
    named = 0
    for seed in range(200):
        rng = np.random.default_rng(seed)
        sig = {k: v for k, v in _signatures(rng).items() if k != "a_twin"}
        sel = discovery.select(rng.normal(size=60), sig, {k: BOUNDS for k in sig}, 10, 4)
        named += sel["effect"] != "none"
    assert named == 0


def test_select_answers_none_on_overdispersed_noise():
    """Noise twice as wide as sigma says (an underestimated run-to-run spread: the null data
    sets' chi2 / n reached 2.4). Read as known-variance chi2, a fit gains 4 chi2_1 and crosses
    the threshold 10 + ln 60 with probability P(chi2_1 > 3.5) ~ 6 % per candidate (~17 % of
    seeds with three candidates). Scaled by the residual's own dispersion the gain is F(1, 59),
    beyond 14.1 with probability 4e-4 per candidate (0.24 of 200 seeds expected; 1 in 1000
    seeds measured): at most one seed may name an effect, and the dispersion reported is the
    variance, 4 (median of chi2_59 / 59 x 4 = 3.96; sampling error ~3 %)."""
    named = known_variance = 0
    phis = []
    for seed in range(200):
        rng = np.random.default_rng(seed)
        sig = {k: v for k, v in _signatures(rng).items() if k != "a_twin"}
        sel = discovery.select(2.0 * rng.normal(size=60), sig, {k: BOUNDS for k in sig}, 10, 4)
        named += sel["effect"] != "none"
        known_variance += any(sc["delta_chi2"] - np.log(60) >= 10 for sc in sel["scores"].values())
        phis.append(sel["dispersion"])
    assert named <= 1
    assert known_variance >= 20            # what the scaling prevents (~34 expected)
    assert np.median(phis) == pytest.approx(3.96, rel=0.06)


def test_a_second_effect_in_the_data_does_not_divide_the_first_ones_evidence():
    """Two effects in the residual at once (the workflow's synthetic DCM holds three), a
    quick-like selection: 45 observations, seven candidates. After the best single fit the
    other effect's share (chi2 ~20 here) counts as noise, and the dispersion taken from it
    (~1.45) divides the first effect's evidence: its median delta BIC falls to ~0.7 x what it
    reads without the second effect (measured 0.69 over 200 seeds). The dispersion of all
    resolved signatures fitted at once (chi2 / (n - p)) holds the noise alone: the median may
    fall by 15 % at most (measured 0.90: the cross terms of the two fits and the n - p
    degrees of freedom). On noise alone, also overdispersed x 2, nothing is named."""
    n, names = 45, list("abcdefg")
    bounds = {k: BOUNDS for k in names}
    with_b, without_b, best_fit_with_b = [], [], []
    named_on_noise = 0
    for seed in range(200):
        rng = np.random.default_rng(seed)
        sig = {k: rng.normal(size=n) for k in names}
        e = rng.normal(size=n)
        sel = discovery.select(0.745 * sig["a"] + 0.667 * sig["b"] + e, sig, bounds, 10, 4)
        with_b.append(sel["scores"]["a"]["delta_bic"])
        best_fit_with_b.append(sel["scores"]["a"]["delta_chi2"] / sel["dispersion_best_fit"]
                               - math.log(n))
        without_b.append(discovery.select(0.745 * sig["a"] + e, sig, bounds, 10, 4)
                         ["scores"]["a"]["delta_bic"])
        named_on_noise += sum(discovery.select(f * e, sig, bounds, 10, 4)["effect"] != "none"
                              for f in (1.0, 2.0))
    ratio = np.median(with_b) / np.median(without_b)
    assert 0.85 <= ratio <= 1.1
    assert np.median(best_fit_with_b) / np.median(without_b) < 0.75   # what it prevents
    assert named_on_noise == 0


def test_select_warns_when_two_candidates_cannot_be_told_apart():
    rng = np.random.default_rng(3)
    sig = _signatures(rng)
    r = 0.9 * sig["a"] + rng.normal(size=60)
    sel = discovery.select(r, sig, {k: BOUNDS for k in sig}, 10, 4)
    assert sel["effect"] in ("a", "a_twin")
    assert set(sel["confounded_with"]) == {"a", "a_twin"} - {sel["effect"]}
    assert sel["signature_cosine"]["a|a_twin"] > 0.99


def test_select_respects_the_bounds():
    rng = np.random.default_rng(4)
    sig = {"a": rng.normal(size=60)}
    sel = discovery.select(5.0 * sig["a"], sig, {"a": (0.0, 2.0)}, 10, 4)
    assert sel["scores"]["a"]["theta_linear"] == 2.0


def test_parabola_minimum_of_an_exact_parabola():
    f = lambda t: 3.0 * (t - 0.37) ** 2 + 5.0
    pts = [(0.0, f(0.0)), (0.25, f(0.25)), (0.5, f(0.5))]
    assert discovery._parabola_minimum(pts, (-1, 1)) == pytest.approx(0.37)
    # a maximum (negative curvature) gives no step
    assert discovery._parabola_minimum([(0, 0.0), (1, 1.0), (2, 0.0)], (-5, 5)) is None



def test_bracket_point_golden_section_of_the_wide_side():
    """The bracketing run goes 0.382 into the wider interval beside the best point, only when
    that interval exceeds 1.5 x the best theta, and never past the bounds. On a chi2 with its
    minimum at 0.5 sampled where the quick timing case's parabola went wrong (0, 0.329, 1.0),
    the point lands nearer the minimum than the best point run."""
    f = lambda t: 40.0 * abs(t - 0.5) ** 1.5 + 10.0          # not a parabola
    pts = [(0.0, f(0.0)), (0.329, f(0.329)), (1.0, f(1.0))]
    t3 = discovery._bracket_point(pts, (0.0, 3.0))
    assert t3 == pytest.approx(0.329 + 0.381966 * 0.671)
    assert abs(t3 - 0.5) < abs(0.329 - 0.5)
    # a tight bracket (occlusion: -0.25 between -0.282 and 0), a best point at an end, or one
    # point only: no run
    assert discovery._bracket_point([(-0.282, 5.0), (-0.25, 4.0), (0.0, 50.0)], (-1, 1)) is None
    assert discovery._bracket_point([(0.0, 9.0), (0.5, 5.0), (1.0, 1.0)], (0, 3)) is None
    assert discovery._bracket_point([(0.2, 1.0)], (0, 3)) is None
    # the left side wider; an infinite chi2 (an unstable point) is not a point; the bounds hold
    assert discovery._bracket_point([(-1.0, 9.0), (0.1, 1.0), (0.2, 5.0)], (-0.5, 1)) == \
        pytest.approx(max(0.1 - 0.381966 * 1.1, -0.5))
    assert discovery._bracket_point([(0.0, 9.0), (0.3, 1.0), (1.0, math.inf)], (0, 3)) is None

def test_every_candidate_is_a_valid_twin_extension():
    """Each candidate at its probe, its mirror and both bounds is a config the engine accepts
    and resolves (a timing offset below -motility.start_s is refused there: the library's
    lower bound follows it, so the default start 0 leaves the timing offset no mirror), and the
    rheology family passes through the Newtonian viscosity at the reference shear rate."""
    from dcmdt.config import merge_overrides, resolve
    cfg = load_config("test")
    for c in discovery.candidates(cfg):
        for theta in (c.probe, discovery._mirror_of(c), *c.bounds):
            over: dict = {}
            for item in c.effects(theta, 0.026, 27.0, 10):
                over = merge_overrides(over, effect_override(item))
            if c.name == "rheology" and theta == 0:
                continue                             # n = 1: the Newtonian baseline itself
            resolve(load_config("test", over))
    timing = next(c for c in discovery.candidates(cfg) if c.name == "timing_offset_s")
    assert timing.bounds[0] == 0.0 and discovery._mirror_of(timing) == 0.0
    late = next(c for c in discovery.candidates(load_config("test", {"motility": {"start_s": 2.0}}))
                if c.name == "timing_offset_s")
    assert late.bounds[0] == -2.0 and discovery._mirror_of(late) == -0.5
    rh = next(c for c in discovery.candidates(cfg) if c.name == "rheology")
    p = rh.parameters(0.13, 0.026, 27.0)
    assert p["rheology.n"] == pytest.approx(0.87)
    assert p["rheology.K"] * 27.0 ** (p["rheology.n"] - 1) == pytest.approx(0.026, rel=1e-4)
    # NaCMC's measured LOVIS power law (K 0.04, n 0.87) is this family at theta = 0.13
    assert p["rheology.K"] == pytest.approx(0.04, rel=0.01)


@pytest.mark.parametrize("damage, message", [
    ("no_manifest", "holds no data set"),
    ("missing_slice", "slice_seg"),
    ("bad_condition", "condition"),
])
def test_malformed_data_set_is_rejected_naming_the_fault(tmp_path, damage, message):
    src = ROOT / "data_synthetic" / "test" / "fast_LOVIS_fill0.6"
    ds = tmp_path / "set"
    shutil.copytree(src, ds / "fast_LOVIS_fill0.6")
    d = ds / "fast_LOVIS_fill0.6"
    if damage == "no_manifest":
        (d / "manifest.json").unlink()
    elif damage == "missing_slice":
        next(d.glob("slice_seg*.npz")).unlink()
    else:
        m = json.loads((d / "manifest.json").read_text())
        m["condition"]["fluid"] = "honey"
        (d / "manifest.json").write_text(json.dumps(m))
    proc = run_cli("discover", "--measured", str(ds), "--profile", "test",
                   "--out", str(tmp_path / "out"), check=False)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert not (tmp_path / "out" / "runs").exists()          # stopped before any simulation


@pytest.mark.parametrize("value, message", [
    ("timing_offset_s,viscosity", "'timing_offset_s,viscosity'"),
    ("tilt_deg,tilt_deg", "distinct candidate names"),
])
def test_an_unknown_candidate_is_rejected_before_any_simulation(tmp_path, value, message):
    ds = ROOT / "data_synthetic" / "test" / "fast_LOVIS_fill0.6"
    proc = run_cli("discover", "--measured", str(ds), "--profile", "test", "--candidates", value,
                   "--out", str(tmp_path / "out"), check=False)
    assert proc.returncode == 2
    assert "--candidates" in proc.stderr and message in proc.stderr, proc.stderr
    if "viscosity" in value:                                  # the allowed names are listed
        assert "membrane_stiffness_scale" in proc.stderr
    assert not (tmp_path / "out" / "runs").exists()


@pytest.mark.parametrize("reference, message", [
    ({"viscosity": 0.1}, "one candidate of rheology"),
    ({"tilt_deg": 5.0, "rheology": 0.5}, "one candidate of"),
    ({"timing_offset_s": 99.0}, r"timing_offset_s=99.0.*within the candidate's bounds"),
])
def test_a_stated_model_outside_the_library_is_rejected_before_any_simulation(
        tmp_path, reference, message):
    ds = ROOT / "data_synthetic" / "test" / "fast_LOVIS_fill0.6"
    with pytest.raises(discovery.ConfigError, match=message):
        discovery.discover(ds, "test", tmp_path / "out", reference=reference, log=lambda m: None)
    assert not (tmp_path / "out" / "runs").exists()


def test_a_library_subset_keeps_the_configs_candidates_in_order():
    cfg = load_config("test")
    names = [c.name for c in discovery.candidates(cfg, ("tilt_deg", "rheology"))]
    assert names == ["rheology", "tilt_deg"]
    full = {c.name: c for c in discovery.candidates(cfg)}
    assert all(c == full[c.name] for c in discovery.candidates(cfg, ("tilt_deg", "rheology")))


def test_an_unresolved_signature_is_never_named():
    """A signature no stronger than the run-to-run noise (SNR below the minimum) is reported,
    not named, even where it happens to fit the residual."""
    rng = np.random.default_rng(5)
    sig = {k: v for k, v in _signatures(rng).items() if k != "a_twin"}
    r = 0.8 * sig["b"] + rng.normal(size=60)
    sel = discovery.select(r, sig, {k: BOUNDS for k in sig}, 10, 4,
                           signature_snr={"a": 5.0, "b": 1.2, "c": 5.0}, snr_min=3.0)
    assert sel["effect"] == "none"
    assert sel["scores"]["b"]["resolved"] is False and sel["scores"]["b"]["delta_bic"] > 10


def _noise_runs(rng, count, scale, shape=(3, 2000)):
    return [discovery.Observed({k: scale * rng.normal(size=shape) for k in discovery.OBSERVABLES},
                               {}, {}, {k: np.zeros(shape) for k in discovery.OBSERVABLES})
            for _ in range(count)]


@pytest.mark.parametrize("replicates", [3, 7])
def test_sigma_is_that_of_the_difference_it_standardises(replicates):
    """Runs of a known run-to-run spread (Gaussian, sd 0.7): sigma of measurement minus one run
    estimates sqrt(2) x 0.7, of measurement minus the mean of R replicates sqrt(1 + 1/R) x 0.7.
    The standardised differences of further draws then follow Student's t with the estimate's
    degrees of freedom, nu = R x the 5-dynamic window: variance nu / (nu - 2) (1.15 at R = 3,
    1.06 at R = 7; 1.67 with one replicate, whose chi2 is inflated accordingly); checked on
    3 x 2000 points, sampling error ~2 %."""
    rng = np.random.default_rng(7)
    runs = _noise_runs(rng, 1 + replicates, 0.7)
    var = discovery._run_variance(runs)
    args = (runs[0], 0.0, 5)
    truth, single = _noise_runs(rng, 2, 0.7)
    mean_r = discovery._mean_of(_noise_runs(rng, replicates, 0.7))
    nu = 5 * replicates
    for factor, twin in ((2.0, single.values), (1.0 + 1.0 / replicates, mean_r)):
        sig = discovery._sigma(var, *args, runs_factor=factor)
        for k in discovery.OBSERVABLES:
            z = (truth.values[k] - twin[k]) / sig[k]
            assert np.var(z) == pytest.approx(nu / (nu - 2), abs=0.06), (k, factor)


def test_a_weak_effect_is_calibrated_against_the_sigma_of_a_mean():
    """A weak effect's calibration compares the measurement with the mean of k runs at the
    pair seeds: ConditionState.sigma_of_mean(k) must standardise that difference, whose
    variance is (1 + 1/k) x the run-to-run variance (0.75 x that of one run at k = 2), so the
    standardised differences follow Student's t as above (nu = 4 runs x the 5-dynamic
    window: variance 1.11); k = 1 is the one-run sigma itself, and the mean of one run is
    that run (a one-seed calibration is what it was before the seeds were added)."""
    rng = np.random.default_rng(11)
    runs = _noise_runs(rng, 4, 0.7)
    var = discovery._run_variance(runs)
    noise_args = (0.0, 5)
    sigma = discovery._sigma(var, runs[0], *noise_args)
    st = discovery.ConditionState(None, "c", None, None, None, runs[0], runs[1:], [1, 2], var,
                                  sigma, None, {}, noise_args)
    assert st.sigma_of_mean(1) is sigma
    assert discovery._mean_observed(runs[:1]) is runs[0]
    truth = _noise_runs(rng, 1, 0.7)[0]
    twin = discovery._mean_observed(_noise_runs(rng, 2, 0.7))
    sig2 = st.sigma_of_mean(2)
    for k in discovery.OBSERVABLES:
        assert np.median(sig2[k] ** 2 / sigma[k] ** 2) == pytest.approx(0.75, rel=1e-9)
        z = (truth.values[k] - twin.values[k]) / sig2[k]
        assert np.var(z) == pytest.approx(20 / 18, abs=0.06), k


def test_signature_seeds_beyond_the_replicates_are_refused_at_load():
    with pytest.raises(discovery.ConfigError, match="signature_seeds.*3.*at most.*replicates"):
        load_config("test", {"discovery": {"replicates": 2, "signature_seeds": 3}})


@pytest.mark.parametrize("candidate, message", [
    ({"probe": 5.0},
     r"timing_offset_s\.probe' has value 5\.0; allowed: within its bounds \[-3\.0, 3\.0\]"),
    ({"probe": 0.5, "bounds": [1.0, -1.0]},
     r"timing_offset_s\.bounds' has value \[1\.0, -1\.0\]; allowed: \[low, high\] with low < high"),
])
def test_a_probe_outside_its_bounds_is_refused_at_load(candidate, message):
    with pytest.raises(discovery.ConfigError, match=message):
        load_config("quick", {"discovery": {"candidates": {"timing_offset_s": candidate}}})


def test_calibration_checks_apply_each_criterion():
    """dcmdt.discovery_bench.calibration_checks on rows built by hand: a calibration is met
    only with theta within the tolerance, the TSS's excess over the floor halved (or the floor
    reached) and the held-out chi2's excess over its noise level (n x phi) halved (or that
    level reached); the TSS and chi2 themselves halved are reported beside them."""
    from dcmdt.discovery_bench import TOLERANCE, calibration_checks
    good = {"calibrated": True, "named": "tilt_deg", "true_effect": "tilt_deg", "true_theta": 5.0,
            "theta": 5.0 + 0.9 * TOLERANCE["tilt_deg"],
            "tss_before": 1.0, "tss_after": 0.54, "tss_noise_floor": 0.1,
            "chi2_before_held_out": 100.0, "chi2_after_held_out": 60.0,
            "n_held_out": 10, "dispersion": 2.0}                     # noise level 20
    c = calibration_checks(good)
    assert c["met"] and not c["tss_halved"]                 # excess 0.9 -> 0.44: halved
    assert c["chi2_noise_level"] == 20.0 and not c["chi2_halved"]   # excess 80 -> 40: halved
    assert calibration_checks({**good, "tss_after": 0.56})["met"] is False
    assert calibration_checks({**good, "tss_after": 0.09, "tss_before": 0.095})["met"]  # floor
    assert calibration_checks({**good, "chi2_after_held_out": 60.1})["met"] is False
    assert calibration_checks({**good, "chi2_before_held_out": 30.0,              # at its level
                               "chi2_after_held_out": 19.0})["met"]
    assert calibration_checks({**good, "chi2_after_held_out": 50.0})["chi2_halved"]
    assert calibration_checks({**good, "dispersion": None})["met"] is False   # no level known
    assert calibration_checks({**good, "theta": 5.0 + 1.1 * TOLERANCE["tilt_deg"]})["met"] is False
    assert calibration_checks({**good, "tss_after": 0.5})["tss_halved"]
    assert calibration_checks({**good, "calibrated": False}) is None
    wrong = calibration_checks({**good, "named": "rheology", "theta": 5.0})  # the truth's value
    assert not wrong["right_effect"] and not wrong["met"]


def test_a_dry_slice_is_observed_as_no_fluid():
    """A slice a tilt drains (empty ROI in every dynamic) is observed as what it is: wetted
    area 0, no velocity or wall shear to compare (NaN, left out of the chi2 as nan_to_num
    leaves them); the wet slice's observables are unchanged by its neighbour's dryness."""
    rng = np.random.default_rng(5)
    shape = (4, 6, 6)
    roi_wet = np.zeros(shape, dtype=bool)
    roi_wet[:, 2:5, 1:5] = True
    v = np.where(roi_wet, rng.normal(size=shape), np.nan)
    dry = np.zeros(shape, dtype=bool)
    times = np.arange(4) * 2.0 + 1.0
    both = discovery._observables({2: v, 10: np.full(shape, np.nan)}, {2: roi_wet, 10: dry},
                                  4e-3, times)
    alone = discovery._observables({2: v}, {2: roi_wet}, 4e-3, times)
    assert np.all(both["wetted_area_cm2"][1] == 0.0)
    assert np.all(np.isnan(both["mean_velocity_cm_s"][1]))
    assert np.all(np.isnan(both["bottom_wall_shear_rate_s"][1]))
    for k in discovery.OBSERVABLES:
        np.testing.assert_array_equal(both[k][0], alone[k][0])
    assert both["wetted_area_cm2"][0, 0] == pytest.approx(12 * 0.4 ** 2)


def test_the_twin_is_seen_through_the_scanner_in_expectation():
    """A slice of fluid at rest (a 24 x 40-voxel pool on its bottom wall, u = 0): through the
    scanner's documented noise (0.0064 cm/s per voxel, mean 0.000432) the ROI-mean velocity's
    expectation is the noise mean and its variance std^2 / N (N = 960 voxels: the analytic
    answer, within the 32 realisations' sampling error, +-25 % at 1 sd: 60 % allowed); the
    wetted area is unchanged (noise does not move the ROI); the bottom-wall shear rate, 0
    without noise, is biased upward (the noise's gradient at the wall does not average out of
    the shear the metrics take), by more than its own sd: the bias a noise-free twin left in
    every null's residual at the quick profile (docs/discovery.md)."""
    shape = (6, 60, 60)
    roi = np.zeros(shape, dtype=bool)
    roi[:, 30:54, 10:50] = True
    vel = np.where(roi, 0.0, np.nan)
    pr = observation.Protocol(segments=(10,), voxel_m=1.1e-3, matrix=60, dynamics=6,
                              dynamic_s=2.0, noise=False)
    clean = discovery._observables({10: vel}, {10: roi}, pr.voxel_m, pr.dynamic_times_s())
    mean, var = discovery._through_scanner({10: vel}, {10: roi}, pr)
    std, n = observation.Protocol.noise_std_cm_s, roi[0].sum()
    v = "mean_velocity_cm_s"
    assert np.allclose(mean[v], observation.Protocol.noise_mean_cm_s, atol=3 * std / np.sqrt(n * 32))
    assert np.allclose(var[v], std ** 2 / n, rtol=0.6)
    assert np.allclose(mean["wetted_area_cm2"], clean["wetted_area_cm2"], rtol=1e-12, atol=0)
    assert np.all(var["wetted_area_cm2"] < 1e-20)
    shear = "bottom_wall_shear_rate_s"
    assert np.allclose(clean[shear], 0.0)
    assert np.all(mean[shear] > np.sqrt(var[shear]))


def test_a_dry_slice_is_flagged_by_its_wetted_area(monkeypatch):
    """The disagreement map of a measured slice that ran dry against a wet twin: the wetted
    area is flagged (the twin has fluid where the scanner saw none), the velocities have
    nothing to compare (n 0, no residual) and nothing warns of an empty mean."""
    import warnings
    shape = (4, 6, 6)
    roi = np.zeros(shape, dtype=bool)
    roi[:, 2:5, 1:5] = True
    v = np.where(roi, 1.0, np.nan)
    dry_v, dry = np.full(shape, np.nan), np.zeros(shape, dtype=bool)
    times = np.arange(4) * 2.0 + 1.0
    meas = discovery.Observed(discovery._observables({10: dry_v}, {10: dry}, 4e-3, times),
                              {10: dry_v}, {10: dry})
    base = discovery.Observed(discovery._observables({10: v}, {10: roi}, 4e-3, times),
                              {10: v}, {10: roi})
    sigma = {k: np.full((1, 4), 0.1) for k in discovery.OBSERVABLES}
    monkeypatch.setattr(discovery, "_phase_of", lambda schedule, seg, t: "during")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rows = discovery.disagreement(meas, base, sigma, [10], times, None, "c")
    by = {(r["observable"], r["region"]): r for r in rows}
    area = by[("wetted_area_cm2", "slice")]
    assert area["flagged"] and area["n"] == 4
    assert area["mean_residual"] == pytest.approx(-12 * 0.4 ** 2)
    for key, r in by.items():
        if key[0] != "wetted_area_cm2":
            assert r["n"] == 0 and r["mean_residual"] is None and not r["flagged"], key


def _verdict(data, effect, theta=None):
    """A verdict with the fields the summary reads (the discovery itself is not run here: the
    scoring of finished verdicts against truth files is what is tested)."""
    return {"data": str(data), "effect": effect,
            "parameters": {"theta": theta} if effect != "none" else {}, "warning": None,
            "calibrated": False, "tss_before_total": 1.0, "tss_after_total": 1.0,
            "tss_noise_floor_total": 0.4, "simulator_runs": {"total": 14, "run_this_call": 0},
            "wall_seconds": 1.0}


def test_the_discover_summary_scores_verdicts_against_the_truth_beside_each_data_set(tmp_path):
    """`snakemake discover`'s summary: each verdict scored against the truth file of its data
    set (the case's, or for the workflow's synthetic DCM the profile's, whose truth holds three
    effects: naming any of them is right); a data set without a truth file is listed, not
    scored. Known answers: the committed truths (timing 0.5 s; none; occlusion x 0.75; the
    workflow's power law + irregularity + timing offset)."""
    from dcmdt.discovery_bench import summary, truth_of, write_table_page
    ds = ROOT / "data_synthetic"
    workflow_set = ds / "test" / "slow_LOVIS_fill0.6"
    assert truth_of(workflow_set) == {
        "effect": "rheology+segment_irregularity+timing_offset_s",
        "effects": ["rheology", "segment_irregularity", "timing_offset_s"], "theta": None}
    assert truth_of(ds / "discovery_test" / "occlusion_0.75")["theta"] == pytest.approx(-0.25)
    scanner = tmp_path / "scanner_data"
    scanner.mkdir()
    sets = [(workflow_set, "timing_offset_s", 0.5),
            (ds / "discovery_test" / "null_a" / "fast_LOVIS_fill0.6", "none", None),
            (ds / "discovery_test" / "occlusion_0.75" / "fast_LOVIS_fill0.6", "rheology", 0.7),
            (ds / "discovery_test" / "timing_0.5" / "fast_LOVIS_fill0.6", "timing_offset_s", 0.5),
            (scanner, "tilt_deg", 3.0)]
    paths = []
    for i, (data, effect, theta) in enumerate(sets):
        paths.append(tmp_path / f"v{i}.json")
        paths[-1].write_text(json.dumps(_verdict(data, effect, theta)))
    result = summary(paths)
    assert len(result["verdicts"]) == 5
    scored = result["scored"]
    assert [r["case"] for r in scored["cases"]] == [
        "test/slow_LOVIS_fill0.6", "discovery_test/null_a/fast_LOVIS_fill0.6",
        "discovery_test/occlusion_0.75/fast_LOVIS_fill0.6",
        "discovery_test/timing_0.5/fast_LOVIS_fill0.6"]
    assert [r["right"] for r in scored["cases"]] == [True, True, False, True]
    assert (scored["correct"], scored["total"], scored["false_discovery_rate"]) == (3, 4, 0.0)
    assert scored["confusion"]["occlusion_scale"]["rheology"] == 1
    assert scored["confusion"]["timing_offset_s"]["timing_offset_s"] == 1
    page = tmp_path / "summary.html"
    write_table_page(page, scored, "t", links={"test/slow_LOVIS_fill0.6": "x/discovery.html"})
    text = page.read_text()
    assert "3 of 4 named correctly" in text and "href='x/discovery.html'" in text


def _fake_ensure_run(log_dir):
    """Stands in for dcmdt.runner.ensure_run in the run-lock test: what is tested is which
    process makes a run and when, and a LAMMPS run per name would cost minutes. It keeps the
    real one's contract: a complete run.json is reused, anything else is made (here: 0.4 s of
    sleep, then run.json complete), and it says whether it made the run."""
    import os
    import time

    def fake(p, cfg, out, ranks=1, quiet=False):
        run_json = out / "run.json"
        if run_json.exists() and json.loads(run_json.read_text())["status"] == "complete":
            return json.loads(run_json.read_text()), False
        t0 = time.time()
        out.mkdir(parents=True, exist_ok=True)
        run_json.write_text(json.dumps({"status": "running"}))
        time.sleep(0.4)
        run_json.write_text(json.dumps({"status": "complete"}))
        (log_dir / f"{out.name}.{os.getpid()}").write_text(f"{t0} {time.time()}")
        return {"status": "complete"}, True
    return fake


def _discover_side_by_side(runs_dir, log_dir, names, queue):
    from dcmdt import runner
    runner.ensure_run = _fake_ensure_run(log_dir)
    sim = discovery.Simulator("test", {"speed": "fast", "fluid": "LOVIS", "fill": 0.6}, 1.0,
                              runs_dir, jobs=1)
    dirs = sim.run({n: ([], 13) for n in names})
    queue.put((sorted(sim.runs), sorted(str(d) for d in dirs.values())))


def test_discoveries_side_by_side_make_each_shared_run_once(tmp_path):
    """Two processes (the workflow's `discover` jobs) wanting the same runs of one directory:
    each run is made by one of them, never by both at once, and both get every run (the other
    waits on the run lock and reuses it). Without the lock both would make all three."""
    import multiprocessing
    ctx = multiprocessing.get_context("fork")
    runs, logs = tmp_path / "runs", tmp_path / "made"
    logs.mkdir()
    names = ["baseline", "replicate", "probe_tilt_deg_+5"]
    queue = ctx.Queue()
    procs = [ctx.Process(target=_discover_side_by_side, args=(runs, logs, names, queue))
             for _ in range(2)]
    for p in procs:
        p.start()
    results = [queue.get(timeout=60) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    made = sorted(f.name.split(".")[0] for f in logs.iterdir())
    assert made == sorted(names)                        # each run made exactly once
    assert sorted(sum((r[0] for r in results), [])) == sorted(names)
    assert results[0][1] == results[1][1] == sorted(str(runs / n) for n in names)


def test_the_calibrations_stiffer_numerics_double_c0_and_halve_the_step(tmp_path):
    """The config of a calibration run at the stiffened numerics (discovery.STIFFEN_C0): the
    numerics set's c0 doubled, the acoustic time step (cfl h / c0) halved, everything else
    the twin's; the runs' names differ, so no run of the twin's numerics is taken for one."""
    sim = discovery.Simulator("test", {"speed": "fast", "fluid": "LOVIS", "fill": 0.6}, 1.0,
                              tmp_path)
    twin = resolve(sim.config(["tilt_deg=8"], 13))
    stiff = resolve(sim.config(["tilt_deg=8"], 13,
                               {"c0_m_s": discovery.STIFFEN_C0 * sim.c0_m_s}))
    assert stiff.numerics.c0_m_s == 2.0 * twin.numerics.c0_m_s == 2.0 * sim.c0_m_s
    assert abs(stiff.numerics.dt_s / twin.numerics.dt_s - 0.5) < 0.02
    assert stiff.effects == twin.effects and stiff.fluid == twin.fluid


def test_a_weak_effect_the_refined_signature_names_is_in_contention_unrefined():
    """Weak signatures are refined only in contention (evidence, delta BIC > 0, with one seed):
    that must not lose a true effect that the refined signature (two seeds) would name. On a
    Gaussian model of the quick profile's selection (45 observations; three candidates whose
    one-seed signal-to-noise is ~1.7, refined ~2.4, the signal-to-noise of the quick
    discovery's weak signatures; the residual theta x the first one's signal + unit noise,
    theta uniform over [0, 1.5]), every case that the refined signatures name shows evidence
    with the one-seed ones (measured: 0 of 150 named lost in these 1,000 draws)."""
    rng = np.random.default_rng(1)
    n, names, lost, named = 45, ("a", "b", "c"), 0, 0
    bounds = {c: (-5.0, 5.0) for c in names}
    deatt = lambda snr: {c: v / (v - 1.0) for c, v in snr.items() if v > 1.0}
    for _ in range(1000):
        signal = {c: rng.normal(size=n) * math.sqrt(0.7) for c in names}
        n1, n2 = ({c: rng.normal(size=n) for c in names} for _ in range(2))
        r = rng.uniform(0.0, 1.5) * signal["a"] + rng.normal(size=n)
        one = {c: signal[c] + n1[c] for c in names}
        two = {c: signal[c] + (n1[c] + n2[c]) / 2 for c in names}
        snr1 = {c: float(one[c] @ one[c]) / n for c in names}
        snr2 = {c: 2 * float(two[c] @ two[c]) / n for c in names}
        refined = discovery.select(r, two, bounds, 10.0, 2.0, snr2, 1.5, deatt(snr2))
        first = discovery.select(r, one, bounds, 10.0, 2.0, snr1, 1.5, deatt(snr1))
        if refined["effect"] != "none":
            named += 1
            lost += refined["effect"] not in discovery.weak_in_contention(first, set(names), set())
    assert named > 100          # the model reaches the threshold often enough to test this
    assert lost <= named // 100


def test_only_weak_signatures_with_evidence_are_refined():
    sel = {"ranking": ["a", "b", "c", "d"],
           "scores": {"a": {"delta_bic": 30.0}, "b": {"delta_bic": 0.5},
                      "c": {"delta_bic": -2.0}, "d": {"delta_bic": 4.0}}}
    # a is strong (not weak), c has no evidence, d is refined already
    assert discovery.weak_in_contention(sel, {"b", "c", "d"}, {"d"}) == ["b"]


def test_every_candidate_that_could_be_named_from_the_other_side_is_mirrored():
    """The scores of the whole library's occlusion x 0.75 case at the test profile (2026-12-22,
    segment irregularity mirrored already): occlusion, third but past its own threshold with a
    theta of the other sign than its +0.25 probe, is mirrored; the timing offset (theta on its
    probe's side), the power law (no mirror: its bounds stop at 0) and a third candidate with
    evidence below its threshold (a null data set's also-ran) are not; one of the two best
    with any evidence is."""
    cands = {c.name: c for c in discovery.candidates(load_config("test"))}
    sc = lambda theta, dbic, thr=10.0: {"theta_least_squares": theta, "delta_bic": dbic,
                                        "bic_threshold": thr, "resolved": True}
    sel = {"ranking": ["segment_irregularity", "timing_offset_s", "occlusion_scale", "rheology",
                       "fill_error", "mri_background_offset"],
           "scores": {"segment_irregularity": sc(-0.17, 112.4), "timing_offset_s": sc(0.28, 66.9),
                      "occlusion_scale": sc(-0.12, 30.8, 11.8), "rheology": sc(0.2, 10.6, 11.5),
                      "fill_error": sc(-0.015, -1.6), "mri_background_offset": sc(-0.003, -4.0)}}
    assert discovery.to_mirror(sel, cands, {"segment_irregularity"}) == ["occlusion_scale"]
    weak = dict(sel, scores=dict(sel["scores"], occlusion_scale=sc(-0.12, 5.0, 11.8)))
    assert discovery.to_mirror(weak, cands, {"segment_irregularity"}) == []
    second = dict(weak, ranking=["segment_irregularity", "occlusion_scale", "timing_offset_s"])
    assert discovery.to_mirror(second, cands, {"segment_irregularity"}) == ["occlusion_scale"]


def test_every_discovery_run_is_made_on_one_rank_and_other_ranks_are_refused(tmp_path,
                                                                            monkeypatch):
    """A lone run (a calibration point) is made on one MPI rank even with two cores free, as a
    batch's runs are: another rank count is another realisation, and a verdict would depend on
    the cores. A run directory made on two ranks is refused by name, complete or not. The
    simulator is replaced by a recorder (what is tested is the ranks it is asked for; a LAMMPS
    run per name would cost minutes)."""
    from dcmdt import runner
    from dcmdt.config import ConfigError
    asked = []

    def record(p, cfg, out, ranks=1, quiet=False):
        asked.append((out.name, ranks))
        out.mkdir(parents=True, exist_ok=True)
        (out / "run.json").write_text(json.dumps({"status": "complete", "ranks": ranks}))
        return {"status": "complete"}, True
    monkeypatch.setattr(runner, "ensure_run", record)
    sim = discovery.Simulator("test", {"speed": "fast", "fluid": "LOVIS", "fill": 0.6}, 1.0,
                              tmp_path, jobs=2)
    sim.run({"calibrate_tilt_deg_+4.00000": (["tilt_deg=4"], 13)})
    sim.run({"baseline": ([], 13), "replicate": ([], 14)})
    assert sorted(asked) == [("baseline", 1), ("calibrate_tilt_deg_+4.00000", 1),
                             ("replicate", 1)]
    for status in ("complete", "interrupted"):
        old = tmp_path / f"probe_{status}"
        old.mkdir()
        (old / "run.json").write_text(json.dumps({"status": status, "ranks": 2}))
        with pytest.raises(ConfigError, match=f"probe_{status}.*made on 2 MPI ranks.*remove"):
            sim.run({old.name: (["tilt_deg=5"], 13)})


def test_the_calibrated_twins_residual_names_a_further_effect_only_where_one_is():
    """`_further_effect` on a Gaussian model of one condition (3 slices x 16 dynamics, the
    8 even ones for calibration: 72 observations): the data hold effect a (calibrated: the
    twin after it carries it) and maybe b; the selection again on what the calibrated twin
    leaves names b where b is there (its chi2 ~58 against the threshold 10 + ln 72) and
    nothing where it is not, over 20 seeds each. The sigma of measurement minus the
    calibrated twin (here 2 x that of the selection's residual) is what the residual and the
    signatures are standardised by: a signature measured against sigma_r must be rescaled,
    or b's theta reads half its size (0.9 instead of 1.8: 3.8 SE)."""
    from types import SimpleNamespace
    shape, cal = (3, 16), _split_cal()
    n = int(cal.sum()) * 3 * len(discovery.OBSERVABLES)
    names = ("a", "b", "c")
    found = {True: 0, False: 0}
    for with_b in (True, False):
        for seed in range(20):
            rng = np.random.default_rng(seed)
            sig_r = {k: np.full(shape, 1.0) for k in discovery.OBSERVABLES}
            sig_k = {k: np.full(shape, 2.0) for k in discovery.OBSERVABLES}
            # signature fields per unit theta (physical units), and their vectors standardised
            # by sigma_r on the calibration dynamics, as discover() holds them
            field = {c: {k: rng.normal(size=shape) for k in discovery.OBSERVABLES} for c in names}
            vec = {c: discovery._stack({k: field[c][k] / sig_r[k] for k in field[c]}, cal)
                   for c in names}
            twin = {k: rng.normal(size=shape) for k in discovery.OBSERVABLES}
            theta_b = 0.9 * 2.0 if with_b else 0.0
            meas = {k: twin[k] + 2.0 * field["a"][k] + theta_b * field["b"][k]
                    + 2.0 * rng.normal(size=shape) for k in discovery.OBSERVABLES}
            after = {k: twin[k] + 2.0 * field["a"][k] for k in discovery.OBSERVABLES}
            st = SimpleNamespace(name="c1", meas=SimpleNamespace(values=meas), sigma_r=sig_r)
            out = discovery._further_effect(
                "a", vec, {"c1": SimpleNamespace(values=after)}, {"c1": sig_k}, [st],
                lambda s: cal, select_args=({c: BOUNDS for c in names}, 10.0, 4.0))
            assert out["n_observations"] == n
            found[with_b] += out["effect"] == "b"
            assert out["effect"] in ("b", "none")
            if with_b:
                # theta in the units of the signature field, within 3 SE (2 / sqrt(72) = 0.24)
                assert abs(out["scores"]["b"]["theta_linear"] - theta_b) < 3 * 2.0 / math.sqrt(n)
    assert found[True] == 20 and found[False] == 0


def _split_cal() -> np.ndarray:
    return discovery._split(16)[0]


def test_a_stated_model_at_the_calibrated_point_is_scored_from_its_runs_without_a_run():
    """`_stated_model` at the calibration's best point -- theta equal to the 5 decimals of the
    runs' names -- is the calibrated twin: it is scored from the calibration's own runs,
    whichever name they were made under (the signature run's, where the best point is the
    probe), and runs_at is not called; its held-out TSS is that twin's, computed here by hand
    (the slice-mean velocity's squared differences on the held-out dynamics), and so is its chi2
    on the calibration dynamics (every observable's, sigma 1). At another theta it asks
    runs_at for runs. runs_at is a stand-in that records its calls: what is tested is
    which runs the scoring takes, not the simulator."""
    from types import SimpleNamespace
    rng = np.random.default_rng(3)
    shape, held = (3, 16), ~_split_cal()
    obs = lambda: discovery.Observed({k: rng.normal(size=shape) for k in discovery.OBSERVABLES},
                                     {}, {}, {k: np.zeros(shape) for k in discovery.OBSERVABLES})
    meas, twin, other = obs(), obs(), obs()
    st = SimpleNamespace(name="c1", meas=meas, ds=SimpleNamespace(slices={2: 0, 6: 0, 10: 0}),
                         sim=SimpleNamespace(eta_newtonian=0.026))
    sigma = {k: np.ones(shape) for k in discovery.OBSERVABLES}
    calls = []

    def runs_at(c, th, numerics):
        calls.append(th)
        return {"c1": [other]}
    c = next(c for c in discovery.candidates(load_config("test")) if c.name == "occlusion_scale")
    calibrated = (c.name, 0.2500004, {"c1": twin}, 2)
    args = ([st], lambda s: ~held, lambda s: held, {"c1": sigma}, 5.0)
    at = discovery._stated_model(c, 0.25, runs_at, {}, *args, calibrated)
    v = "mean_velocity_cm_s"
    tss = float(((twin.values[v] - meas.values[v])[:, held] ** 2).sum())
    assert calls == [] and at["runs"] == 2
    assert at["tss_total"] == pytest.approx(tss, abs=1e-6)
    chi2_cal = sum(float(((twin.values[k] - meas.values[k])[:, ~held] ** 2).sum())
                   for k in discovery.OBSERVABLES)
    assert at["chi2_calibration_dynamics"] == pytest.approx(chi2_cal, abs=1e-3)
    off = discovery._stated_model(c, 0.3, runs_at, {}, *args, calibrated)
    assert calls == [0.3] and off["runs"] == 1
    assert off["tss_total"] == pytest.approx(
        float(((other.values[v] - meas.values[v])[:, held] ** 2).sum()), abs=1e-6)


def test_the_stated_models_note_says_which_point_the_calibration_dynamics_prefer():
    """The report's note on a stated model (the benchmark's truth) sets its chi2 on the
    calibration dynamics beside the calibrated twin's and says which the calibration's data
    prefer, by the smaller chi2 (measured 2026-12-25, quick occlusion x 1.15: the calibrated
    +0.129 27.2, the truth +0.15 29.5); without the figures it says nothing of it."""
    from dcmdt.discovery_report import _stated_note
    stated = {"effect": "occlusion_scale", "theta": 0.15, "tss_total": 0.0059,
              "chi2_held_out": 24.5, "chi2_calibration_dynamics": 29.5}
    assert "prefer the calibrated point" in _stated_note(stated, 27.2)
    assert "missed their minimum" in _stated_note(stated, 31.0)
    assert "calibration dynamics" not in _stated_note(stated, None)
    old = {k: v for k, v in stated.items() if k != "chi2_calibration_dynamics"}
    assert "calibration dynamics" not in _stated_note(old, 27.2)
