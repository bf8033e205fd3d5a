"""The discovery's report page: disagreement map, candidate evidence, before/after curves."""
from __future__ import annotations

import html
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure     # no pyplot: discoveries may draw in parallel threads

from .report import _png, _table


def _figure(rows: int, cols: int, size: tuple[float, float]):
    fig = Figure(figsize=size)
    return fig, fig.subplots(rows, cols, squeeze=False)

UNITS = {"mean_velocity_cm_s": "mean velocity (cm/s)", "wetted_area_cm2": "wetted area (cm²)",
         "bottom_wall_shear_rate_s": "bottom-wall shear (1/s)"}


def _map_figure(states) -> str:
    """Per slice: the measurement minus the twin, voxel by voxel, averaged over the dynamics
    (cm/s; grey: wetted in one of them only)."""
    cols = sum(len(st.ds.slices) for st in states)
    fig, axes = _figure(1, cols, (3.2 * cols, 3.2))
    k = 0
    for st in states:
        for seg in sorted(st.ds.slices):
            both = st.meas.roi[seg] & st.base.roi[seg]
            one = (st.meas.roi[seg] ^ st.base.roi[seg]).mean(axis=0)
            diff = np.where(both, st.meas.velocity[seg] - st.base.velocity[seg], np.nan)
            with warnings.catch_warnings():          # voxels never wetted in both: NaN
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(diff, axis=0)
            ax = axes[0, k]
            lim = max(np.nanmax(np.abs(mean)) if np.isfinite(mean).any() else 0.1, 1e-3)
            ax.imshow(np.where(one > 0.25, 1.0, np.nan), cmap="Greys", vmin=0, vmax=2)
            im = ax.imshow(mean, cmap="coolwarm", vmin=-lim, vmax=lim)
            ax.set_title(f"{st.name} seg {seg}", fontsize=8)
            ax.set_xticks([]), ax.set_yticks([])
            fig.colorbar(im, ax=ax, fraction=0.046, label="measured − twin (cm/s)")
            k += 1
    fig.tight_layout()
    return _png(fig)


