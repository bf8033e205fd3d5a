"""The validation report: one self-contained HTML file (figures embedded as PNG), every number
from the workflow's own outputs, the paper's values beside ours, every deviation stated."""
from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

from . import stats  # noqa: E402

REFERENCE = Path(__file__).resolve().parent.parent / "config" / "reference" / "paper_values.yaml"

DEVIATIONS = [
    ("Numerics", "Default numerics c0 = 5 m/s, Morris viscosity calibrated to the fluid "
     "(Kolmogorov flow), summation density, kernel support 2.0 fluid spacings, the pair forces "
     "taking the pressure less the fluid's hydrostatic pressure at rest (its gradient applied "
     "exactly); the paper's c0 = 0.1 m/s compresses the fluid about 2x under gravity "
     "(docs/engine.md sections 2 and 6e; `--numerics paper` reproduces it)."),
    ("Membrane", "A 40 N/m 3D tether replaces the paper's 0.012 N/m, which cannot carry the "
     "fluid (SPEC 1.2); the segment drive is a force controller on that tether."),
    ("Resolution", "quick/test profiles use 4 mm fluid spacing (2,341-3,700 particles); the "
     "paper 2.35 mm."),
    ("Particle clustering", "The SPH fluid clusters (Lucy's kernel is not positive definite in 3D: "
     "clusters of ~3 particles 1.5 spacings apart): most particles share a position with others "
     "(run.json clustered_particle_fraction); near-wall resolution and wall shear suffer "
     "(docs/engine.md section 7). The option numerics.consistent.kernel: wendland (compiled "
     "Wendland C2) halves the clustered fraction but turns the fluid solid under the "
     "compression of its own weight (same section); the provenance table's kernel column says "
     "which kernel made this report."),
    ("Viscosity under the fluid's weight", "The viscosities are calibrated in an uncompressed box "
     "(LOVIS 28.6 mPa s for 26, HIVIS 83.7 for 85 at 4 mm). Without the hydrostatic subtraction "
     "(numerics.consistent.hydrostatic_subtraction, the default since 2026-12-22) the scheme, "
     "compressed by the fluid's weight, holds a yield stress: in a pipe loaded by its own weight "
     "at the DCM's wall shear of 5 1/s it read 135x (LOVIS) and 153x (HIVIS) the fluids' "
     "viscosities; with it LOVIS reads 37 mPa s there, from a near-wall layer the loaded fluid "
     "holds still (benchmarks/pipe_flow.py --gravity; docs/engine.md section 7). What the yield "
     "stress changed in this study (quick profile, one run per design point; "
     "benchmarks/compare_metrics.py against the former default's workflow): the bottom-wall "
     "shear rates were 2.3-2.6x these (medians over design points and slices), the USP II "
     "equivalents 4-14 rpm instead of 2.5-5.3, and the viscosity effect on the ANOVA's "
     "response -0.62 1/s (p = 0.003) instead of about -0.09: most of the former twin's "
     "viscosity effect, the paper's finding that viscosity lowers the wall shear, was the "
     "yield stress's. With a wall that follows its prescribed displacement whatever the load, "
     "a flow at Reynolds numbers of about 5-15 (1 cm/s across the 4 cm lumen) has modest "
     "inertia, and in the Stokes limit its velocities would not depend on the viscosity at all "
     "(measured: segment 6's slow backflow moves by 0.7 standard errors for a 13x viscosity, "
     "benchmarks/backflow_viscosity.py); a viscosity effect in the DCM would come from its "
     "water-driven membrane yielding to the more viscous fluid (not modelled)."),
    ("Convergence", "The default is converged in dt but not in c0 (the issue asks <= 5 % for "
     "either). At the paper's 2.35 mm, where the fluid's viscosity is the same at c0 = 5 and "
     "10 m/s (LOVIS 26.3 / 26.7 mPa s), 3-seed ensembles (fast wave, LOVIS, fill 0.6) resolve "
     "1-5 %: doubling c0 strengthened segment 6's velocity peaks by 10-16 % and moved the "
     "contraction-mean bottom-wall shear by -21 % (segment 2) and +40 % (segment 6), 3-10 "
     "standard errors; halving dt moved every figure by <= 5 % but segment 2's backflow peak "
     "(-5.7 %). A third c0 (7.07 m/s) settles segment 6's wall shear (+1 % from 7.07 to 10), "
     "not the velocity peaks (about 5 % per factor 1.41 of c0 over 5-10 m/s). At quick's 4 mm "
     "doubling c0 makes the fluid act several times as viscous, so it tests no single fluid "
     "there (the wall shear moved by up to 25 %, the velocity peaks <= 9.5 %). c0 = 10 m/s "
     "costs 1.7x per run (benchmarks/numerics_study.py; docs/engine.md 6c, 6e). The c0 "
     "dependence goes with the free surface (below): with the surface level, 3-seed ensembles "
     "at the paper's resolution move every figure by <= 3.3 % on doubling c0 but segment 6's "
     "contraction-mean wall shear (-7.8 %, 1.8 standard errors). That level's fluid, however, "
     "holds a yield stress, which ties the flow to the wall's displacement whatever c0. What "
     "moves the default with c0: its fluid is weightless below the level but for the excess "
     "weight of its own compression (rho0 (1 + g depth / c0^2) at depth), which alone holds it "
     "on its floor and walls, a pressure of about rho0 g^2 D^2 / (2 c0^2) = 1.2 Pa at c0 = 5 "
     "m/s for a 2.5 cm deep fluid, falling as 1/c0^2. With the option "
     "numerics.consistent.rest_density: uniform (the fluid at rho0 at every depth at rest, no "
     "pressure in the bulk) 3-seed ensembles at the paper's resolution move every figure by "
     "<= 5 % on doubling c0 but segment 2's contraction-mean wall shear (+7.3 %, 1.9 standard "
     "errors), and its flow at c0 = 5 is where the default's goes as c0 grows (segment 6's "
     "backflow -2.91 cm/s; the default's -2.49 at 5 and -2.88 at 10); its free surface, held "
     "by nothing below the level, creeps further (the standing wave at 0.21x theory at "
     "2.35 mm), and at the quick resolution its fluid stands 3.0-3.9 mm off the wall, at or "
     "beyond the no-slip drag's 3.0 mm reach, so it is not the default (docs/engine.md "
     "section 7, \"A fluid uniform at rest\" and \"The fluid's contact with the wall\"). "
     "A wall that fills the kernel (numerics.consistent.wall_fill_reach_over_spacing, 2 at "
     "the paper's resolution) brings that fluid to the wall, but doubling c0 then lowers "
     "segment 2's contraction-mean bottom-wall shear by 29 % (3.9 standard errors, three "
     "seeds; -17 and -18 % in two seeds started from c0 = 5's settled packing); the velocity "
     "peaks move by <= 3.8 % but segment 2's backflow (+7.1 %): not the default either "
     "(docs/engine.md "
     "section 7, \"A wall that fills the kernel\")."),
    ("Free surface", "The hydrostatic subtraction's level is the fluid's initial free surface: "
     "a trough below it keeps the weight of the fluid that has left it, and gravity does not "
     "lift it back. A standing gravity wave at the paper's 2.35 mm creeps instead of "
     "oscillating (0.45-0.57x the frequency of linear theory, 30x the viscous decay); without "
     "the subtraction it runs 1.25-1.27x too fast. Neither converges away with resolution "
     "(from 4 to 1.2 mm: 0.24-0.57x and 1.13-1.28x). The option "
     "numerics.consistent.hydrostatic_level: surface (the level follows the fluid's own "
     "surface) gives 1.02-1.03x and, in one paper-resolution run, moves segment 6's backflow "
     "peak from -2.5 to -1.0 cm/s and the bottom-wall shear rates by 1.1-4.3x; but its fluid "
     "holds a yield stress (its top layer's weight loads the column with a uniform pressure of "
     "rho0 g x a spacing: a pipe loaded by its weight reads 14.2 Pa s for LOVIS at the paper's "
     "2.35 mm, against the default's 23.9 mPa s), so it is not the default. Below the fixed "
     "level the settled fluid is weightless at zero pressure and its upper half stands about "
     "3 mm off the lumen's side walls; with the surface level it fills the lumen's width. The "
     "option numerics.consistent.hydrostatic_level: traction (after settling a weightless "
     "fluid whose free surface carries its weight as a potential of the particles, without a "
     "pressure in the bulk at rest) gives the wave at 0.98-1.00x theory at 4 and 2.35 mm; its "
     "effect on the twin's flow is measured in docs/engine.md section 7 and it is not yet the "
     "default. The twin's free-surface dynamics "
     "are the largest known error of its flow (benchmarks/standing_wave.py, "
     "benchmarks/free_surface.py; docs/engine.md section 7)."),
    ("Shear-rate gradient", "Scanner shear rates use central differences over 2L (correct); the "
     "paper's eqs. 16-17 divide by L, doubling them (`shear_convention: paper`). At 1.1 mm voxels "
     "the bottom-wall value reads 28 % below the true wall shear of a Poiseuille flow "
     "(docs/observation.md)."),
    ("Twin shear", "The twin's shear rate is the kernel-corrected SPH velocity gradient of ∂u/∂y, "
     "∂u/∂z (the paper: viscous stress / η); it sees fluid neighbours only."),
    ("Measurement", "No DCM MRI data are available: the 'measured' data sets are synthetic (truth "
     "runs of the engine with shear-thinning NaCMC, ±5 % segment occlusion spread and a wave "
     "timing offset, through the PC-MRI forward model; data_synthetic/)."),
    ("Scan", "Every slice is observed on the same simulated wave (the DCM scanned the slices on "
     "successive waves); the fast wave's runs end when the wave has passed (fewer dynamics)."),
]


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    if plt.fignum_exists(fig.number if hasattr(fig, "number") else -1):
        plt.close(fig)
    return "<img src='data:image/png;base64," + base64.b64encode(buf.getvalue()).decode() + "'/>"


