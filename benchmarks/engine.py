"""Engine benchmark: cost of the twin at `quick` and `paper` resolution, `paper` vs default
(consistent) numerics side by side, 1 and 2 MPI ranks. Prints JSON to stdout.

Each case is a real `dcmdt simulate` of a short settle + `--wave` seconds of slow wave; the
cost per step is taken from the steady part (thermo steps after settling) so that start-up is
not counted. Medians over `--repeat` runs. Extrapolations:
  wall_s_per_simulated_s     = seconds of wall clock per simulated second
  core_minutes_per_sim_minute = ranks x wall_s_per_simulated_s (per simulated minute)
  quick_60s_slow_wall_s      = 60 s of slow wave (+ the 1.5 s settle) on the case's ranks

    python benchmarks/engine.py                   # all cases (~10 min on 2 cores)
    python benchmarks/engine.py --cases quick     # quick resolution only
    python benchmarks/engine.py --cases rheology  # quick, 2 ranks: Newtonian vs power-law classes
    python benchmarks/engine.py --cases knobs --repeat 3   # quick, 2 ranks: the cost knobs
    python benchmarks/engine.py --cases pairs --repeat 3   # where the pair forces' time goes
    python benchmarks/engine.py --cases target    # issue 2's target, end to end (~4-7 min)
    python benchmarks/engine.py --cases halflist --repeat 3  # half-list density vs stock (~4 min)
    python benchmarks/engine.py --cases drive --repeat 3     # the drive's fix vs addforce (~5 min)
    python benchmarks/engine.py --cases target --set numerics.consistent.h_over_spacing=2.0
                                # a config key changed in the measured runs (quick/paper/target)
    python benchmarks/engine.py --cases paper --numerics consistent   # one numerics set only

The target case makes the run issue 2's target names (60 s of slow wave on `quick`, LOVIS,
fill 0.6, two ranks, the default settling: `quick_60s_wall_s` against 180 s), end to end, and
beside it the machine's speed: the steady cost of 1 s of wave on `quick`, one rank, with the
stock styles, skin 0.25 h and the support 2.4 spacings without the hydrostatic subtraction, as
in the cost table of docs/engine.md 6
(`machine_particle_steps_per_s_per_core`; the table's machine gave 1,585,380), so that figures
from machines of different speed can be compared.

The knobs case measures the two cost settings side by side (medians of interleaved repeats):
the neighbour skin (`numerics.neighbor_skin_over_h`: 0.25 and the default 0.1) and the acoustic
CFL number (`numerics.consistent.cfl`: the default 0.25 and 0.3); docs/engine.md 6a says why
the default takes the skin and not the CFL.

The pairs case splits the pair forces (the largest part of a step) into their sub-styles:
each variant of the default's input is run on one frozen configuration (a settled run's last
checkpoint, the integrators left out, so no list is rebuilt and every variant visits the same
pairs), and the pair time per step of the variants is differenced (`pairs_cost`). With the
compiled drag in use (dcmdt.lammps_plugin) the stock `dpd/ext/tstat` is one more variant.

The halflist case measures the twin's density summation on a half neighbour list (the plugin
style `dcmdt/rhosum`, dcmdt/plugin/pair_dcmdt_rhosum.cpp) against the stock sph/rhosum it
replaces: how far its densities and forces are from the stock style's on a mid-wave restart,
and its cost beside the stock style's (docs/engine.md 6a).

The drive case measures the plugin's segment-drive fix (`dcmdt/drive`,
dcmdt/plugin/fix_dcmdt_drive.cpp) against the `fix addforce` with atom-style variables it
replaces, on a mid-wave restart at quick and paper resolution: whether 500 integrated steps end
in the same forces and densities to the last digit (1 and 2 ranks), and the whole
step's cost side by side (docs/engine.md 6).

The rheology case compares whole-run wall time (LAMMPS set-ups and the Python strain-rate
update between the sub-runs included), measured side by side in one invocation.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))




def run_case(profile: str, numerics: str, ranks: int, wave_s: float, workdir: Path,
             extra: tuple[str, ...] = (), short_settle: bool = True,
             env: dict | None = None) -> dict:
    out = workdir / f"{profile}_{numerics}_{ranks}_{time.time_ns()}"
    cmd = [sys.executable, "-m", "dcmdt.cli", "simulate", "--quiet", "--profile", profile,
           "--numerics", numerics, "--speed", "slow", "--duration", str(wave_s),
           "--ranks", str(ranks), "--out", str(out), *extra]
    if short_settle:            # only the steady cost after it is measured
        cmd += ["--set", "numerics.settle_s=0.3"]
    t0 = time.time()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
    wall_total = time.time() - t0
    meta = json.loads((out / "run.json").read_text()) if (out / "run.json").exists() else {}
    result = {"profile": profile, "numerics": numerics, "ranks": ranks, "extra": list(extra),
              "status": meta.get("status", f"error: {proc.stderr[-300:]}"),
              "wall_s_total": round(wall_total, 1), "run_dir": str(out)}
    if not meta:
        return result
    dt = meta["parameters"]["numerics"]["dt_s"]
    n = meta["geometry"]["total_particles"]
    # steady cost: from the progress lines' step rate is coarse; use the log's loop times
    loops = []
    for log in sorted(out.glob("log*.lammps")):
        for line in log.read_text().splitlines():
            if line.startswith("Loop time of"):
                parts = line.split()
                loops.append((float(parts[3]), int(parts[8])))
    settle_steps = round(meta["parameters"]["numerics"]["settle_s"] / dt)
    # chunks after settling: the last len(chunks) - 3 settle stages - 1 set-up run
    steady = loops[4:] if len(loops) > 4 else loops[1:]
    secs = sum(t for t, _ in steady)
    steps = sum(s for _, s in steady)
    per_step = secs / max(steps, 1)
    result.update(
        status=meta["status"], particles=n, fluid_particles=meta["geometry"]["fluid_particles"],
        dt_s=dt, ms_per_step=round(1e3 * per_step, 3),
        particle_steps_per_s_per_core=round(n / per_step / ranks),
        wall_s_per_simulated_s=round(per_step / dt, 2),
        core_minutes_per_simulated_minute=round(ranks * per_step / dt, 1),
        max_density_deviation=meta.get("max_density_deviation"),
        density_deviation_p999=meta.get("density_deviation_p999"),
        settle_steps=settle_steps,
        run_wall_s_per_simulated_s=meta.get("wall_seconds_per_simulated_second"))
    if profile == "quick":
        result["quick_60s_slow_wall_s"] = round((60.0 + meta["parameters"]["numerics"]["settle_s"])
                                                / dt * per_step, 1)
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--cases", choices=("all", "quick", "paper", "rheology", "knobs", "pairs",
                                        "target", "halflist", "drive"),
                    default="all")
    ap.add_argument("--wave", type=float, default=1.0, help="simulated seconds of wave per case")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--numerics", choices=("both", "paper", "consistent"), default="both",
                    help="the numerics sets of the quick/paper/all cases")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a config key for the measured runs of the quick/paper/all/target "
                         "cases, as `dcmdt simulate --set` (not the target's reference run)")
    args = ap.parse_args()
    sets = tuple(x for item in args.set for x in ("--set", item))
    if args.cases == "rheology":
        rheology_cost(args)
        return
    if args.cases == "knobs":
        knobs_cost(args)
        return
    if args.cases == "pairs":
        pairs_cost(args)
        return
    if args.cases == "target":
        target_cost(sets)
        return
    if args.cases == "halflist":
        halflist_cost(args)
        return
    if args.cases == "drive":
        drive_cost(args)
        return
    profiles = ["quick", "paper"] if args.cases == "all" else [args.cases]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for profile in profiles:
            for numerics in (("paper", "consistent") if args.numerics == "both"
                             else (args.numerics,)):
                for ranks in (1, 2):
                    reps = [run_case(profile, numerics, ranks, args.wave, Path(tmp), extra=sets)
                            for _ in range(args.repeat)]
                    ok = [r for r in reps if r["status"] == "complete"]
                    best = dict(ok[0] if ok else reps[0])
                    if len(ok) > 1:
                        best["ms_per_step"] = statistics.median(r["ms_per_step"] for r in ok)
                    results.append(best)
                    print(json.dumps(best), file=sys.stderr, flush=True)
    ratios = {}
    for profile in profiles:
        by = {(r["numerics"], r["ranks"]): r for r in results if r["profile"] == profile
              and "ms_per_step" in r}
        for ranks in (1, 2):
            if ("paper", ranks) in by and ("consistent", ranks) in by:
                ratios[f"{profile}_consistent_over_paper_cost_per_sim_s_{ranks}rank"] = round(
                    by[("consistent", ranks)]["wall_s_per_simulated_s"]
                    / by[("paper", ranks)]["wall_s_per_simulated_s"], 2)
        if ("consistent", 1) in by and ("consistent", 2) in by:
            ratios[f"{profile}_consistent_speedup_2_ranks"] = round(
                by[("consistent", 1)]["ms_per_step"] / by[("consistent", 2)]["ms_per_step"], 2)
    print(json.dumps({"benchmark": "engine", "wave_s": args.wave, "set": args.set,
                      "cases": results, "ratios": ratios}, indent=2))


DEFAULT_KNOBS = "skin 0.1, CFL 0.25"
KNOBS = {"skin 0.25, CFL 0.25": ("numerics.neighbor_skin_over_h=0.25", "numerics.consistent.cfl=0.25"),
         DEFAULT_KNOBS: ("numerics.neighbor_skin_over_h=0.1", "numerics.consistent.cfl=0.25"),
         "skin 0.1, CFL 0.3": ("numerics.neighbor_skin_over_h=0.1", "numerics.consistent.cfl=0.3")}


def knobs_cost(args) -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):      # interleaved, so that the machine's drift hits all
            for label, sets in KNOBS.items():
                extra = tuple(a for s in sets for a in ("--set", s))
                rows.append({"knobs": label, **run_case("quick", "consistent", 2, args.wave,
                                                        Path(tmp), extra)})
                print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    summary = {}
    for label in KNOBS:
        ok = [r for r in rows if r["knobs"] == label and r["status"] == "complete"]
        if ok:
            summary[label] = {k: statistics.median(r[k] for r in ok) for k in
                              ("dt_s", "ms_per_step", "wall_s_per_simulated_s",
                               "quick_60s_slow_wall_s")}
    base = summary.get(DEFAULT_KNOBS)
    if base:
        for label, s in summary.items():
            s["cost_per_simulated_s_over_default"] = round(
                s["wall_s_per_simulated_s"] / base["wall_s_per_simulated_s"], 3)
    print(json.dumps({"benchmark": "engine_knobs", "wave_s": args.wave, "repeat": args.repeat,
                      "cases": rows, "median": summary}, indent=2))


def _replace(text: str, old: str, new: str) -> str:
    """`text` with `old` replaced; a benchmark that silently measured the unchanged input
    would report a part of the step that it never took out."""
    if old not in text:
        raise SystemExit(f"pairs benchmark: {old!r} not found in the generated input")
    return text.replace(old, new)


def _pair_variants(setup: str, h_m: float) -> dict[str, str]:
    """The default's set-up and the variants the pairs case differences. Each leaves one part
    of the pair forces out (or shrinks the lists, or puts the stock drag back in); none is a
    model anyone should run."""
    lines = setup.splitlines()
    style = next(l for l in lines if l.startswith("pair_style hybrid/overlay"))
    token = " dcmdt/drag " if " dcmdt/drag " in style else " dpd/ext/tstat "
    rhosum = "dcmdt/rhosum" if " dcmdt/rhosum " in style else "sph/rhosum"
    drag = style[style.index(token):]
    no_drag = "\n".join(l for l in lines if token not in l or l == style)
    no_wall = "\n".join(l for l in lines if not re.match(r"pair_coeff 1 [234] ", l))
    wall_styles = style[style.index(" soft "):]
    no_wall = _replace(no_wall, style, style.replace(wall_styles, "")) + "\npair_coeff 1 2*4 none"
    neighbor = next(l for l in lines if l.startswith("neighbor "))
    variants = {
        "all": setup,
        "density_summation_off": _replace(setup, f"{rhosum} 1 ", f"{rhosum} 0 "),
        "drag_off": _replace(no_drag, style, style.replace(drag, "")),
        "wall_coupling_off": no_wall,
        "fluid_momentum_only": _replace(no_wall, f"{rhosum} 1 ", f"{rhosum} 0 "),
        "skin_0.25h": _replace(setup, neighbor, f"neighbor {0.25 * h_m:.6e} bin"),
    }
    if token == " dcmdt/drag ":       # the stock style the plugin replaces (same forces)
        cut = drag.split()[1]
        stock = _replace(setup, drag, f" dpd/ext/tstat 0.0 0.0 {cut} 1")
        variants["stock_drag"] = re.sub(r"dcmdt/drag (\S+) (\S+) (\S+)",
                                        r"dpd/ext/tstat \1 \2 0.0 0.0 \3", stock)
    return variants


def _frozen(setup: str) -> str:
    """`setup` without its integrators: every step visits the same pairs, no list is rebuilt."""
    return re.sub(r"^fix integrate_\w+ .*$", "", setup, flags=re.M)


def _lammps_log(script: str, workdir: Path, name: str, ranks: int = 1) -> str:
    """Run the LAMMPS input `script` (as `name`.lmp in `workdir`) on `ranks`; its log."""
    from dcmdt import lammps_env
    inp, log = workdir / f"{name}.lmp", workdir / f"{name}.log"
    inp.write_text(script)
    proc = subprocess.run(lammps_env.command(str(inp), str(log), ranks), cwd=workdir,
                          env=lammps_env.environment(), capture_output=True, text=True)
    if proc.returncode or not log.exists():
        raise SystemExit(f"benchmark input {name} failed: {proc.stdout[-500:]}")
    return log.read_text()


def _section_ms(log: str, section: str, steps: int) -> float:
    """ms per step of one section (Pair, Neigh, ...) of the last run's timing breakdown."""
    t = re.findall(rf"^{section}\s+\|\s*[\d.e+-]+\s*\|\s*([\d.e+-]+)", log, re.M)
    if not t:
        raise SystemExit(f"benchmark: no {section} time in the LAMMPS log")
    return 1e3 * float(t[-1]) / steps


