"""The report's channel section (issue 7): the sweep's runs against the paper's Figures 4, 9,
11-13 and its stated ranges, with every deviation from the paper said and what it changes."""
from __future__ import annotations

import html
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..report import REFERENCE, _png, _table, write_page

MODES = {"pouring": ("o", "tab:blue"), "effective surfing": ("^", "tab:green"),
         "ineffective surfing": ("v", "tab:red")}

DEVIATIONS = [
    ("Resolution", "1 mm particle spacing (the paper 0.25 mm; 16x fewer particles), kernel "
     "support 2.4 spacings (the paper h = spacing, which holds no neighbour); a run of 6 waves "
     "costs minutes on one core instead of the paper's 48 h on four."),
    ("Viscosity range", "nu >= 2e-5 m^2/s: at 1 mm spacing nu = 1e-5 goes unstable (velocities "
     "grew to 0.85 m/s within 0.2 s after settling; measured); the paper reaches 0.5e-6, where "
     "its effective surfing lives. The mismatched tracer is 1e-5 in 5e-4 (ratio 50; the "
     "paper's 1e-6 in 5e-4, ratio 500)."),
    ("Speed of sound", "c0 = 5 m/s (the paper 1 m/s, which compresses the fluid by g L / c0^2 "
     "under gravity: 8 % at L = 0.81 cm, 11 % at 1.11 cm, 15 % at 1.57 cm; ours 0.3-0.6 %)."),
    ("Membrane", "bond energy 1e-2 J (the paper's 1e-4 J leaks at 1 mm: a quarter of the fluid "
     "in one wave), a 400 N/m tether to the relaxed shape, repulsion sized to 10x the column's "
     "pressure with range 1.5 spacings (the paper's K = 1e-10 J holds a tenth of a particle's "
     "weight at its resolution); pockets are raised-cosine dips of depth 4 mm."),
    ("Wave", "the table's +-1 states are forces blended over each sub-period by a smoothstep "
     "(a step of the full force tore the membrane); the uplift is calibrated (530 N/m per m of "
     "uplift), reported per run."),
    ("Waves per run", "6 in the reduced sweep (the paper 10); u_F's window search needs 5."),
    ("Froude number", "Fr = V_w / sqrt(g h) as the paper's eq. 4 defines it; the paper's stated "
     "range 0.023-0.15 does not follow from its own V_w 4.3-26.1 cm/s and h ~ 1 cm (0.14-0.84), "
     "so ours is set beside it for reference only."),
]


def _re_figure(rows: list[dict], re_range: list[float]) -> str:
    re_range = [float(v) for v in re_range]
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    for r in rows:
        for k, g in r["tracer_groups"].items():
            if g["Re"] <= 0 or g["Re_P"] <= 0:
                continue
            marker, colour = MODES[g["mode"]]
            ax.scatter(g["Re_P"], g["Re"], marker=marker, color=colour,
                       facecolors=colour if k == "0" else "none", s=36)
    lo = min([g["Re_P"] for r in rows for g in r["tracer_groups"].values() if g["Re_P"] > 0]
             + [re_range[0]])
    hi = max([g["Re"] for r in rows for g in r["tracer_groups"].values()] + [re_range[1]])
    xs = np.array([lo / 2, hi * 2])
    ax.plot(xs, xs, "k-", lw=0.8, label="Re = Re_P (pouring)")
    ax.axhline(1, color="grey", ls=":", lw=0.8)
    ax.axhspan(*re_range, color="0.9", zorder=0, label=f"paper's Re range {re_range}")
    for m, (marker, colour) in MODES.items():
        ax.scatter([], [], marker=marker, color=colour, label=m)
    ax.set(xscale="log", yscale="log", xlabel="Re_P = b u_P / nu  (-)",
           ylabel="Re = b u_F / nu  (-)", title="cf. the paper's Figure 9 (filled: pocket 0, "
           "open: pocket 5)")
    ax.legend(fontsize=7, loc="upper left")
    return _png(fig)


def _front_figure(rows: list[dict], pairs: list[dict], title: str, a: str, b: str) -> str:
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    by_name = {r["name"]: r for r in rows}
    for p in pairs:
        for key, ls in ((a, "-"), (b, "--")):
            g = by_name[p[key]]["tracer_groups"][str(p["pocket"])]
            ax.plot(g["x_F_m"]["t_s"], np.array(g["x_F_m"]["x_F_m"]) * 100, ls,
                    label=f"{p[key]} (pocket {p['pocket']})")
    ax.set(xlabel="time after the first wave's start (s)", ylabel="x_F (cm)", title=title)
    ax.legend(fontsize=6)
    return _png(fig)