def _table(df: pd.DataFrame, digits: int = 3) -> str:
    return df.to_html(index=False, float_format=lambda x: f"{x:.{digits}g}", border=0,
                      classes="t", na_rep="—")


def _velocity_figure(name: str, tw: pd.DataFrame, ms: pd.DataFrame, wall: pd.DataFrame,
                     slices: list[int]) -> str:
    fig, axes = plt.subplots(len(slices), 1, figsize=(8, 2.4 * len(slices)), sharex=True,
                             squeeze=False)
    for ax, seg in zip(axes[:, 0], slices):
        t = tw[(tw.source == "twin") & (tw.segment == seg)]
        s = tw[(tw.source == "twin_scanner") & (tw.segment == seg)]
        m = ms[ms.segment == seg]
        ax.plot(t.time_s, t.mean_velocity_cm_s, lw=0.8, color="0.5", label="twin (0.25 s)")
        ax.plot(s.time_s, s.mean_velocity_cm_s, "o-", ms=3, color="C0", label="twin at scanner resolution")
        ax.plot(m.time_s, m.mean_velocity_cm_s, "s", ms=4, color="C3", label="measured (MRI)")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylabel(f"segment {seg}\nmean velocity (cm/s)")
        ax2 = ax.twinx()
        w = wall[wall.segment == seg]
        ax2.plot(w.time_s, 100 * w.occlusion, color="C2", lw=0.8, alpha=0.7)
        ax2.set_ylabel("occlusion (%)", color="C2")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[0, 0].set_title(name)
    axes[-1, 0].set_xlabel("time since wave start (s)")
    return _png(fig)


