"""Command line: `dcmdt geometry`, `simulate`, `synth`, `observe`, `metrics`.

Every argument is validated (and merged into the validated config) before LAMMPS starts; a bad
value stops with a message naming the argument, the value and what is allowed.
"""
from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
from pathlib import Path

from . import geometry as geo
from .config import (PROFILES, ConfigError, config_hash, load_config,
                     merge_overrides as _merge, motility_preset, resolve,
                     with_sets)
from .effects import effect_override


def _positive_float(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"value {text!r}; allowed: a number > 0")
        if not math.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"value {text!r}; allowed: a number > 0")
        return value
    return parse


def _fill(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (0.0 < value < 1.0):
        raise argparse.ArgumentTypeError(f"value {text!r}; allowed: a fraction "
                                         "of the lumen cross-section in (0, 1), e.g. 0.6 or 0.8")
    return value


def _ranks(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"value {text!r}; allowed: an integer >= 1")
    return value


def _segments(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        values = ()
    if not values or min(values) < 1 or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"value {text!r}; allowed: distinct segment numbers "
                                         ">= 1, comma-separated, e.g. 2,6,10")
    return values


def _condition(text: str) -> dict:
    parts = dict(p.split("=", 1) for p in text.split(",") if "=" in p)
    allowed = ("allowed: speed=slow|fast,fluid=LOVIS|HIVIS,fill=FRACTION, e.g. "
               "speed=slow,fluid=LOVIS,fill=0.6")
    if set(parts) != {"speed", "fluid", "fill"}:
        raise argparse.ArgumentTypeError(f"value {text!r}; {allowed}")
    if parts["speed"] not in ("slow", "fast") or parts["fluid"] not in ("LOVIS", "HIVIS"):
        raise argparse.ArgumentTypeError(f"value {text!r}; {allowed}")
    return {"speed": parts["speed"], "fluid": parts["fluid"], "fill": _fill(parts["fill"])}


def _import_dicom(args) -> int:
    from . import dicom_io
    cfg = load_config(args.profile)
    p = resolve(cfg)
    speeds = cfg["motility"]["speed_m_s"]
    condition = {**args.condition,
                 "speed_cm_s": round(speeds[args.condition["speed"]] * 100, 6)}
    centres = {k: p.geometry.segment_centre_x_m(k) for k in range(1, p.geometry.segments + 1)}
    if args.segments and len(args.segments) != len(args.series):
        raise ConfigError(f"argument --segments has value {','.join(map(str, args.segments))}; "
                          f"allowed: one segment per SERIES_DIR ({len(args.series)})")
    if args.out.exists() and any(args.out.iterdir()):
        raise ConfigError(f"argument '--out' has value '{args.out}', which is not empty; "
                          "allowed: a new directory")
    out = dicom_io.import_series(args.series, condition, args.out,
                                 list(args.segments) if args.segments else None, centres,
                                 args.venc)
    from .measured import load
    data = load(out)
    print(json.dumps({"data_set": str(out), "segments": sorted(data.slices),
                      "dynamics": len(data.dynamic_times_s),
                      "venc_cm_s": data.protocol["venc_cm_s"],
                      "venc_source": data.manifest["provenance"]["venc_source"]}))
    return 0


def _names(text: str) -> tuple[str, ...]:
    values = tuple(v.strip() for v in text.split(",") if v.strip())
    if not values or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"value {text!r}; allowed: distinct candidate names, "
                                         "comma-separated, e.g. timing_offset_s,tilt_deg")
    return values


