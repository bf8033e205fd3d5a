"""`dcmdt observe` and `dcmdt metrics`: plumbing around dcmdt.observation and dcmdt.metrics.

metrics DIR/ holds
    metrics.csv        per time point: source (twin | twin_scanner | measured), time_s, segment
                       (1-10 as in the paper), mean_velocity_cm_s, peak_velocity_cm_s (5 voxels at
                       the lumen centre), peak4_velocity_cm_s (4 highest along the mean flow),
                       flow_rate_ml_s, bottom_wall_shear_rate_s, max_shear_rate_s, samples (ROI
                       voxels or slice particles)
    contraction.csv    per source and segment: mean bottom-wall shear during local contraction,
                       peaks, the contraction window
    metrics.json       what made them: input, conventions, provenance
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pandas as pd

from . import measured, metrics, observation, trajectory
from .jsonio import write_json
from .config import ConfigError, load_config, resolve
from .motility import schedule_for


def complete_run(run_dir: Path, argument: str = "--run") -> dict:
    """run.json of a complete run given as `argument`; ConfigError naming the argument, the
    value and what is allowed where there is no run or only a partial one."""
    meta_path = run_dir / "run.json"
    if not meta_path.exists():
        raise ConfigError(f"argument {argument} has value '{run_dir}': no run.json there; "
                          "allowed: a run directory written by `dcmdt simulate`")
    meta = json.loads(meta_path.read_text())
    if meta.get("status") != "complete":
        raise ConfigError(f"argument {argument} has value '{run_dir}': the run's status is "
                          f"{meta.get('status')!r}; allowed: a complete run (resume it with "
                          "`dcmdt simulate --resume`)")
    return meta


def complete_runs_from_argv(argv: list[str], program: str, usage: str) -> list[Path]:
    """The run directories a benchmark is given on its command line (`usage` where none is),
    every one checked by `complete_run` before the first is read: the process stops with
    `program`'s name and complete_run's message at the first that is no complete run."""
    runs = [Path(a) for a in argv]
    if not runs:
        sys.exit(usage)
    try:
        for r in runs:
            complete_run(r, argument="RUN_DIR")
    except ConfigError as exc:
        sys.exit(f"{program}: {exc}")
    return runs


def _protocol(args, meta: dict) -> observation.Protocol:
    """The scanner of `observe` / `metrics --run` from the command line (seed: the run's)."""
    seed = args.seed if getattr(args, "seed", None) is not None else int(meta.get("seed") or 0)
    kw = dict(seed=seed, noise=not getattr(args, "no_noise", False),
              background_offset_cm_s=getattr(args, "background_offset", 0.0) or 0.0)
    if getattr(args, "dynamics", None):
        kw["dynamics"] = args.dynamics
    if getattr(args, "segments", None):
        kw["segments"] = args.segments
    return observation.Protocol(**kw)


def schedule_for_condition(condition: dict, profile: str = "quick"):
    """The nominal wave of a measured condition (speed in cm/s), from the config's PPW."""
    from .discovery import condition_overrides
    p = resolve(load_config(profile, condition_overrides(condition, load_config(profile))))
    return schedule_for(p.motility, p.geometry)


def write_metrics(rows: list[dict], schedule, out: Path, info: dict) -> pd.DataFrame:
    out.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame(rows, columns=metrics.COLUMNS)
    table.to_csv(out / "metrics.csv", index=False, float_format="%.6g")
    summary = pd.DataFrame(metrics.contraction_summary(table, schedule))
    summary.to_csv(out / "contraction.csv", index=False, float_format="%.6g")
    write_json(out / "metrics.json", info)
    return table


def run_command(args) -> int:
    t0 = time.time()
    if args.command == "observe":
        meta = complete_run(args.run)
        protocol = _protocol(args, meta)
        path = observation.write_observation(args.run, args.out, protocol)
        ds = measured.load(path)
        print(json.dumps({"data_set": str(path), "slices": sorted(ds.slices),
                          "dynamics": len(ds.dynamic_times_s),
                          "wall_seconds": round(time.time() - t0, 2)}))
        return 0
    # metrics
    conv = args.shear_convention
    if args.run is not None:
        meta = complete_run(args.run)
        p = trajectory.run_params(args.run)
        protocol = observation.without_noise(_protocol(args, meta))
        segs = [s_ for s_ in protocol.segments if s_ <= p.geometry.segments]
        if len(segs) != len(protocol.segments):
            raise ConfigError(f"argument --segments has value {protocol.segments}; allowed: "
                              f"segments 1-{p.geometry.segments}")
        # one pass over the frames for the particles' metrics and the scanner's images
        twin = metrics.TwinMetrics(args.run, protocol.segments, protocol.slice_thickness_m)
        images = observation.observe_run(args.run, protocol, tap=twin.add)
        rows = twin.rows()
        rows += metrics.scanner_metrics(images, protocol.voxel_m, protocol.dynamic_times_s(),
                                        "twin_scanner", conv)
        schedule = schedule_for(p.motility, p.geometry)
        info = {"input": {"run": str(args.run.resolve()), "config_hash": meta.get("config_hash"),
                          "code_version": meta.get("code_version"),
                          "lammps_version": meta.get("lammps_version")},
                "sources": {"twin": "particles at the twin's output interval (interval mid-times)",
                            "twin_scanner": "the twin through the scanner model, noise off"},
                "protocol": protocol.to_dict()}
    else:
        try:
            ds = measured.load(args.measured)
        except measured.MeasuredDataError as exc:
            print(f"dcmdt: error: {exc}", file=sys.stderr)
            return 2
        rows = []
        for seg, sl in sorted(ds.slices.items()):
            rows += metrics.map_metrics(sl.velocity_cm_s, sl.roi, ds.voxel_m, ds.dynamic_times_s,
                                        seg, "measured", conv)
        if ds.table is not None:        # metrics-only: the table is the measurement
            rows = [{**{c: float("nan") for c in metrics.COLUMNS}, "source": "measured",
                     **r} for r in ds.table.to_dict("records")]
        schedule = schedule_for_condition(ds.condition)
        info = {"input": {"measured": str(args.measured.resolve()),
                          "condition": ds.condition, "provenance": ds.manifest.get("provenance")},
                "sources": {"measured": "the data set's velocity maps" if ds.table is None else
                            "the data set's metrics table (metrics-only: no maps; shear "
                            "rates only where the table has them)"},
                "kind": ds.kind}
    info.update(shear_convention=conv,
                shear_note="central differences over 2L (correct)" if conv == "central" else
                "the paper's eqs. 16-17: central differences over L (doubles shear rates)",
                wall_seconds=round(time.time() - t0, 2))
    write_metrics(rows, schedule, args.out, info)
    print(json.dumps({"metrics": str(args.out / "metrics.csv"), "rows": len(rows),
                      "wall_seconds": info["wall_seconds"]}))
    return 0