def _shear_figure(per_cond: dict, seg: int) -> str:
    fig, axes = plt.subplots(2, 4, figsize=(12, 5), sharex=False, sharey=True)
    for ax, (name, (tw, ms)) in zip(axes.ravel(), per_cond.items()):
        t = tw[(tw.source == "twin") & (tw.segment == seg)]
        m = ms[ms.segment == seg]
        ax.plot(t.time_s, t.bottom_wall_shear_rate_s, lw=0.8, color="0.4", label="twin")
        ax.plot(m.time_s, m.bottom_wall_shear_rate_s, "s-", ms=3, color="C3", label="measured")
        for rpm, g in zip(stats.USPII_RPM[1:], stats.USPII_SHEAR_S[1:]):
            ax.axhline(g, ls=":", color="C1", lw=0.8)
            ax.text(ax.get_xlim()[0], g, f" USP II {rpm:g} rpm", fontsize=6, color="C1", va="bottom")
        ax.set_title(name, fontsize=8)
        ax.set_xlabel("time (s)", fontsize=8)
    fig.supylabel(f"bottom-wall shear rate, segment {seg} (1/s)")
    fig.tight_layout()
    axes[0, 0].legend(fontsize=7)
    return _png(fig)


def _max_vs_mean_figure(conditions: pd.DataFrame, seg: int) -> str:
    fig, ax = plt.subplots(figsize=(6, 4.5))
    c = conditions[conditions.segment == seg]
    ax.scatter(c.contraction_mean_bottom_wall_shear_s, c.peak_bottom_wall_shear_s, label="twin",
               marker="o")
    ax.scatter(c.measured_contraction_mean_bottom_wall_shear_s, c.measured_peak_bottom_wall_shear_s,
               label="measured", marker="s")
    for _, r in c.iterrows():
        ax.annotate(f"{r.speed[0]}{r.fluid[0]}{r.fill:g}", (r.contraction_mean_bottom_wall_shear_s,
                    r.peak_bottom_wall_shear_s), fontsize=6)
    for rpm, g in zip(stats.USPII_RPM[1:], stats.USPII_SHEAR_S[1:]):
        ax.axhline(g, ls=":", color="C1")
        ax.text(0, g, f"USP II {rpm:g} rpm", fontsize=7, color="C1", va="bottom")
    ax.set_xlabel(f"mean bottom-wall shear during local contraction, seg. {seg} (1/s)")
    ax.set_ylabel("peak bottom-wall shear (1/s)")
    ax.legend(fontsize=8)
    return _png(fig)


