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


def truth_file(data: Path) -> Path | None:
    """The truth file of a synthetic data set: in its own directory (a case of several
    conditions) or its parent's (one condition of a case, or of the workflow's synthetic DCM);
    None for data without one (a scanner's)."""
    for d in (Path(data), Path(data).parent):
        if (d / "truth.json").exists():
            return d / "truth.json"
    return None


def truth_of(case_dir: Path, gamma_ref: float = 27.0) -> dict:
    """The hidden effect of a case and its parameter theta in the candidate's terms; a truth
    with several effects (the workflow's synthetic DCM) is labelled with all of them, joined
    by "+", and has no theta. `effects`: the candidates a right verdict may name."""
    path = truth_file(case_dir)
    if path is None:
        raise FileNotFoundError(f"no truth.json in {case_dir} or its parent")
    t = json.loads(path.read_text())
    items = dict(e.split("=", 1) for e in t.get("effects", t.get("truth_effects", [])))
    if not items:
        return {"effect": "none", "effects": [], "theta": 0.0}
    names = sorted({TRUTH_TO_CANDIDATE[k.split(".", 1)[0]] for k in items})
    if len(names) > 1:
        return {"effect": "+".join(names), "effects": names, "theta": None}
    if "rheology" in items:
        return {"effect": "rheology", "effects": names,
                "theta": 1.0 - float(items.get("rheology.n", "nan"))}
    (name, value), = items.items()
    theta = float(value)
    if name in ("occlusion_scale", "membrane_stiffness_scale"):
        theta -= 1.0
    return {"effect": TRUTH_TO_CANDIDATE[name], "effects": names, "theta": theta}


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
    the dispersion the selection measured after its best single fit (chi2 / (n - 1) on the
    calibration dynamics, at least 1; not the selection's phi of all signatures at once, whose
    further fits absorb part of a one-effect model's misfit), at least halved or that level
    reached; and, reported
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
          library: tuple[str, ...] | None = None, stated_truth: bool = False) -> dict:
    """Discover every case (sharing `runs`), score against the truth, one case after another,
    each with `jobs` cores: the first makes the shared runs (`jobs` at a time); a later case's
    own runs (a mirrored probe at its pair seeds, calibration points) come a few at a time, and
    every run on one MPI rank (`discovery.Simulator`: a lone run leaves a core idle rather than
    be another realisation). (Until 2026-12-17 the later cases ran two
    side by side with one core each, and a lone run waited for the other's lock with a core
    idle: measured in the suite's discovery, three lone one-rank runs in a row, 11.5 min on a
    machine ≈ 3.4× slower than usual.) Cases
    named in `name_only` are named without calibration runs (`dcmdt discover --name-only`);
    `library` restricts the candidates (`dcmdt discover --candidates`). With `stated_truth`,
    every calibrated case of one effect also scores its truth as a stated model
    (`discovery._stated_model`: the truth's theta at the calibration's seeds), so that the
    TSS a perfect calibration leaves is measured beside the one the calibration left."""
    def verdict(case: Path) -> dict:
        truth = truth_of(case)
        reference = ({truth["effect"]: truth["theta"]} if stated_truth and truth["theta"]
                     and case.name not in name_only else None)
        try:
            return discovery.discover(case, profile, Path(out) / case.name, runs=runs, log=log,
                                      jobs=jobs, calibrate=case.name not in name_only,
                                      library=library, reference=reference)
        except Exception as exc:        # one failed case is a result, not the end of the table
            return {"effect": "error", "error": f"{type(exc).__name__}: {exc}", "parameters": {},
                    "warning": None, "tss_before_total": 0.0, "tss_after_total": 0.0,
                    "tss_noise_floor_total": None, "calibrated": False,
                    "simulator_runs": {"total": None, "run_this_call": None},
                    "wall_seconds": None}
    verdicts = {case: verdict(case) for case in cases}
    return table([(case.name, truth_of(case), verdicts[case]) for case in cases])