def _pet_figure(rows: list[dict]) -> str:
    fig, ax = plt.subplots(figsize=(6.0, 3.2))
    for r in rows[:4]:
        g = r["tracer_groups"].get("0")
        if g and g["pet_profile_last_wave"]:
            ax.plot(range(len(g["pet_profile_last_wave"])), g["pet_profile_last_wave"], "o-",
                    ms=3, label=r["name"])
    ax.set(xlabel="pocket", ylabel="tracer fraction after the last wave (-)",
           title="PET-like profile of pocket 0's tracers (cf. the paper's Figure 4)")
    ax.legend(fontsize=6)
    return _png(fig)


def _table_rows(rows: list[dict]) -> pd.DataFrame:
    out = []
    for r in rows:
        for k, g in r["tracer_groups"].items():
            out.append({"run": r["name"], "pocket": int(k), "uplift cm": r["uplift_m"] * 100,
                        "alpha": g["alpha"], "u_F mm/s": g["u_F_m_s"] * 1e3,
                        "u_P mm/s": g["u_P_m_s"] * 1e3, "u_S mm/s": g["u_S_m_s"] * 1e3,
                        "u_F/u_P": g["u_F_m_s"] / g["u_P_m_s"] if g["u_P_m_s"] else np.nan,
                        "Re": g["Re"], "Re_P": g["Re_P"], "Ga": g["Ga"], "Fr": g["Fr"],
                        "Lambda": g["Lambda"], "mode": g["mode"],
                        "fit waves": f"{g['fit_waves_used']}/{g['fit_waves_total']}",
                        "max compression": r["max_compression"],
                        "share > 5 %": r.get("max_compressed_fraction"),
                        "overflow": r["deleted_overflow"],
                        "wall s": r["wall_seconds"]})
    return pd.DataFrame(out)


def _findings_text(f: dict, paper: dict) -> list[str]:
    hi, lo = f["Re_above_1"], f["Re_below_1"]
    out = []
    if hi["runs"]:
        out.append(f"Re > 1 ({hi['runs']} runs, pocket 0): u_F / u_P from "
                   f"{hi['u_F_over_u_P_min']:.2f} to {hi['u_F_over_u_P_max']:.2f} (median "
                   f"{hi['u_F_over_u_P_median']:.2f}); the paper: u_P approximates u_F for Re > 1.")
    else:
        out.append("No run reaches Re > 1 on this sweep: the paper's claim that u_P approximates "
                   "u_F there is not tested here (our viscosity floor, see below).")
    if lo["runs_with_alpha_above_0"]:
        out.append(f"Re <= 1 ({lo['runs']} runs, {lo['runs_with_alpha_above_0']} with alpha > 0): "
                   f"u_F / u_P from {lo['u_F_over_u_P_min']:.2f} to "
                   f"{lo['u_F_over_u_P_max']:.2f} (median {lo['u_F_over_u_P_median']:.2f}); "
                   f"u_F < u_P in {lo['runs_with_u_F_below_u_P']} of them (the paper: u_F "
                   "gradually below u_P for Re < 1, ineffective surfing).")
    out.append("Modes (pocket 0): " + ", ".join(f"{m} {n}" for m, n in f["modes"].items())
               + f". The paper's typical alpha is {paper['results']['alpha_typical']}.")
    for c in f["old_vs_new_wave"]:
        out.append(f"Old vs new wave, pocket {c['pocket']} ({c['old']} / {c['new']}): u_F "
                   f"{c['u_F_old_m_s'] * 1e3:.2f} vs {c['u_F_new_m_s'] * 1e3:.2f} mm/s, tracers "
                   f"out of their pocket {c['left_old']:.0%} vs {c['left_new']:.0%} (the paper: "
                   + ("little difference for pocket 0)." if c["pocket"] == 0 else
                      "about ten times more leave pocket 5 with the new wave)."))
    for c in f["tracer_viscosity"]:
        slower = c["u_F_mismatched_m_s"] < c["u_F_matched_m_s"]
        out.append(f"Tracer viscosity ({c['matched']} / {c['mismatched']}): u_F "
                   f"{c['u_F_matched_m_s'] * 1e3:.2f} matched vs "
                   f"{c['u_F_mismatched_m_s'] * 1e3:.2f} mm/s mismatched — the less viscous tracer "
                   + ("propagates slower, as the paper finds (segregation hinders mixing)."
                      if slower else "does not propagate slower here, unlike the paper (our "
                      f"viscosity ratio is {c['viscosity_ratio']:.3g}, the paper's 500; see the "
                      "deviations)."))
    return out