def _main_effects_figure(effects: dict) -> str:
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.2), sharey=True)
    for ax, f in zip(axes, stats.FACTORS):
        for src, mk in (("twin", "o-"), ("measured", "s--")):
            if effects[src] is None:          # skipped (metrics-only measurement)
                continue
            e = effects[src][f]
            ax.plot([0, 1], [e["mean_low"], e["mean_high"]], mk, label=src)
        e = effects["twin"][f]
        ax.set_xticks([0, 1], [str(e["low"]), str(e["high"])])
        ax.set_title(f)
    axes[0].set_ylabel("mean bottom-wall shear (1/s)")
    axes[0].legend(fontsize=8)
    return _png(fig)


def _why(a: dict, effects: dict) -> str:
    """Why a factor's significance differs from the paper's ANOVA, from the numbers: each
    effect's standard error in the main-effects model (2^3 design: SE = sqrt(2 MSE / 4))
    and, for the wave speed, the kinematic reason."""
    se = (2.0 * a["residual_sum_sq"] / a["residual_df"] / 4.0) ** 0.5
    out = []
    if a["speed"]["p"] < 0.05:
        e = effects["speed"]
        ratio = e["mean_high"] / e["mean_low"] if e["mean_low"] else float("nan")
        out.append(f"The wave speed is significant here because the wall drives the flow: a "
                   f"contraction displaces its fluid in half the time on the fast wave, so flow "
                   f"and shear rate scale with the wave speed (mean response fast / slow = "
                   f"{ratio:.2f}; the paper reports a weak positive speed effect).")
    if a["fluid"]["p"] >= 0.05:
        out.append(f"The viscosity effect {a['fluid']['effect']:+.3g} 1/s is within "
                   f"{abs(a['fluid']['effect']) / se:.1f} standard errors ({se:.2g} 1/s, "
                   f"{a['residual_df']:g} "
                   "residual degrees of freedom) of zero: 8 single runs cannot resolve it.")
    return (" Why: " + " ".join(out)) if out else ""