def table(items: list[tuple[str, dict, dict]]) -> dict:
    """Verdicts scored against their truths (name, truth_of, verdict): a row per case, the
    confusion table (true effect x named effect), the false-discovery rate over the null
    cases, the calibration checks. A case is named right when the verdict names one of the
    truth's effects (none for none). Used by benchmarks/discovery.py and by the workflow's
    `discover` summary."""
    rows = []
    for name, truth, v in items:
        theta = v["parameters"].get("theta") if v["effect"] != "none" else None
        before, after = v["tss_before_total"], v["tss_after_total"]
        rows.append({"case": name, "true_effect": truth["effect"],
                     "true_theta": truth["theta"], "named": v["effect"], "theta": theta,
                     "right": (v["effect"] in truth["effects"] if truth["effects"]
                               else v["effect"] == "none"),
                     "warning": v["warning"], "error": v.get("error"),
                     "calibrated": v["calibrated"],
                     # the selection again against the calibrated twin (None: not made)
                     "further_effect": (v.get("further_effect") or {}).get("effect"),
                     "calibration_seeds": v.get("calibration_seeds"),
                     "verification_seeds": v.get("verification_seeds"),
                     "tss_before": before, "tss_after": after,
                     "tss_reduction": round(1 - after / before, 4) if before > 0 else None,
                     "tss_noise_floor": v["tss_noise_floor_total"],
                     "tss_excess_reduction": _excess_reduction(before, after,
                                                               v["tss_noise_floor_total"]),
                     # a stated model's (score(stated_truth=True): the truth's) TSS and
                     # reduction, at the verification's seeds: what a perfect calibration leaves
                     "stated_model": (v.get("stated_model") or {}).get("parameters"),
                     "tss_stated_model": (v.get("stated_model") or {}).get("tss_total"),
                     "tss_reduction_stated_model": (
                         round(1 - v["stated_model"]["tss_total"] / before, 4)
                         if v.get("stated_model") and before > 0 else None),
                     "chi2_before_held_out": v.get("chi2_before_held_out"),
                     "chi2_after_held_out": v.get("chi2_after_held_out"),
                     "n_held_out": v.get("n_held_out"),
                     # on the calibration dynamics, at the verification's seeds: the
                     # calibrated twin's and the stated model's (does the calibration's data
                     # prefer the calibrated point to the truth?)
                     "chi2_after_calibration_dynamics": v.get("chi2_after_calibration_dynamics"),
                     "chi2_calibration_dynamics_stated_model": (
                         (v.get("stated_model") or {}).get("chi2_calibration_dynamics")),
                     # the one-effect model's own: what a right model of one effect leaves
                     "dispersion": v.get("dispersion_best_fit_calibration",
                                         v.get("dispersion_calibration")),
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
                             "tss_halved": sum(c["tss_halved"] for c in checked),
                             # of the checked cases with a stated truth: its own TSS halved
                             "stated_truth": sum(r["tss_stated_model"] is not None for r in rows
                                                 if r["calibration_checks"] is not None),
                             "tss_halved_by_stated_truth": sum(
                                 r["tss_reduction_stated_model"] >= 0.5 for r in rows
                                 if r["calibration_checks"] is not None
                                 and r["tss_reduction_stated_model"] is not None)},
            "correct": sum(r["right"] for r in rows), "total": len(rows)}


def _met(row: dict) -> str:
    c = row["calibration_checks"]
    if c is None:
        return "—"
    missed = [k for k in MET_CRITERIA if not c[k]]
    return "yes" if c["met"] else "no: " + ", ".join(missed)


