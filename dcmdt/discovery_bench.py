"""Discovery over a set of synthetic data sets with known truth: the confusion table (true
effect x named effect), parameter errors, TSS reductions, false discoveries (issue 6).

Used by `benchmarks/discovery.py` and the discovery tests. The truth is read here, from each
case's truth.json, only to score the verdicts; `dcmdt.discovery.discover` never sees it.
"""
from __future__ import annotations

import json
from pathlib import Path

from . import discovery

# truth effect (public --effect name) -> discovery candidate
TRUTH_TO_CANDIDATE = {"rheology": "rheology", "timing_offset_s": "timing_offset_s",
                      "occlusion_scale": "occlusion_scale", "tilt_deg": "tilt_deg",
                      "segment_irregularity": "segment_irregularity",
                      "membrane_stiffness_scale": "membrane_stiffness_scale",
                      "fill_error": "fill_error", "mri_background_offset": "mri_background_offset"}


def truth_of(case_dir: Path, gamma_ref: float = 27.0) -> dict:
    """The hidden effect of a case and its parameter theta in the candidate's terms."""
    t = json.loads((Path(case_dir) / "truth.json").read_text())
    items = dict(e.split("=", 1) for e in t["effects"])
    if not items:
        return {"effect": "none", "theta": 0.0}
    if "rheology" in items:
        return {"effect": "rheology", "theta": 1.0 - float(items.get("rheology.n", "nan"))}
    (name, value), = items.items()
    theta = float(value)
    if name in ("occlusion_scale", "membrane_stiffness_scale"):
        theta -= 1.0
    return {"effect": TRUTH_TO_CANDIDATE[name], "theta": theta}


# A calibration is met when its theta lies within this of the truth (theta: rheology 1 - n;
# occlusion scale - 1; timing s; tilt degrees: a quarter to a half of the smaller magnitude
# tested) and the gap closed on the held-out dynamics (calibration_checks).
TOLERANCE = {"rheology": 0.12, "timing_offset_s": 0.25, "occlusion_scale": 0.06, "tilt_deg": 2.5}
# the checks a met calibration passes (calibration_checks also reports "tss_halved" and
# "chi2_halved")
MET_CRITERIA = ("right_effect", "theta_within_tolerance", "tss_excess_halved",
                "chi2_excess_halved")


def _excess_halved(before: float | None, after: float | None, level: float | None) -> bool:
    """The part of a misfit above its noise level at least halved, or the level reached."""
    if before is None or after is None or level is None:
        return False
    return after - level <= 0.5 * (before - level) or after <= level


def calibration_checks(row: dict) -> dict | None:
    """The checks of one calibrated case (None where nothing was calibrated): the effect named
    right; theta within TOLERANCE; the TSS's excess over the noise floor at least halved or the
    floor reached (the TSS a perfect model scores is the floor: at the test profile every
    occlusion, rheology and null case lies at it); the held-out chi2 of all observables in the
    same way: its excess over its own noise level, the chi2 a right model scores, n_held_out x
    the dispersion phi the selection measured after its best fit (chi2 / (n - 1) on the
    calibration dynamics, at least 1), at least halved or that level reached; and, reported
    beside them, the TSS and the chi2 themselves at least halved (the issue's literal
    criterion, which the noise makes unreachable where the gap lies inside the twin's own
    noise: the quick rheology n 0.3 case's chi2 before, 70, lies within the null cases'
    57-103). `met`: all of MET_CRITERIA."""
    if not row["calibrated"] or row["theta"] is None or row["true_effect"] not in TOLERANCE:
        return None
    floor, before, after = row["tss_noise_floor"], row["tss_before"], row["tss_after"]
    c_before, c_after = row["chi2_before_held_out"], row["chi2_after_held_out"]
    level = (row["n_held_out"] * row["dispersion"]
             if row.get("n_held_out") is not None and row.get("dispersion") is not None else None)
    right = row["named"] == row["true_effect"]
    checks = {
        "right_effect": right,
        "theta_within_tolerance":
            right and abs(row["theta"] - row["true_theta"]) <= TOLERANCE[row["true_effect"]],
        "tss_excess_halved": _excess_halved(before, after, floor),
        "chi2_excess_halved": _excess_halved(c_before, c_after, level),
        "chi2_noise_level": round(level, 3) if level is not None else None,
        "tss_halved": before > 0 and after <= 0.5 * before,
        "chi2_halved": c_after is not None and c_after <= 0.5 * c_before,
    }
    checks["met"] = all(checks[k] for k in MET_CRITERIA)
    return checks