def _run_numerics(marker: dict) -> dict:
    """The resolved numerics of the twin run a workflow marker names (its run.json; the marker
    holds the run's summary, not its parameters)."""
    run_json = Path(marker["run_dir"]) / "run.json"
    return json.loads(run_json.read_text()).get("parameters", {}).get("numerics", {})


def _findings(result: dict, conditions: pd.DataFrame, yield_stress: bool = False) -> list[str]:
    """The paper's qualitative findings, checked against ours (numbers from the results).
    `yield_stress`: the twin's runs were made without the hydrostatic subtraction, so their
    fluid holds a yield stress under its weight (docs/engine.md section 7)."""
    out = []
    for src in ("twin", "measured"):
        a = result["anova"][src]
        if a is None:
            out.append(f"{src}: no ANOVA — " + "; ".join(result.get("skipped", [])) + ".")
            continue
        sig = [f for f in stats.FACTORS if a[f]["p"] < 0.05]
        visc = a["fluid"]
        verdict = ("as in the paper" if sig == ["fluid"] and visc["effect"] < 0 else
                   "differs from the paper (only viscosity significant, lowering shear)")
        out.append(f"{src}: significant factors (p &lt; 0.05): {', '.join(sig) or 'none'}; "
                   f"viscosity effect {visc['effect']:+.3g} 1/s (p = {visc['p']:.3g}); "
                   f"speed effect {a['speed']['effect']:+.3g} (p = {a['speed']['p']:.3g}); "
                   f"fill effect {a['fill']['effect']:+.3g} (p = {a['fill']['p']:.3g}) — {verdict}."
                   + _why(a, result["main_effects"][src])
                   + (" Caution: this twin's fluid holds a yield stress under its weight, and "
                      "without it the viscosity effect falls to about a seventh (deviation "
                      "'Viscosity under the fluid's weight')." if src == "twin" and yield_stress
                      and visc["p"] < 0.05 and visc["effect"] < 0 else "")
                   + (" The twin's wall follows its prescribed displacement whatever the load, "
                      "so the volume it displaces, not the viscosity, sets most of the flow: a "
                      "viscosity effect in the DCM would come from its water-driven membrane "
                      "yielding to the more viscous fluid, which the twin does not model "
                      "(deviation 'Viscosity under the fluid's weight')."
                      if src == "twin" and not yield_stress and verdict != "as in the paper"
                      else ""))
    for prefix, label in (("", "twin"), ("measured_", "measured")):
        col = f"{prefix}peak_backflow_cm_s"
        fast = conditions.loc[conditions.speed == "fast", col].abs().mean()
        slow = conditions.loc[conditions.speed == "slow", col].abs().mean()
        out.append(f"{label}: mean |peak backflow| fast {fast:.3g} cm/s vs slow {slow:.3g} cm/s — "
                   + ("faster waves give larger velocities, as in the paper." if fast > slow else
                      "faster waves do not give larger backflow here, unlike the paper."))
    for src, key in (("measured", "equivalent_rpm"), ("twin", "twin_equivalent_rpm")):
        top = max((u[key] or 0) for u in result["uspii"])
        out.append(f"{src}: highest equivalent USP II paddle speed {top:.3g} rpm — "
                   + ("no condition reaches the 50 rpm shear (21.4 1/s), as in the paper."
                      if top < 50 else "a condition reaches 50 rpm, unlike the paper."))
    return out