def write_table_page(path: Path, result: dict, title: str, note: str = "",
                     links: dict[str, str] | None = None) -> None:
    """The table's page: the counts, the confusion table, a row per case (its verdict page
    linked where `links` names one)."""
    import html
    labels = list(result["confusion"])
    conf = "".join(f"<tr><th>{html.escape(t)}</th>"
                   + "".join(f"<td>{result['confusion'][t][n]}</td>" for n in labels) + "</tr>"
                   for t in labels)
    keys = ("true_effect", "true_theta", "named", "theta", "calibration_seeds",
            "verification_seeds", "tss_before",
            "tss_after", "tss_reduction", "tss_noise_floor", "tss_excess_reduction",
            "tss_stated_model", "tss_reduction_stated_model",
            "chi2_before_held_out", "chi2_after_held_out", "chi2_after_calibration_dynamics",
            "chi2_calibration_dynamics_stated_model", "further_effect", "simulator_runs",
            "wall_seconds")
    heads = ("case", "true", "true θ", "named", "θ", "seeds per calibration point",
             "seeds of the twin before and after", "TSS before",
             "TSS after", "reduction", "TSS noise floor", "excess over the floor closed",
             "TSS of the truth at the verification's seeds", "its reduction",
             "χ² held out before", "χ² after", "χ² on the calibration dynamics, after",
             "the truth's", "further effect after the calibration", "runs",
             "wall s", "calibration met")
    link = lambda name: (f"<a href='{html.escape(links[name])}'>{html.escape(name)}</a>"
                         if links and name in links else html.escape(name))
    cases = "".join("<tr><td>" + link(r["case"]) + "</td>"
                    + "".join(f"<td>{html.escape(str(r[k]))}</td>" for k in keys)
                    + f"<td>{_met(r)}</td></tr>" for r in result["cases"])
    cal = result["calibrations"]
    Path(path).write_text(
        f"<html><head><meta charset='utf-8'><title>{html.escape(title)}</title></head><body>"
        f"<h1>{html.escape(title)}</h1>{note}"
        f"<p>{result['correct']} of {result['total']} named correctly; false-discovery rate on "
        f"{result['null_cases']} null cases: {result['false_discovery_rate']}. Calibrations "
        "meeting their tolerance with the gap closed (the TSS's excess over the noise floor "
        "and the held-out χ²'s over its noise level, n × φ, halved): "
        f"{cal['met']} of {cal['checked']}; TSS itself halved: {cal['tss_halved']} of "
        f"{cal['checked']}"
        + (f"; by the truth itself, run at the calibration's seeds: "
           f"{cal['tss_halved_by_stated_truth']} of {cal['stated_truth']}"
           if cal.get("stated_truth") else "") + ".</p>"
        "<h2>Confusion table (rows: true effect, columns: named effect)</h2><table border=1>"
        "<tr><th></th>" + "".join(f"<th>{html.escape(n)}</th>" for n in labels) + "</tr>"
        + conf + "</table><h2>Cases</h2><table border=1><tr>"
        + "".join(f"<th>{h}</th>" for h in heads) + "</tr>" + cases + "</table></body></html>")


def summary(verdict_paths: list[Path]) -> dict:
    """The verdicts of several data sets side by side (the workflow's `discover` target), and
    those of synthetic data sets scored against the truth file beside them (`table`): the
    truth is read here, after every discovery, never by one."""
    rows, items = [], []
    for p in verdict_paths:
        v = json.loads(Path(p).read_text())
        rows.append({"data_set": v["data"], "effect": v["effect"], "parameters": v["parameters"],
                     "warning": v["warning"], "tss_before": v["tss_before_total"],
                     "tss_after": v["tss_after_total"],
                     "simulator_runs": v["simulator_runs"]["total"],
                     "wall_seconds": v["wall_seconds"], "verdict": str(p)})
        if truth_file(v["data"]) is not None:
            items.append((_set_name(Path(v["data"])), truth_of(Path(v["data"])), v))
    return {"verdicts": rows, "scored": table(items) if items else None}


def _set_name(data: Path) -> str:
    """A data set's name in the table: its directory under data_synthetic/ where it lies there."""
    parts = data.resolve().parts
    return "/".join(parts[parts.index("data_synthetic") + 1:]) if "data_synthetic" in parts \
        else data.name