def _pockets(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        values = ()
    if not values or min(values) < 0 or len(set(values)) != len(values) or len(values) > 2:
        raise argparse.ArgumentTypeError(f"value {text!r}; allowed: one or two distinct pocket "
                                         "numbers >= 0, comma-separated, e.g. 0 or 0,5")
    return values


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # exit 2 with the message alone (no usage dump)
        self.exit(2, f"dcmdt: error: {message}\n")


def _speed_override(speed: str) -> dict:
    """--speed: a named wave of the config (slow, fast) or a wave speed in cm/s."""
    try:
        value = float(speed)
    except ValueError:
        return {"run": {"speed": speed}}
    if not math.isfinite(value) or value <= 0:
        raise ConfigError(f"argument --speed has value {speed!r}; allowed: slow, fast or a wave "
                          "speed in cm/s > 0")
    name = f"{value:g}cm_s"
    return {"run": {"speed": name}, "motility": {"speed_m_s": {name: value / 100.0}}}


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="dcmdt", description="Digital twin of the Dynamic Colon Model")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    g = sub.add_parser("geometry", help="particle counts and fluid volume of a profile")
    g.add_argument("--profile", choices=PROFILES, default="quick")
    g.add_argument("--fill", type=_fill, default=0.6)
    g.add_argument("--json", action="store_true", help="print JSON")
    g.add_argument("--effect", action="append", default=[], metavar="NAME=VALUE",
                   help="a model extension (fill_error, adaptive_tone, tilt_deg change the fill)")

    s = sub.add_parser("simulate", help="run the twin in LAMMPS")
    s.add_argument("--profile", choices=PROFILES, default="quick")
    s.add_argument("--speed", default="slow", help="slow, fast or a wave speed in cm/s")
    s.add_argument("--fluid", choices=("LOVIS", "HIVIS"), default="LOVIS")
    s.add_argument("--fill", type=_fill, default=0.6)
    s.add_argument("--numerics", choices=("consistent", "paper"), default=None,
                   help="numerics set (default: the profile's)")
    s.add_argument("--duration", type=_positive_float("--duration"), default=None,
                   help="simulated seconds after the settling phase (default: the profile's)")
    s.add_argument("--ranks", type=_ranks, default=1, help="MPI ranks")
    s.add_argument("--resume", action="store_true", help="continue an interrupted run in --out")
    s.add_argument("--out", required=True, type=Path)
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key, e.g. --set numerics.paper.c0_m_s=0.3 "
                        "(validated like the config file)")
    s.add_argument("--effect", action="append", default=[], metavar="NAME=VALUE",
                   help="switch on a model extension, e.g. --effect tilt_deg=10, "
                        "--effect rheology=power_law --effect rheology.n=0.8 (dcmdt/effects.py)")
    s.add_argument("--motility", default=None, metavar="NAME",
                   help="a motility pattern of config/motility/ (retrograde, repeated, haps)")
    s.add_argument("--quiet", action="store_true")

    o = sub.add_parser("observe", help="a run seen by the synthetic PC-MRI scanner, written as "
                                       "a measured data set")
    o.add_argument("--run", required=True, type=Path, help="a complete run directory")
    o.add_argument("--out", required=True, type=Path, help="the data set directory to write")
    o.add_argument("--seed", type=int, default=None, help="noise seed (default: the run's seed)")
    o.add_argument("--no-noise", action="store_true", help="noise-free (the twin degraded to "
                                                           "scanner resolution)")
    o.add_argument("--background-offset", type=float, default=0.0, metavar="CM_S",
                   help="background phase offset in cm/s (default 0)")
    o.add_argument("--dynamics", type=_ranks, default=None, help="number of 2 s dynamics "
                                                                 "(default 30)")
    o.add_argument("--segments", type=_segments, default=None,
                   help="slice positions, comma-separated segment numbers (default 2,6,10)")

    sy = sub.add_parser("synth", help="a measured data set from a truth model (the twin with "
                                      "effects on) through the PC-MRI forward model")
    sy.add_argument("--profile", choices=PROFILES, default="quick")
    sy.add_argument("--speed", default=None, help="slow or fast (default: both design levels)")
    sy.add_argument("--fluid", choices=("LOVIS", "HIVIS"), default=None,
                    help="default: both design levels")
    sy.add_argument("--fill", type=_fill, default=None, help="default: both design levels")
    sy.add_argument("--effect", action="append", default=[], metavar="NAME=VALUE",
                    help="a model extension of `simulate --effect` (repeatable; none: the "
                         "baseline), or mri_background_offset=CM_S (a scanner artefact)")
    sy.add_argument("--seed", type=int, default=None,
                    help="seeds the truth run's start (run.seed) and the scanner noise (seed + "
                         "design index); default: the config's run.seed and workflow.noise_seed")
    sy.add_argument("--duration", type=_positive_float("--duration"), default=None,
                    help="simulated seconds after settling (default: workflow.duration_s)")
    sy.add_argument("--segments", type=_segments, default=None,
                    help="slice positions (default: workflow.slices)")
    sy.add_argument("--dynamic-s", type=_positive_float("--dynamic-s"), default=None,
                    help="duration of one dynamic in s (default: the protocol's 2 s)")
    sy.add_argument("--dynamics", type=_ranks, default=None,
                    help="number of dynamics (default: as many as the run holds, at most 30)")
    sy.add_argument("--ranks", type=_ranks, default=1, help="MPI ranks per truth run")
    sy.add_argument("--runs", type=Path, default=None,
                    help="where the truth runs go (default: OUT/truth_runs)")
    sy.add_argument("--out", required=True, type=Path, help="the data set directory to write")
    sy.add_argument("--quiet", action="store_true")

    dv = sub.add_parser("discover", help="find the missing effect behind a measurement's "
                                         "disagreement with the twin, calibrate it, verify")
    dv.add_argument("--measured", required=True, type=Path,
                    help="a measured data set, or a directory of them (one per condition)")
    dv.add_argument("--profile", choices=PROFILES, default="quick")
    dv.add_argument("--out", required=True, type=Path)
    dv.add_argument("--runs", type=Path, default=None,
                    help="simulation directory (default OUT/runs); complete runs there are "
                         "reused, e.g. the signatures shared by data sets of one condition")
    dv.add_argument("--jobs", type=_ranks, default=None,
                    help="simulations side by side (default: 2, or 1 on one core)")
    dv.add_argument("--candidates", type=_names, default=None, metavar="NAME,NAME",
                    help="only these candidates of the config's library (default: all eight); "
                         "each costs its signature runs")
    dv.add_argument("--name-only", action="store_true",
                    help="name the effect from the signature runs and stop: no calibration "
                         "run (the parameter is the linear estimate; 'after' is the baseline)")
    dv.add_argument("--quiet", action="store_true")

    mt = sub.add_parser("metrics", help="flow metrics (SPEC 3) of a run or a measured data set")
    src = mt.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", type=Path, help="a complete run directory: twin resolution and "
                                              "the twin degraded to the scanner's")
    src.add_argument("--measured", type=Path, help="a measured data set directory")
    mt.add_argument("--out", required=True, type=Path)
    mt.add_argument("--segments", type=_segments, default=None,
                    help="slices of a run, comma-separated segment numbers (default 2,6,10)")
    mt.add_argument("--shear-convention", choices=("central", "paper"), default="central",
                    help="central: dv = (v[i+1] - v[i-1]) / 2L (correct, default); paper: / L "
                         "(the paper's eqs. 16-17)")
    ch = sub.add_parser("channel", help="the 2D partially filled channel (Alexiadis): one run "
                                        "and its tracer analysis")
    ch.add_argument("--profile", default="quick", choices=PROFILES)
    ch.add_argument("--nu", type=_positive_float("--nu"), default=None,
                    help="kinematic viscosity in m^2/s (default: the profile's)")
    ch.add_argument("--level", type=_positive_float("--level"), default=None,
                    help="fluid level L above the pocket bottom in m")
    ch.add_argument("--uplift", type=_positive_float("--uplift"), default=None,
                    help="target membrane uplift h in m")
    ch.add_argument("--wave-speed", type=_positive_float("--wave-speed"), default=None,
                    help="V_w in m/s")
    ch.add_argument("--wave", choices=("old", "new"), default=None,
                    help="old: Table 1 (the experiments'), new: Table 3 (5 sub-period hold)")
    ch.add_argument("--waves", type=_positive_float("--waves"), default=None)
    ch.add_argument("--tracers", type=_pockets, default=None,
                    help="pockets whose fluid is traced, e.g. 0 or 0,5")
    ch.add_argument("--tracer-nu", type=_positive_float("--tracer-nu"), default=None,
                    help="the tracers' own kinematic viscosity in m^2/s")
    ch.add_argument("--ranks", type=_ranks, default=1, help="MPI ranks")
    ch.add_argument("--out", required=True, type=Path)
    ch.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key, e.g. --set channel.physics.c0_m_s=8")
    ch.add_argument("--quiet", action="store_true")
    ch.add_argument("--reuse", action="store_true",
                    help="the workflow's: keep a complete run of this config in --out (analyse "
                         "it again); discard anything else there and run afresh")
    di = sub.add_parser("import-dicom", help="PC-MRI DICOM series (one directory per slice) "
                                            "-> a measured data set")
    di.add_argument("series", nargs="+", type=Path, metavar="SERIES_DIR",
                    help="a slice's phase and magnitude images (classic or enhanced MR objects)")
    di.add_argument("--condition", required=True, type=_condition,
                    help="the run's design point, e.g. speed=slow,fluid=LOVIS,fill=0.6")
    di.add_argument("--out", required=True, type=Path)
    di.add_argument("--venc", type=_positive_float("--venc"), default=None,
                    help="VENC in cm/s where the files lack (0018,9217) (a vendor's private tag)")
    di.add_argument("--segments", type=_segments, default=None,
                    help="the segment of each SERIES_DIR in order (default: the segment whose "
                         "centre is nearest the slice's x position)")
    di.add_argument("--profile", default="quick", choices=PROFILES,
                    help="whose geometry places the segments and names the wave speeds")
    return parser