def build(out_html: Path, rows: list[dict], findings: dict, profile: str,
          config_hash: str) -> None:
    import yaml
    paper = yaml.safe_load(REFERENCE.read_text())["alexiadis_channel"]
    sw = paper["sweep"]
    groups = [g for r in rows for g in r["tracer_groups"].values()]
    ranges = [("Re", "Re", [g["Re"] for g in groups]), ("Ga", "Ga", [g["Ga"] for g in groups]),
              ("Lambda", "Lambda", [g["Lambda"] for g in groups]),
              ("Fr", "Fr", [g["Fr"] for g in groups]),
              ("nu (m^2/s)", "nu_m2_s", [r["nu_m2_s"] for r in rows]),
              ("V_w (cm/s)", "wave_speed_cm_s", [r["wave_speed_m_s"] * 100 for r in rows]),
              ("L (cm)", "level_L_cm", [r["level_m"] * 100 for r in rows]),
              ("h (cm)", "uplift_h_cm", [r["uplift_m"] * 100 for r in rows])]
    ours = pd.DataFrame([{"quantity": q,
                          "paper (Alexiadis)": f"{float(sw[k][0]):g} – {float(sw[k][1]):g}",
                          "ours": f"{min(v):.3g} – {max(v):.3g}"} for q, k, v in ranges])
    undrawn = [f"{r['name']} (pocket {k})" for r in rows for k, g in r["tracer_groups"].items()
               if g["Re"] <= 0 or g["Re_P"] <= 0]
    comp = [r["max_compression"] for r in rows if r["max_compression"] is not None]
    share = [r["max_compressed_fraction"] for r in rows if r.get("max_compressed_fraction")
             is not None]
    parts = [f"<h1>dcmdt — the 2D partially filled channel, profile <code>{html.escape(profile)}"
             "</code></h1>",
             "<p>Alexiadis et al.'s channel of ten haustral pockets (b = 2 cm), the three-layer "
             "membrane driven by the wave tables, overflow counted in pocket N + 1, tracers of "
             f"pockets 0 and 5; {len(rows)} runs. Back to the <a href='report.html'>validation "
             "report</a>.</p>",
             "<h2>Findings</h2><ul>" + "".join(f"<li>{html.escape(t)}</li>"
                                               for t in _findings_text(findings, paper)) + "</ul>",
             "<h2>The paper's ranges beside ours</h2>" + _table(ours),
             "<h2>Re against Re_P</h2>" + _re_figure(rows, sw["Re"])
             + f"<p>Not drawn (u_F ≤ 0 or alpha = 0: the tracers carried back, or none left "
             f"their pocket): {', '.join(undrawn) or 'none'}.</p>"]
    if findings["old_vs_new_wave"]:
        parts.append("<h2>Old against new wave (cf. Figures 11, 12)</h2>" + _front_figure(
            rows, findings["old_vs_new_wave"], "front penetration: old (solid) vs new (dashed)",
            "old", "new"))
    if findings["tracer_viscosity"]:
        parts.append("<h2>Tracer viscosity (cf. Figure 13)</h2>" + _front_figure(
            rows, findings["tracer_viscosity"], "matched (solid) vs less viscous tracer (dashed)",
            "matched", "mismatched"))
    parts.append("<h2>PET-like profiles</h2>" + _pet_figure(rows))
    parts.append("<h2>Every run</h2><p>alpha per haustrum period from pocket-0 (or -5) "
                 "tracers left after each wave; u_F from the initial linear part (fit window: "
                 "waves used / run); u_P = alpha/(1 − alpha) V_w/(N + 1), u_S = alpha V_w; "
                 "mode: pouring when u_F is within a factor 1.5 of u_P, otherwise effective "
                 "surfing for Re > 1, ineffective for Re ≤ 1.</p>" + _table(_table_rows(rows)))
    parts.append("<h2>Density and the paper's c0</h2><p>Most compressed particle after "
                 f"settling over the sweep: {max(comp):.1%} (a squeeze at the weir as the last "
                 "pocket lifts; bound <code>channel.run.density_bound</code>); the largest share "
                 f"of the fluid compressed by more than 5 %: {max(share, default=0):.1%} (bound "
                 "<code>channel.run.compressed_fraction_bound</code>). Hydrostatic compression "
                 "g L / c0<sup>2</sup>: ours (c0 = 5 m/s) "
                 + ", ".join(f"{L:g} cm {9.81 * L / 100 / 25:.1%}" for L in sorted(
                     {r['level_m'] * 100 for r in rows})) + "; the paper's c0 = 1 m/s: "
                 + ", ".join(f"{L:g} cm {9.81 * L / 100:.1%}" for L in sorted(
                     {r['level_m'] * 100 for r in rows})) + ".</p>")
    parts.append("<h2>Where we deviate from the paper</h2><ul>" + "".join(
        f"<li><b>{html.escape(k)}.</b> {html.escape(v)}</li>" for k, v in DEVIATIONS) + "</ul>")
    prov = {(r["config_hash"], r["code_version"], r["lammps_version"]) for r in rows}
    parts.append(f"<h2>Provenance</h2><p>channel config hash <code>{config_hash}</code>; runs made "
                 "by " + "; ".join(f"config {c}, code {(v or '')[:12]}, LAMMPS {lv}"
                                  for c, v, lv in sorted(prov, key=str)) + ".</p>")
    write_page(out_html, f"dcmdt channel {profile}", parts)