def _frozen_pair_ms(script: str, workdir: Path, name: str, steps: int) -> float:
    """Pair time per step (LAMMPS' timing breakdown) of `steps` steps without integration."""
    log = _lammps_log(script + f"\nrun 10 post no\nrun {steps}\n", workdir, f"pairs_{name}")
    return _section_ms(log, "Pair", steps)


def pairs_cost(args) -> None:
    """Where the pair forces' time goes, at quick and paper resolution (default numerics,
    one rank): each sub-style's share as the difference of two variants on one frozen
    configuration. The parts overlap in one place: the wall particles' share of the density
    summation is in both `density_summation` and `wall_coupling`."""
    from dcmdt import verification
    steps = {"quick": 1000, "paper": 300}      # ≈ 5 s of pair time per variant and repeat
    out = {"benchmark": "engine_pairs", "repeat": args.repeat, "frozen_steps": steps,
           "profiles": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for profile in ("quick", "paper"):
            run = run_case(profile, "consistent", 1, 0.05, Path(tmp))
            if run["status"] != "complete":
                raise SystemExit(f"pairs benchmark: the {profile} set-up run failed: {run}")
            run_dir = Path(run["run_dir"])
            setup = _frozen(verification.checkpoint_input(run_dir))
            numerics = json.loads((run_dir / "run.json").read_text())["parameters"]["numerics"]
            variants = _pair_variants(setup, numerics["h_m"])
            t = {name: [] for name in variants}       # pair ms per step, one per repeat
            for _ in range(args.repeat):        # interleaved: the machine's drift hits all
                for name, text in variants.items():
                    t[name].append(_frozen_pair_ms(text, run_dir, name, steps[profile]))

            def part(f):          # median over the repeats of a difference within one repeat
                return round(statistics.median(f(i) for i in range(args.repeat)), 3)

            parts = {
                "density_summation": part(lambda i: t["all"][i] - t["density_summation_off"][i]),
                "wall_no_slip_drag": part(lambda i: t["all"][i] - t["drag_off"][i]),
                "wall_no_slip_drag_stock": (part(lambda i: t["stock_drag"][i] - t["drag_off"][i])
                                            if "stock_drag" in t else None),
                "wall_coupling": part(lambda i: t["all"][i] - t["wall_coupling_off"][i]),
                "fluid_momentum": part(lambda i: t["fluid_momentum_only"][i]),
            }
            allp = part(lambda i: t["all"][i])
            out["profiles"][profile] = {
                "particles": run["particles"], "fluid_particles": run["fluid_particles"],
                "dt_s": run["dt_s"], "run_ms_per_step": run["ms_per_step"],
                "pair_ms_per_step_frozen": {k: part(lambda i, k=k: t[k][i]) for k in t},
                "pair_ms_per_step_by_part": parts,
                "share_of_pair": {k: round(v / allp, 3) for k, v in parts.items()
                                  if v is not None},
                "skin_0.25h_pair_over_default": part(lambda i: t["skin_0.25h"][i] / t["all"][i]),
                "default_pair_over_stock_drag": (part(lambda i: t["all"][i] / t["stock_drag"][i])
                                                 if "stock_drag" in t else None),
                "pair_over_run_step": round(allp / run["ms_per_step"], 3),
                "samples_ms": {k: [round(x, 3) for x in v] for k, v in t.items()},
            }
            print(json.dumps(out["profiles"][profile]), file=sys.stderr, flush=True)
    print(json.dumps(out, indent=2))


def _step_ms(script: str, workdir: Path, name: str, steps: int, ranks: int) -> dict:
    """Whole-step and neighbour-build ms per step of `steps` integrated steps."""
    text = _lammps_log(script + f"\nrun 10 post no\nrun {steps}\n", workdir,
                       f"halflist_{name}", ranks)
    loop = float(re.findall(r"Loop time of ([\d.e+-]+) on", text)[-1])
    return {"step": 1e3 * loop / steps, "neigh": _section_ms(text, "Neigh", steps)}


def _force_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest force difference of two `one_force_evaluation` tables / the largest force."""
    return float(np.abs(b[:, 3:] - a[:, 3:]).max() / np.abs(a[:, 3:]).max())


def _mid_wave_runs(benchmark: str, tmp: Path):
    """(profile, set-up run, its directory) at quick and paper resolution, each run through
    1 s of wave at quick (segment 1 contracting) and 0.1 s at paper, so that its last checkpoint
    is mid-wave; on 2 ranks, so that the input balances the decomposition (it does not on 1)."""
    for profile in ("quick", "paper"):
        run = run_case(profile, "consistent", 2, 1.0 if profile == "quick" else 0.1, tmp)
        if run["status"] != "complete":
            raise SystemExit(f"{benchmark} benchmark: the {profile} set-up run failed: {run}")
        yield profile, run, Path(run["run_dir"])


def halflist_cost(args) -> None:
    """The twin's half-list density summation (`dcmdt/rhosum`) against the stock sph/rhosum
    on a mid-wave restart, at quick and paper resolution: first how far its
    densities and forces are from the stock style's (1 and 2 ranks), then the cost, medians of
    `--repeat` interleaved repeats: pair time on the frozen configuration (one rank) and the
    whole integrated step with its neighbour builds (one rank; two ranks at quick)."""
    from dcmdt import lammps_plugin, verification
    steps = {"quick": 2000, "paper": 300}
    out = {"benchmark": "engine_halflist", "repeat": args.repeat, "steps": steps, "profiles": {}}
    if not lammps_plugin.compiled("rhosum"):
        raise SystemExit(f"halflist benchmark: the twin's plugin is not in use: "
                         f"{lammps_plugin.choice()['density_summation']}")
    with tempfile.TemporaryDirectory() as tmp:
        for profile, run, run_dir in _mid_wave_runs("halflist", Path(tmp)):
            half = verification.checkpoint_input(run_dir)
            stock = _replace(half, "dcmdt/rhosum", "sph/rhosum")
            agree, stock_runs = {}, {}
            for ranks in (1, 2):
                a = stock_runs[ranks] = verification.one_force_evaluation(
                    stock, run_dir, f"stock_{ranks}", ranks)
                b = verification.one_force_evaluation(half, run_dir, f"half_{ranks}", ranks)
                fluid = a[:, 1] == 1
                agree[f"{ranks}_ranks"] = {
                    "rho_max_relative_difference": float(np.max(np.abs(b[fluid, 2] / a[fluid, 2] - 1))),
                    "rho_identical_fraction": round(float(np.mean(a[fluid, 2] == b[fluid, 2])), 3),
                    "force_max_difference_over_max_force": _force_difference(a, b)}
            # the scale of a 2-rank difference: the stock style itself on 2 ranks against 1
            # (the decomposition moves coordinates by rounding errors, and the drag's flat
            # weight ends at its cutoff)
            agree["stock_2_ranks_vs_1_rank_force_max_difference_over_max_force"] = (
                _force_difference(stock_runs[1], stock_runs[2]))
            rank_sets = (1, 2) if profile == "quick" else (1,)
            t = {k: [] for k in ["pair_stock", "pair_half"]
                 + [f"{x}_{v}_{r}" for r in rank_sets for x in ("step", "neigh")
                    for v in ("stock", "half")]}
            for _ in range(args.repeat):        # interleaved: the machine's drift hits both
                t["pair_stock"].append(_frozen_pair_ms(_frozen(stock), run_dir, "fs", steps[profile]))
                t["pair_half"].append(_frozen_pair_ms(_frozen(half), run_dir, "fh", steps[profile]))
                for r in rank_sets:
                    for v, text in (("stock", stock), ("half", half)):
                        m = _step_ms(text, run_dir, f"{v}_{r}", steps[profile], r)
                        t[f"step_{v}_{r}"].append(m["step"])
                        t[f"neigh_{v}_{r}"].append(m["neigh"])

            def ratio(k_half, k_stock):
                return round(statistics.median(h / s for h, s in zip(t[k_half], t[k_stock])), 3)

            out["profiles"][profile] = {
                "particles": run["particles"], "fluid_particles": run["fluid_particles"],
                "agreement_with_stock": agree,
                "median_ms_per_step": {k: round(statistics.median(v), 3) for k, v in t.items()},
                "half_over_stock": {"pair_frozen": ratio("pair_half", "pair_stock"),
                                    **{f"{x}_{r}_ranks": ratio(f"{x}_half_{r}", f"{x}_stock_{r}")
                                       for r in rank_sets for x in ("step", "neigh")}},
                "samples_ms": {k: [round(x, 4) for x in v] for k, v in t.items()}}
            print(json.dumps(out["profiles"][profile]), file=sys.stderr, flush=True)
    print(json.dumps(out, indent=2))


def drive_cost(args) -> None:
    """The plugin's segment-drive fix against fix addforce with atom-style variables (the
    stock way to add the stored drive), at quick and paper resolution on a mid-wave restart:
    the same end state after 500 steps (1 and 2 ranks), then the whole step, medians of
    `--repeat` interleaved repeats (one rank; two ranks at quick)."""
    from dcmdt import lammps_plugin, verification
    steps = {"quick": 2000, "paper": 300}
    fix = f"fix drive driven {lammps_plugin.DRIVE} drive_state"
    stock = ("variable fy_now atom f_drive_state[1]\nvariable fz_now atom f_drive_state[2]\n"
             "fix drive driven addforce 0.0 v_fy_now v_fz_now")
    if not lammps_plugin.compiled("drive"):
        raise SystemExit(f"drive benchmark: the plugin's drive is not in use: "
                         f"{lammps_plugin.choice()['segment_drive']}")
    out = {"benchmark": "engine_drive", "repeat": args.repeat, "steps": steps, "profiles": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for profile, run, run_dir in _mid_wave_runs("drive", Path(tmp)):
            inputs = {"fix": verification.checkpoint_input(run_dir)}
            inputs["addforce"] = _replace(inputs["fix"], fix, stock)
            # the forces and densities to the last digit after 500 integrated steps
            same = {f"{r}_ranks": bool(np.array_equal(*(verification.one_force_evaluation(
                        text + "\nrun 500", run_dir, f"end_{v}_{r}", r) for v, text in inputs.items())))
                    for r in (1, 2)}
            rank_sets = (1, 2) if profile == "quick" else (1,)
            t = {f"{v}_{r}": [] for r in rank_sets for v in inputs}
            for _ in range(args.repeat):        # interleaved: the machine's drift hits both
                for r in rank_sets:
                    for v, text in inputs.items():
                        t[f"{v}_{r}"].append(_step_ms(text, run_dir, f"{v}_{r}", steps[profile],
                                                      r)["step"])
            out["profiles"][profile] = {
                "particles": run["particles"], "end_state_identical_after_500_steps": same,
                "median_step_ms": {k: round(statistics.median(v), 3) for k, v in t.items()},
                "fix_over_addforce": {f"step_{r}_ranks": round(statistics.median(
                    a / b for a, b in zip(t[f"fix_{r}"], t[f"addforce_{r}"])), 3)
                    for r in rank_sets},
                "samples_ms": {k: [round(x, 4) for x in v] for k, v in t.items()}}
            print(json.dumps(out["profiles"][profile]), file=sys.stderr, flush=True)
    print(json.dumps(out, indent=2))


def target_cost(sets: tuple[str, ...] = ()) -> None:
    """Issue 2's quick target end to end, and the machine's speed beside it; `sets`: the
    target run's `--set` arguments (the reference run keeps the table's settings)."""
    from dcmdt import lammps_plugin
    target_s = 180.0
    with tempfile.TemporaryDirectory() as tmp:
        # the machine's speed with the stock styles, the skin 0.25 h and the support 2.4
        # spacings without the hydrostatic subtraction, as the table was measured (the
        # subtraction exists in the plugin only)
        ref = run_case("quick", "consistent", 1, 1.0, Path(tmp),
                       extra=("--set", "numerics.neighbor_skin_over_h=0.25",
                              "--set", "numerics.consistent.h_over_spacing=2.4",
                              "--set", "numerics.consistent.hydrostatic_subtraction=false"),
                       env={**os.environ, lammps_plugin.SWITCH: "none"})
        run = run_case("quick", "consistent", 2, 60.0, Path(tmp),
                       extra=("--fluid", "LOVIS", "--fill", "0.6", *sets), short_settle=False)
        if run["status"] != "complete" or ref["status"] != "complete":
            raise SystemExit(f"target benchmark: a run failed: {run['status']} / {ref['status']}")
        meta = json.loads((Path(run["run_dir"]) / "run.json").read_text())
    out = {"benchmark": "engine_target", "target_s": target_s, "set": list(sets[1::2]),
           "quick_60s_wall_s": run["wall_s_total"], "met": run["wall_s_total"] <= target_s,
           "quick_60s_run_wall_seconds": meta["wall_seconds"],
           "quick_60s_particle_steps_per_s": meta["particle_steps_per_second"],
           "max_density_deviation": meta["max_density_deviation"],
           "leaked_particles": meta["leaked_particles"], "wall_drag": meta["wall_drag"],
           "density_summation": meta["density_summation"],
           # the cost table's "quick, consistent, 1 rank" figure, here and where it was measured
           "machine_particle_steps_per_s_per_core": ref["particle_steps_per_s_per_core"],
           "cost_table_particle_steps_per_s_per_core": 1_585_380}
    print(json.dumps(out, indent=2))


def rheology_cost(args) -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            for extra in ((), ("--effect", "rheology=power_law")):
                rows.append(run_case("quick", "consistent", 2, args.wave, Path(tmp), extra))
                print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    med = {}
    for label, extra in (("newtonian", []), ("power_law", ["--effect", "rheology=power_law"])):
        vals = [r["run_wall_s_per_simulated_s"] for r in rows
                if r["extra"] == extra and r["status"] == "complete"]
        med[label] = statistics.median(vals) if vals else None
    ratio = (round(med["power_law"] / med["newtonian"], 2)
             if med["power_law"] and med["newtonian"] else None)
    print(json.dumps({"benchmark": "engine_rheology", "wave_s": args.wave, "cases": rows,
                      "median_run_wall_s_per_simulated_s": med,
                      "power_law_over_newtonian": ratio}, indent=2))


if __name__ == "__main__":
    main()