def _channel(args) -> int:
    from .channel.run import analyse, reusable, run_channel
    from .channel.setup import channel_run, run_config
    from .runner import SimulationUnstable
    run: dict = {}
    for key, val in (("nu_m2_s", args.nu), ("level_m", args.level), ("uplift_m", args.uplift),
                     ("wave_speed_m_s", args.wave_speed), ("wave", args.wave),
                     ("waves", args.waves), ("tracer_nu_m2_s", args.tracer_nu),
                     ("tracer_pockets", [k for k in args.tracers] if args.tracers else None)):
        if val is not None:
            run[key] = val
    cfg = load_config(args.profile, with_sets({"channel": {"run": run}}, args.set))
    r = channel_run(cfg)
    keep, action = (reusable(args.out, config_hash(run_config(cfg))) if args.reuse
                    else (False, "started"))
    print(f"dcmdt channel: run {args.out}: {action}", file=sys.stderr)
    try:
        status = (json.loads((args.out / "run.json").read_text()) if keep else
                  run_channel(r, args.out, ranks=args.ranks, quiet=args.quiet,
                              config=run_config(cfg)))
    except SimulationUnstable as exc:
        print(f"dcmdt: simulation stopped: {exc}", file=sys.stderr)
        return 3
    m = analyse(args.out)
    print(json.dumps({"status": status["status"], "uplift_m": status["uplift_m"],
                      "deleted_overflow": status["deleted_overflow"],
                      "wall_seconds": status["wall_seconds"],
                      "tracer_groups": {k: {q: v[q] for q in ("u_F_m_s", "alpha", "u_P_m_s",
                                                               "Re", "mode")}
                                        for k, v in m["tracer_groups"].items()}}))
    return 0