def _excess_reduction(before: float, after: float, floor: float | None) -> float | None:
    """How much of the TSS above the noise floor (the part a model can close) was closed."""
    if floor is None or before <= floor:
        return None
    return round(min(1.0, 1 - (after - floor) / (before - floor)), 4)     # 1: at the floor


def score(cases: list[Path], profile: str, out: Path, runs: Path, log=print,
          jobs: int = 2, name_only: frozenset[str] = frozenset(),
          library: tuple[str, ...] | None = None) -> dict:
    """Discover every case (sharing `runs`), score against the truth. The first case makes the
    shared runs (two at a time); the others then run side by side, one simulation each. Cases
    named in `name_only` are named without calibration runs (`dcmdt discover --name-only`);
    `library` restricts the candidates (`dcmdt discover --candidates`)."""
    from concurrent.futures import ThreadPoolExecutor

    def verdict(case: Path, j: int) -> dict:
        try:
            return discovery.discover(case, profile, Path(out) / case.name, runs=runs, log=log,
                                      jobs=j, calibrate=case.name not in name_only,
                                      library=library)
        except Exception as exc:        # one failed case is a result, not the end of the table
            return {"effect": "error", "error": f"{type(exc).__name__}: {exc}", "parameters": {},
                    "warning": None, "tss_before_total": 0.0, "tss_after_total": 0.0,
                    "tss_noise_floor_total": None, "calibrated": False,
                    "simulator_runs": {"total": None, "run_this_call": None},
                    "wall_seconds": None}
    verdicts = {cases[0]: verdict(cases[0], jobs)} if cases else {}
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        verdicts.update(zip(cases[1:], pool.map(lambda c: verdict(c, 1), cases[1:])))
    rows = []
    for case in cases:
        truth = truth_of(case)
        v = verdicts[case]
        theta = v["parameters"].get("theta") if v["effect"] != "none" else None
        before, after = v["tss_before_total"], v["tss_after_total"]
        rows.append({"case": case.name, "true_effect": truth["effect"],
                     "true_theta": truth["theta"], "named": v["effect"], "theta": theta,
                     "warning": v["warning"], "error": v.get("error"),
                     "calibrated": v["calibrated"],
                     "tss_before": before, "tss_after": after,
                     "tss_reduction": round(1 - after / before, 4) if before > 0 else None,
                     "tss_noise_floor": v["tss_noise_floor_total"],
                     "tss_excess_reduction": _excess_reduction(before, after,
                                                               v["tss_noise_floor_total"]),
                     "chi2_before_held_out": v.get("chi2_before_held_out"),
                     "chi2_after_held_out": v.get("chi2_after_held_out"),
                     "n_held_out": v.get("n_held_out"),
                     "dispersion": v.get("dispersion_calibration"),
                     "simulator_runs": v["simulator_runs"]["total"],
                     "run_this_call": v["simulator_runs"]["run_this_call"],
                     "wall_seconds": v["wall_seconds"]})
        rows[-1]["calibration_checks"] = calibration_checks(rows[-1])
    labels = sorted({r["true_effect"] for r in rows} | {r["named"] for r in rows})
    confusion = {t: {n: sum(1 for r in rows if r["true_effect"] == t and r["named"] == n)
                     for n in labels} for t in labels}
    nulls = [r for r in rows if r["true_effect"] == "none"]
    checked = [r["calibration_checks"] for r in rows if r["calibration_checks"] is not None]
    return {"cases": rows, "confusion": confusion,
            "false_discovery_rate": (sum(r["named"] != "none" for r in nulls) / len(nulls)
                                     if nulls else None),
            "null_cases": len(nulls),
            "calibrations": {"checked": len(checked),
                             "met": sum(c["met"] for c in checked),
                             "tss_halved": sum(c["tss_halved"] for c in checked)},
            "correct": sum(r["named"] == r["true_effect"] for r in rows), "total": len(rows)}