def build(out_html: Path, result: dict, tss: pd.DataFrame, metric_dirs: dict, run_markers: dict,
          wall_files: dict, data_manifests: dict, workflow_cfg: dict, profile: str,
          config_hash: str) -> None:
    ref = yaml.safe_load(REFERENCE.read_text())["schutt2022"]
    slices = workflow_cfg["slices"]
    seg = workflow_cfg["response_segment"]
    conditions = pd.DataFrame(result["conditions"])
    numerics = {name: _run_numerics(json.loads(Path(marker).read_text()))
                for name, marker in run_markers.items()}
    parts = [f"<h1>dcmdt validation report — profile <code>{html.escape(profile)}</code></h1>",
             "<p>The paper's 2<sup>3</sup> validation study (Schütt et al. 2022): wave speed × "
             "fluid × fill, twin (baseline) against a measured data set per design point. "
             f"Response of the ANOVA: {html.escape(result['response'])}.</p>",
             "<h2>Findings</h2><ul>" + "".join(f"<li>{f}</li>" for f in _findings(
                 result, conditions, yield_stress=not all(
                     n.get("hydrostatic_subtraction") for n in numerics.values())))
             + "</ul>"]
    if result.get("skipped"):
        parts.append("<h2>Skipped</h2><ul>" + "".join(f"<li>{html.escape(s)}</li>"
                                                     for s in result["skipped"]) + "</ul>")
    # reference values beside ours
    r = ref["results"]
    during = conditions.dropna(subset=["measured_peak_antegrade_cm_s"])
    rows = [
        ("antegrade during local contraction (cm/s)", f"{r['dcm_antegrade_cm_s']}",
         f"[{during.measured_peak_antegrade_cm_s.min():.3g}, {during.measured_peak_antegrade_cm_s.max():.3g}]",
         f"[{during.peak_antegrade_cm_s.min():.3g}, {during.peak_antegrade_cm_s.max():.3g}]"),
        ("backflow during local contraction (cm/s)", f"{r['dcm_backflow_cm_s']}",
         f"[{during.measured_peak_backflow_cm_s.min():.3g}, {during.measured_peak_backflow_cm_s.max():.3g}]",
         f"[{during.peak_backflow_cm_s.min():.3g}, {during.peak_backflow_cm_s.max():.3g}]"),
        ("peak mean wall shear (1/s)", f"DCM {r['peak_mean_wall_shear_s']['dcm']}, "
         f"paper's twin {r['peak_mean_wall_shear_s']['twin']}",
         f"[{conditions.measured_peak_bottom_wall_shear_s.min():.3g}, "
         f"{conditions.measured_peak_bottom_wall_shear_s.max():.3g}]",
         f"[{conditions.peak_bottom_wall_shear_s.min():.3g}, {conditions.peak_bottom_wall_shear_s.max():.3g}]"),
        ("TSS slow, 60 %, segment 2", f"LOVIS {r['tss']['slow_fill0.6_segment2']['LOVIS']}, "
         f"HIVIS {r['tss']['slow_fill0.6_segment2']['HIVIS']}", "—",
         ", ".join(f"{x.fluid} {x.tss_mean_velocity:.3g}" for x in conditions.itertuples()
                   if x.speed == "slow" and x.fill == 0.6 and x.segment == 2) or "(no segment-2 slice)"),
        ("USP II 50 rpm reached", "no", str(result["uspii_reaches_50rpm"]["measured"]).lower(),
         str(result["uspii_reaches_50rpm"]["twin"]).lower()),
    ]
    parts.append("<h2>The paper's values beside ours</h2>" + _table(pd.DataFrame(
        rows, columns=["quantity", "paper (Schütt 2022)", "measured here (synthetic DCM)",
                       "twin here"])))
    # velocity figures
    parts.append("<h2>Mean velocity and wall displacement (cf. the paper's Figures 7–12)</h2>")
    per_cond = {}
    for name, dirs in metric_dirs.items():
        tw = pd.read_csv(dirs["twin"] / "metrics.csv")
        ms = pd.read_csv(dirs["measured"] / "metrics.csv")
        per_cond[name] = (tw, ms)
        wall = pd.read_csv(wall_files[name])
        parts.append(_velocity_figure(name, tw, ms, wall, slices))
    parts.append("<h2>Total sum of squares (mean velocity, on the measurement's dynamics)</h2>"
                 "<p><code>tss_twin_scanner</code>: the twin through the scanner (noise off) vs "
                 "the measurement; <code>tss_twin_resolution</code>: the twin's 0.25 s slice "
                 "means averaged over each 2 s dynamic.</p>" + _table(tss))
    parts.append(f"<h2>Bottom-wall shear rate (cf. Figure 13), segment {seg}</h2>"
                 + _shear_figure(per_cond, seg) + _max_vs_mean_figure(conditions, seg))
    parts.append("<h2>Main effects and ANOVA (cf. Figure 14)</h2>"
                 + _main_effects_figure(result["main_effects"]))
    for src in ("twin", "measured"):
        a = result["anova"][src]
        if a is None:
            parts.append(f"<h3>ANOVA, {src}</h3><p>Skipped: "
                         + html.escape("; ".join(result.get("skipped", []))) + ".</p>")
            continue
        parts.append(f"<h3>ANOVA, {src} (main effects, residual df {a['residual_df']:g})</h3>"
                     + _table(pd.DataFrame([{"factor": f, "effect (high − low), 1/s": a[f]["effect"],
                                             "F": a[f]["F"], "p": a[f]["p"]}
                                            for f in stats.FACTORS])))
    parts.append("<h2>USP II equivalent paddle speed</h2><p>Peak bottom-wall shear at segment "
                 f"{seg} mapped onto the USP II tablet-surface shear (9 1/s at 25 rpm, 21.4 at 50, "
                 "36 at 100; Hopgood and Barker 2018 via the paper), piecewise linear.</p>"
                 + _table(pd.DataFrame(result["uspii"])))
    parts.append("<h2>Where we deviate from the paper</h2><ul>" + "".join(
        f"<li><b>{html.escape(k)}.</b> {html.escape(v)}</li>" for k, v in DEVIATIONS) + "</ul>")
    prov = []
    for name, marker in run_markers.items():
        m = json.loads(Path(marker).read_text())
        dm = json.loads(Path(data_manifests[name]).read_text())
        prov.append({"condition": name, "twin config hash": m.get("config_hash"),
                     "seed": m.get("seed"), "wall s": m.get("wall_seconds"),
                     "density dev.": m.get("max_density_deviation"),
                     "clustered": m.get("clustered_particle_fraction"),
                     "kernel": numerics[name].get("kernel", "lucy"),
                     "hydrostatic subtraction": bool(numerics[name].get("hydrostatic_subtraction")),
                     "code": (m.get("code_version") or "")[:12], "LAMMPS": m.get("lammps_version"),
                     "data noise seed": dm.get("provenance", {}).get("noise_seed")})
    parts.append(f"<h2>Provenance</h2><p>workflow config hash <code>{config_hash}</code>, "
                 f"profile {html.escape(profile)}.</p>" + _table(pd.DataFrame(prov)))
    parts.append("<h2>The 2D channel (second paper)</h2><p>Alexiadis et al.'s partially filled "
                 "channel is its own section, <a href='channel.html'>channel.html</a>, built by "
                 "<code>snakemake --cores 2 channel</code> (docs/channel.md).</p>")
    write_page(out_html, f"dcmdt validation {profile}", parts)


def write_page(out_html: Path, title: str, parts: list[str]) -> None:
    """One self-contained HTML page of the report (figures inlined)."""
    style = ("<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
             "table.t{border-collapse:collapse;font-size:12px}table.t td,table.t th"
             "{border-bottom:1px solid #ccc;padding:2px 6px}img{max-width:100%}</style>")
    out_html.parent.mkdir(parents=True, exist_ok=True)
    out_html.write_text("<!doctype html><html><head><meta charset='utf-8'><title>"
                        f"{html.escape(title)}</title>{style}</head><body>"
                        + "\n".join(parts) + "</body></html>\n")