def _interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # SIGTERM (a cluster's time limit, `kill`) as Ctrl-C, in whatever a command is waiting on:
    # a discovery's main thread waits on runs in worker threads, which it then stops and records
    # as interrupted (dcmdt.lammps_env.stop_all); Python's default ended the process at once,
    # its runs left marked running
    if threading.current_thread() is not threading.main_thread():   # signals reach the main only
        return _main(args)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        return _main(args)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(args) -> int:
    try:
        if args.command == "synth":
            from . import synth
            chosen = synth.conditions(args.profile, args.speed, args.fluid, args.fill)
            jobs = synth.plan(args.profile, chosen, args.effect, args.seed, args.duration,
                              args.segments, args.dynamic_s, args.dynamics)
            from .runner import SimulationUnstable
            try:
                truth = synth.synthesize(jobs, args.out, args.effect, args.seed, args.ranks,
                                         args.quiet, args.runs)
            except SimulationUnstable as exc:
                print(f"dcmdt: truth simulation stopped: {exc}", file=sys.stderr)
                return 3
            print(json.dumps({"data_sets": {c: str(args.out / v["data_set"])
                                            for c, v in truth["conditions"].items()},
                              "truth": str(args.out / "truth.json")}))
            return 0
        if args.command == "discover":
            from . import discovery, measured
            from .runner import SimulationUnstable
            try:
                v = discovery.discover(args.measured, args.profile, args.out, args.jobs,
                                       quiet=args.quiet,
                                       log=lambda m: print(m, file=sys.stderr, flush=True),
                                       runs=args.runs, calibrate=not args.name_only,
                                       library=args.candidates)
            except measured.MeasuredDataError as exc:
                print(f"dcmdt: error: {exc}", file=sys.stderr)
                return 2
            except SimulationUnstable as exc:
                print(f"dcmdt: simulation stopped: {exc}", file=sys.stderr)
                return 3
            print(json.dumps({k: v[k] for k in ("effect", "parameters", "calibrated", "warning",
                                                 "tss_before_total", "tss_after_total",
                                                 "wall_seconds")}
                             | {"verdict": str(args.out / "verdict.json"),
                                "simulator_runs": v["simulator_runs"]["total"]}))
            return 0
        if args.command == "channel":
            return _channel(args)
        if args.command == "import-dicom":
            return _import_dicom(args)
        if args.command in ("observe", "metrics"):
            from .analysis import run_command
            return run_command(args)
        if args.command == "geometry":
            overrides = {"run": {"fill": args.fill}}
            for item in args.effect:
                overrides = _merge(overrides, effect_override(item))
            cfg = load_config(args.profile, overrides)
            p = resolve(cfg, for_run=False)
            summary = geo.build(p.geometry, p.numerics, p.fluid.volume_ml,
                                gravity_direction=p.fluid.gravity_direction).summary(p.geometry)
            summary.update(profile=args.profile, fill=args.fill, effects=p.effects.active(),
                           lumen_radius_m=p.geometry.lumen_radius_m)
            if args.json:
                print(json.dumps(summary, indent=2))
            else:
                for k, v in summary.items():
                    print(f"{k:32s} {v}")
            return 0
        overrides: dict = {"run": {"fluid": args.fluid, "fill": args.fill}}
        overrides = _merge(overrides, _speed_override(args.speed))
        if args.numerics:
            overrides["run"]["numerics"] = args.numerics
        if args.duration:
            overrides["run"]["duration_s"] = args.duration
        if args.motility:
            overrides = _merge(overrides, motility_preset(args.motility))
        for item in args.effect:
            overrides = _merge(overrides, effect_override(item))
        cfg = load_config(args.profile, with_sets(overrides, args.set))
        p = resolve(cfg)
        from .runner import SimulationUnstable, simulate
        try:
            status = simulate(p, cfg, args.out, ranks=args.ranks, resume=args.resume,
                              quiet=args.quiet)
        except SimulationUnstable as exc:
            print(f"dcmdt: simulation stopped: {exc}", file=sys.stderr)
            return 3
        print(json.dumps({k: status[k] for k in ("status", "max_density_deviation",
                                                  "leaked_particles", "lost_particles",
                                                  "wall_seconds")}))
        return 0
    except ConfigError as exc:
        print(f"dcmdt: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"dcmdt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # Ctrl-C or SIGTERM (a job's time limit): LAMMPS is stopped and the run marked
        # interrupted (dcmdt.lammps_env.follow); what was checkpointed stays
        print("dcmdt: interrupted; a twin run resumes from its last checkpoint with --resume "
              "(the workflow does this itself)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