def _scores_figure(verdict: dict) -> str:
    names = verdict["ranking"]
    dbic = [verdict["scores"][n]["delta_bic"] for n in names]
    fig, axes = _figure(1, 1, (7, 3))
    ax = axes[0, 0]
    ax.barh(names[::-1], dbic[::-1], color=["C3" if n == verdict["effect"] else "C0"
                                           for n in names[::-1]])
    ax.axvline(verdict["method"]["bic_threshold"], color="k", ls="--", lw=1,
               label="naming threshold")
    ax.set_xlabel("BIC decrease against no effect (larger: stronger evidence)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)


def _curves_figure(states, after: dict, before: dict) -> str:
    rows = sum(len(st.ds.slices) for st in states)
    obs = ("mean_velocity_cm_s", "wetted_area_cm2")
    fig, axes = _figure(rows, len(obs), (10, 2.6 * rows))
    r = 0
    for st in states:
        t = np.asarray(st.protocol.dynamic_times_s())
        held = np.arange(t.size) % 2 == 1
        for i, seg in enumerate(sorted(st.ds.slices)):
            for j, k in enumerate(obs):
                ax = axes[r, j]
                m = st.meas.values[k][i]
                ax.plot(t[~held], m[~held], "ko", ms=3, label="measured (calibration)")
                ax.plot(t[held], m[held], "o", mfc="none", mec="k", ms=4,
                        label="measured (held out)")
                b = before[st.name].values[k][i]
                ax.plot(t, b, "C0-", label="twin before")
                ax.plot(t, after[st.name].values[k][i], "C3-", label="twin after")
                ax.fill_between(t, b - 2 * st.sigma[k][i], b + 2 * st.sigma[k][i], color="C0",
                                alpha=0.15, label="±2σ of one run (noise floor)")
                ax.set_title(f"{st.name}, segment {seg}", fontsize=8)
                ax.set_ylabel(UNITS[k], fontsize=8)
                ax.set_xlabel("time since the wave started (s)", fontsize=8)
            r += 1
    axes[0, 0].legend(fontsize=6)
    fig.tight_layout()
    return _png(fig)


def _mirrored_note(mirrored: dict) -> str:
    """Which candidates were re-scored with their probe mirrored onto the data's side."""
    if not mirrored:
        return ""
    items = []
    for name, m in mirrored.items():
        if "unstable" in m:
            items.append(f"{html.escape(name)}: the mirrored run at {m['probe']:+g} went "
                         f"unstable ({html.escape(m['unstable'])}); scored from its probe")
        else:
            items.append(f"{html.escape(name)}: probe mirrored to {m['probe']:+g} (ΔBIC "
                         f"{m['delta_bic_probe']:.3g} from the probe's side; signal-to-noise "
                         f"{m['signature_snr_probe']:.3g} → {m['signature_snr']:.3g})")
    return ("<p>Re-scored before the selection with a signature run on the data's side of the "
            "baseline (θ̂ had the other sign than the probe; a response that is not odd in θ is "
            "mis-shaped by a one-sided signature): " + "; ".join(items) + ". The table shows "
            "the re-scored values.</p>")


def _stated_note(stated: dict | None, chi2_after_cal: float | None = None) -> str:
    """A stated model's held-out score (discover(reference=...); the benchmark's truth), and
    its chi2 on the calibration dynamics beside the calibrated twin's (chi2_after_cal)."""
    if not stated:
        return ""
    cal = ""
    chi2_stated = stated.get("chi2_calibration_dynamics")
    if chi2_after_cal is not None and chi2_stated is not None:
        prefer = ("the calibration's data prefer the calibrated point: a calibration by their "
                  "χ² would not choose the stated one." if chi2_after_cal <= chi2_stated else
                  "the calibration's data prefer the stated model: the calibration missed their "
                  "minimum.")
        cal = (f" On the calibration dynamics, at the same seeds, it scores χ² "
               f"{chi2_stated:.4g} against the calibrated twin's {chi2_after_cal:.4g}: {prefer}")
    return (f"<p>Stated model {html.escape(stated['effect'])} at θ = {stated['theta']:.5g}, "
            "run at the verification's seeds and the calibration's numerics: TSS "
            f"{stated['tss_total']:.4g} cm²/s², χ² {stated['chi2_held_out']:.4g} on the same "
            "held-out dynamics. Where it is the truth, this is the TSS a perfect calibration "
            f"leaves on this data set, one realisation of what the noise floor estimates.{cal}"
            "</p>")


def _further_note(further: dict | None, effect: str) -> str:
    """The selection again on the residual the calibrated twin leaves: a further effect?"""
    if not further:
        return ""
    sc, top = further["scores"], further["ranking"][:3]
    rows = "; ".join(f"{html.escape(k)} ΔBIC {sc[k]['delta_bic']:.3g} (threshold "
                     f"{sc[k]['bic_threshold']:.3g})" for k in top)
    if further["effect"] != "none":
        head = (f"<p><b>The residual names a further effect: {html.escape(further['effect'])}"
                "</b>, which this verdict does not calibrate (one effect per verdict): the twin "
                f"with {html.escape(effect)} still misses it.")
    elif top and top[0] == effect:
        head = (f"<p>Nothing further: what is left lies along {html.escape(effect)}'s own "
                "signature (its calibration's remainder), not another candidate's.")
    else:
        head = "<p>Nothing further passes its threshold."
    return (head + " The selection again on the calibration dynamics, against the calibrated "
            f"twin (its χ² {further['chi2_no_effect']:.4g} over {further['n_observations']} "
            f"observations; φ {further['dispersion']:.3g}), the signatures as measured about "
            "the baseline: "
            f"{rows}.</p>")


def _numerics_note(stiffened: dict | None) -> str:
    """What the calibration's stiffer numerics were and why (none: the twin's own)."""
    if not stiffened:
        return ""
    if stiffened.get("abandoned"):
        return (f"<p>A calibration point stopped on the density bound; the calibration tried "
                f"c0 = {stiffened['c0_m_s']:g} m/s, which failed too "
                f"({html.escape(stiffened['abandoned'])}), and went on at the twin's "
                "numerics.</p>")
    return (f"<p><b>Stiffer numerics.</b> A calibration point stopped on the density bound "
            f"({html.escape(stiffened['reason'])}); every point of the calibration, the "
            f"no-effect one included, was run at c0 = {stiffened['c0_m_s']:g} m/s "
            f"({stiffened['factor']:g}× the twin's speed of sound), at the same seeds, so the "
            "“before” below is the twin without the effect at those numerics and the gap it "
            "closes is the effect's alone.</p>")


def write_page(path: Path, verdict: dict, states, after: dict, before: dict) -> None:
    e = verdict["effect"]
    head = (f"<b>{html.escape(e)}</b> with {html.escape(str(verdict['parameters']))}"
            if e != "none" else "<b>no significant missing effect</b>")
    dis = pd.DataFrame(verdict["disagreement"])
    flagged = dis[dis.flagged] if len(dis) else dis
    scores = pd.DataFrame(verdict["scores"]).T.loc[verdict["ranking"]]
    seg = pd.DataFrame(verdict["per_segment"])
    parts = [
        "<html><head><meta charset='utf-8'><title>dcmdt discovery</title></head><body>",
        "<h1>Discrepancy discovery</h1>",
        f"<p>Data: {html.escape(verdict['data'])} ({', '.join(verdict['conditions'])}); "
        f"profile {html.escape(verdict['profile'])}; {verdict['simulator_runs']['total']} "
        f"simulator runs; {verdict['wall_seconds']} s.</p>",
        f"<h2>Verdict: {head}</h2>",
        f"<p>{html.escape(verdict['warning'])}</p>" if verdict["warning"] else "",
        ("<p><b>Named only</b> (<code>--name-only</code>): the parameter is the linear estimate "
         "from the signature, no calibration run was made, so the twin “after” is the "
         "baseline and the gap below is not closed.</p>")
        if e != "none" and not verdict.get("calibrated", True) else "",
        f"<p>TSS of the mean velocity on held-out dynamics: {verdict['tss_before_total']:.4g} "
        f"before, {verdict['tss_after_total']:.4g} after (cm²/s²); χ² {verdict['chi2_before_held_out']:.4g}"
        f" → {verdict['chi2_after_held_out']:.4g}. The noise floor — the TSS a perfect model "
        f"would score, from the run-to-run spread of the baseline and its "
        f"{verdict['method'].get('replicates', 1)} replicate(s) and the scanner's noise — is "
        f"{verdict['tss_noise_floor_total']:.4g} cm²/s²: a gap at the floor cannot shrink "
        "further, whatever the model.</p>",
        _stated_note(verdict.get("stated_model"), verdict.get("chi2_after_calibration_dynamics")),
        "<h2>1. Where they disagree</h2>",
        "<p>χ² per degree of freedom of the standardised residual (measurement − twin) / σ, by "
        "segment, phase of the wave at that segment, observable and slice region; flagged "
        "beyond p &lt; 0.01. σ combines the twin's own chaotic spread (the baseline and its "
        "replicates, runs that differ only in the seed), the scanner's noise and a model-form "
        "floor.</p>",
        _map_figure(states),
        _table(flagged) if len(flagged) else "<p>Nothing flagged.</p>",
        "<h2>2. Which effect</h2>",
        "<p>Each candidate's signature (a simulator run at its probe magnitude minus the "
        "no-effect run of the same seed; a weak one averaged over two such pairs; the MRI "
        "offset analytically) fitted to the residual against the independent replicates on the "
        "calibration dynamics (even-numbered): χ², BIC decrease, likelihood-ratio p, the "
        "signature's signal-to-noise. The evidence is scaled by the residual's dispersion "
        "after every resolved signature fitted at once, "
        f"φ = {verdict.get('dispersion_calibration', 1.0):.3g} (χ²/(n − p), p signatures, at "
        "least 1; after the best single fit alone "
        f"{verdict.get('dispersion_best_fit_calibration') or float('nan'):.3g}).</p>",
        _mirrored_note(verdict.get("mirrored_signatures") or {}),
        _scores_figure(verdict), _table(scores),
        "<h2>3. Calibration with the simulator</h2>",
        _numerics_note(verdict.get("calibration_numerics")),
        f"<pre>{html.escape(str(verdict['calibration']))}</pre>",
        "<h2>4. The gap before and after (held-out dynamics: odd-numbered)</h2>",
        (f"<p>Calibrated on the mean of {verdict['calibration_seeds']} runs per point (the "
         "effect's signal in the data, χ² decrease per observation "
         f"{verdict['effect_signal_to_noise']:.3g}, is weak against the twin's own chaos).</p>")
        if verdict.get("calibration_seeds", 1) > 1 else "",
        (f"<p>“Before” and “after” below are each the mean of {verdict['verification_seeds']} "
         "runs at the same seeds (common random numbers): the held-out TSS of one chaotic run "
         "is a draw of the twin's chaos, not the model's.</p>")
        if verdict.get("verification_seeds", 1) > 1 else "",
        _table(seg), _curves_figure(states, after, before),
        "<h2>5. Anything further?</h2>" if verdict.get("further_effect") else "",
        _further_note(verdict.get("further_effect"), verdict["effect"]),
        "<h2>Method and provenance</h2>",
        f"<pre>{html.escape(str(verdict['method']))}\ncode {html.escape(str(verdict.get('code_version')))}"
        "</pre></body></html>"]
    path.write_text("\n".join(parts))
