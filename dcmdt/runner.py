"""Run a twin simulation in LAMMPS: prepare, launch over MPI, monitor, checkpoint, resume.

A run directory holds
  run.json               status and provenance; status is "complete" only after LAMMPS finished
  config.json            the resolved parameters the run was made with
  system.data, in.lmp    generated input (in.lmp is regenerated on resume)
  thermo.csv             health and occlusion time series (one row per thermo step)
  wall_displacement.csv  time_s, segment, occlusion (achieved; time since the wave started)
  frames/                fluid state every output interval (gzipped LAMMPS dumps, one per chunk)
  ovito/                 all particles every ovito interval (OVITO reads these)
  checkpoints/           LAMMPS restart files, one per chunk; checkpoints.json lists them
  simulate.log           progress and messages
"""
from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from . import (__version__, calibration, geometry as geo, lammps_env, lammps_input, lammps_plugin,
               motility, rheology)
from .config import ConfigError, SimulationParams, config_hash, simulation_hash
from .jsonio import write_json
from .trajectory import read_dump

THERMO_KEYS = ["step", "time_s", "atoms", "rho_min", "rho_max", "v_max", "leaked"]


class SimulationUnstable(RuntimeError):
    """Raised when the health monitor stops a run; the message names cause, step and remedy.
    `cause`: the health check that stopped it (Health.cause), None when LAMMPS itself
    stopped."""

    def __init__(self, message: str, cause: str | None = None):
        super().__init__(message)
        self.cause = cause


@dataclass
class Health:
    # the causes it stops a run for (`cause`): deterministic properties of the run
    STOPS = ("nan", "lost", "leak", "density")
    density_bound: float
    rho0: float
    atoms0: int
    leak_tolerance: int
    settle_steps: int
    max_density_deviation: float = 0.0
    max_density_deviation_settled: float = 0.0
    leaked_max: int = 0
    lost: int = 0
    cause: str | None = None          # the check that failed: nan, lost, leak or density

    def check(self, row: dict) -> str | None:
        """The failure text of a thermo row (cause, step, likely remedy; `cause` set), or None."""
        values = [row[k] for k in ("rho_min", "rho_max", "v_max")]
        if any(math.isnan(v) or math.isinf(v) for v in values) and row["atoms"] > 0:
            self.cause = "nan"
            return (f"NaN or infinite value in the fluid state at step {row['step']:.0f}; "
                    "likely remedy: smaller time step (numerics.*.cfl) or stronger wall "
                    "(numerics.wall.force_safety)")
        self.lost = int(self.atoms0 - row["atoms"])
        self.leaked_max = max(self.leaked_max, int(row["leaked"]))
        dev = max(abs(row["rho_min"] / self.rho0 - 1), abs(row["rho_max"] / self.rho0 - 1))
        self.max_density_deviation = max(self.max_density_deviation, dev)
        if row["step"] > self.settle_steps:
            self.max_density_deviation_settled = max(self.max_density_deviation_settled, dev)
        if self.lost > 0:
            self.cause = "lost"
            return (f"{self.lost} particles lost (left the box) by step {row['step']:.0f}; "
                    "likely remedy: smaller time step or a stiffer membrane "
                    "(membrane.drive_stiffness_n_m)")
        if row["leaked"] > self.leak_tolerance:
            self.cause = "leak"
            return (f"{row['leaked']:.0f} fluid particles leaked through the membrane by step "
                    f"{row['step']:.0f}; likely remedy: a longer-ranged or stronger wall "
                    "(numerics.wall.cutoff_over_ring_spacing, numerics.wall.force_safety)")
        if row["step"] > self.settle_steps and dev > self.density_bound:
            self.cause = "density"
            return (f"density deviation {dev:.3f} beyond its bound {self.density_bound} at step "
                    f"{row['step']:.0f}; likely remedy: a higher speed of sound (c0_m_s) or a "
                    "smaller time step")
        return None


def _git_commit() -> str:
    root = Path(__file__).resolve().parent.parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                             text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "") if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def code_provenance() -> dict:
    return {"dcmdt_version": __version__, "code_version": _git_commit(),
            "lammps_version": lammps_env.lammps_version(), "python": sys.version.split()[0]}


def provenance(cfg: dict) -> dict:
    return {"config_hash": config_hash(cfg), "simulation_hash": simulation_hash(cfg),
            **code_provenance()}


def same_simulation(out: Path, recorded: dict, cfg: dict) -> bool:
    """Whether the run recorded in `out` (its run.json: `recorded`) is the run `cfg` makes: the
    same config hash, or the same simulation hash (`config.simulation_hash`: the configs differ
    only in sections the simulator does not read). A run made before run.json recorded its
    simulation hash is compared through the config its config.json holds."""
    if recorded.get("config_hash") == config_hash(cfg):
        return True
    theirs = recorded.get("simulation_hash")
    if theirs is None:
        try:
            theirs = simulation_hash(json.loads((Path(out) / "config.json").read_text())["config"])
        except (OSError, ValueError, KeyError, TypeError):
            return False
    return theirs == simulation_hash(cfg)


@dataclass
class RunDirectory:
    path: Path

    @property
    def run_json(self) -> Path:
        return self.path / "run.json"

    def status(self) -> dict | None:
        return json.loads(self.run_json.read_text()) if self.run_json.exists() else None

    def checkpoints(self) -> list[dict]:
        f = self.path / "checkpoints" / "checkpoints.json"
        return json.loads(f.read_text()) if f.exists() else []

    def add_checkpoint(self, chunk: int, step: int, file: str, tone: float | None = None) -> None:
        entries = [c for c in self.checkpoints() if c["chunk"] < chunk]
        entries.append({"chunk": chunk, "step": step, "file": file}
                       | ({"tone": tone} if tone is not None else {}))
        write_json(self.path / "checkpoints" / "checkpoints.json", entries)
        # keep the two newest restart files
        for old in entries[:-2]:
            (self.path / old["file"]).unlink(missing_ok=True)


def check_output_directory(out: Path, cfg: dict, resume: bool) -> dict | None:
    """Refuse a directory holding another run; return the previous status when resuming."""
    rd = RunDirectory(out)
    prev = rd.status()
    if prev is None:
        if resume:
            raise ConfigError(f"argument '--resume' given but '{out}' holds no run to resume; "
                              "allowed: --resume only for a directory with an interrupted run")
        if out.exists() and any(out.iterdir()):
            raise ConfigError(f"argument '--out' has value '{out}', a non-empty directory that "
                              "holds no dcmdt run; allowed: a new or empty directory")
        return None
    if not same_simulation(out, prev, cfg):
        raise ConfigError(f"argument '--out' has value '{out}', which holds another run (config "
                          f"hash {prev.get('config_hash')}, this one {config_hash(cfg)}); "
                          "allowed: a new directory, or the same configuration with --resume")
    if prev.get("status") == "complete":
        raise ConfigError(f"argument '--out' has value '{out}', which holds a complete run of "
                          "this configuration; allowed: a new directory")
    if not resume:
        raise ConfigError(f"argument '--out' has value '{out}', which holds an unfinished run "
                          f"(status {prev.get('status')!r}); allowed: add --resume, or a new directory")
    return prev


class Progress:
    """Progress lines with simulated time and ETA, to stderr and the run's log file."""

    def __init__(self, log: TextIO, total_steps: int, dt: float, settle_steps: int,
                 first_step: int, quiet: bool = False):
        self.log, self.total, self.dt, self.settle = log, total_steps, dt, settle_steps
        self.start_wall, self.first_step, self.quiet = time.time(), first_step, quiet
        self.last_print = 0.0

    def message(self, text: str) -> None:
        line = f"[dcmdt {time.strftime('%H:%M:%S')}] {text}"
        self.log.write(line + "\n")
        self.log.flush()
        if not self.quiet:
            print(line, file=sys.stderr, flush=True)

    def update(self, step: int) -> None:
        now = time.time()
        if now - self.last_print < 5.0 and step < self.total:
            return
        self.last_print = now
        done = step - self.first_step
        rate = done / max(now - self.start_wall, 1e-9)
        eta = (self.total - step) / rate if rate > 0 else float("nan")
        t_wave = (step - self.settle) * self.dt
        self.message(f"step {step}/{self.total} ({100.0 * step / self.total:5.1f} %), "
                     f"simulated {t_wave:+.2f} s after wave start, {rate:.0f} steps/s, "
                     f"ETA {eta:.0f} s")


def _parse_thermo(line: str, n_segments: int) -> dict | None:
    parts = line.split()
    if len(parts) != len(THERMO_KEYS) + n_segments + 1:
        return None
    try:
        values = [float(p) for p in parts]
    except ValueError:
        return None
    row = dict(zip(THERMO_KEYS, values[: len(THERMO_KEYS)]))
    row["occlusion"] = values[len(THERMO_KEYS): len(THERMO_KEYS) + n_segments]
    return row


def simulate(p: SimulationParams, cfg: dict, out: Path, ranks: int = 1, resume: bool = False,
             quiet: bool = False) -> dict:
    """Run (or resume) the simulation described by `p` into `out`; returns run.json."""
    prev = check_output_directory(out, cfg, resume)
    # a bad DCMDT_COMPILED_STYLES, or a kernel without its plugin, stops here, before anything
    # is written
    lammps_plugin.wanted()
    lammps_plugin.require(p.numerics.kernel, p.numerics.hydrostatic_subtraction)
    out.mkdir(parents=True, exist_ok=True)
    for sub in ("frames", "ovito", "checkpoints"):
        (out / sub).mkdir(exist_ok=True)
    rd = RunDirectory(out)
    if prev and prev.get("viscosity_calibration"):   # resume with the run's own coefficient
        viscosity_record = prev["viscosity_calibration"]
        p = calibration.with_model_viscosity(p, viscosity_record["eta_model_pa_s"],
                                             viscosity_record.get("eta_effective_pa_s"))
    else:
        p, viscosity_record = calibration.calibrate(p)
    particles = geo.build(p.geometry, p.numerics, p.fluid.volume_ml,
                          p.run.initial_jitter_over_spacing, p.run.seed, p.fluid.gravity_direction)
    plan = lammps_input.make_plan(p)
    schedule = motility.schedule_for(p.motility, p.geometry, t0=p.numerics.settle_s)
    prov = provenance(cfg)
    thermo_rows = _read_thermo_csv(out / "thermo.csv") if prev else []
    last = _resume_point(rd, thermo_rows)       # None for a new run: no checkpoints
    if last:
        start, first_chunk, first_step = last["file"], last["chunk"] + 1, last["step"]
        tone = last.get("tone", 0.0)
    else:
        tone = 0.0
        lammps_input.write_data(out / "system.data", particles, p)
        start, first_chunk, first_step = "system.data", 0, 0
    # Drop what an interrupted chunk may have left: its frames and thermo rows are incomplete.
    for sub, prefix in (("frames", "fluid_c"), ("ovito", "all_c")):
        for f in (out / sub).glob(f"{prefix}*.lammpstrj.gz"):
            if int(f.name[len(prefix):len(prefix) + 4]) >= first_chunk:
                f.unlink()
    thermo_rows = [r for r in thermo_rows if r["step"] <= first_step] if first_step else []
    write_json(out / "config.json", {"config": cfg, "resolved": p.to_dict(),
                                      "geometry": particles.summary(p.geometry)})
    (out / "in.lmp").write_text(lammps_input.input_script(p, particles, schedule, plan, start,
                                                          first_chunk, ranks, tone))
    status = {"status": "running", **prov, "ranks": ranks, "seed": p.run.seed,
              "profile": p.run.profile, "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
              "resumed_from_step": first_step if first_step else None,
              "viscosity_calibration": viscosity_record,
              # which drag, density and momentum styles, and why
              **lammps_plugin.choice(p.numerics.kernel, p.numerics.viscosity,
                                      p.numerics.hydrostatic_subtraction, p.numerics.density),
              "effects": p.effects.active() if p.effects is not None else [],
              "wall_seconds_previous": (prev or {}).get("wall_seconds", 0.0)}
    write_json(rd.run_json, status)

    health = Health(p.numerics.density_bound, p.fluid.rho0_kg_m3, particles.position_m.shape[0],
                    p.run.leak_tolerance_particles, plan.settle_steps)
    for row in thermo_rows:
        health.check(row)
    log = open(out / "simulate.log", "a")
    progress = Progress(log, plan.total_steps, plan.dt_s, plan.settle_steps, first_step, quiet)
    progress.message(f"{'resuming at step ' + str(first_step) if first_step else 'starting'}: "
                     f"{particles.fluid_particles} fluid + {particles.count(2, 3, 4)} wall particles, "
                     f"dt {plan.dt_s:.3g} s, {plan.total_steps} steps, {ranks} MPI rank(s)")
    classes = rheology.classes_for(p)
    if classes:
        write_json(out / "rheology.json", rheology.driver_spec(p, classes, plan.dt_s))
    cmd = lammps_env.command("in.lmp", "log.lammps" if not first_step else f"log.{first_step}.lammps",
                             ranks, "rheology.json" if classes else None)
    thermo_f = open(out / "thermo.csv", "w", newline="")
    writer = csv.writer(thermo_f)
    writer.writerow(THERMO_KEYS + [f"occlusion_{k}" for k in range(1, p.geometry.segments + 1)])
    for row in thermo_rows:
        writer.writerow([row[k] for k in THERMO_KEYS] + row["occlusion"])
    seen_steps = {int(r["step"]) for r in thermo_rows}
    last_step = first_step
    adaptive = lammps_input.adaptive_tone_on(p)

    def on_marker(words: list[str]) -> None:
        nonlocal tone
        if words[0] == "DCMDT_TONE":
            tone = float(words[1])
        elif words[0] == "DCMDT_CHECKPOINT":
            # the thermo rows up to the checkpoint reach the disk before the checkpoint is
            # recorded: a run killed in between resumes from the previous one, without a gap
            thermo_f.flush()
            os.fsync(thermo_f.fileno())
            _, chunk, step, file = words
            rd.add_checkpoint(int(chunk), int(step), file, tone if adaptive else None)

    def on_row(row: dict) -> str | None:
        nonlocal last_step
        step = int(row["step"])
        if step in seen_steps:
            return None
        seen_steps.add(step)
        writer.writerow([row[k] for k in THERMO_KEYS] + row["occlusion"])
        last_step = step
        progress.update(step)
        return health.check(row)

    t0 = time.time()
    try:
        failure = lammps_env.follow(cmd, out, lambda line: _parse_thermo(line, p.geometry.segments),
                                    on_row, on_marker)
    except KeyboardInterrupt:
        status.update(status="interrupted", last_step=last_step)
        write_json(rd.run_json, status)
        progress.message(f"interrupted at step {last_step}; resume with --resume")
        log.close()
        raise
    finally:
        thermo_f.close()
    wall = time.time() - t0
    steps_run = last_step - first_step
    status.update(
        wall_seconds=round(wall + status["wall_seconds_previous"], 2),
        last_step=last_step, total_steps=plan.total_steps,
        max_density_deviation=round(health.max_density_deviation_settled, 5),
        max_density_deviation_including_settling=round(health.max_density_deviation, 5),
        leaked_particles=health.leaked_max, lost_particles=health.lost,
        particle_steps_per_second=round(particles.position_m.shape[0] * steps_run / max(wall, 1e-9)),
        fluid_particle_steps_per_second=round(particles.fluid_particles * steps_run / max(wall, 1e-9)),
        wall_seconds_per_simulated_second=round(wall / max(steps_run * plan.dt_s, 1e-12), 2),
        parameters=p.to_dict(), geometry=particles.summary(p.geometry),
        finished=time.strftime("%Y-%m-%dT%H:%M:%S"))
    if adaptive:   # the lumen the tone controller reached in settling (docs/extensions.md)
        R = p.geometry.lumen_radius_m
        status["adaptive_tone"] = {"initial_lumen_radius_m": R, "tone_occlusion": round(tone, 6),
                                   "neutral_lumen_radius_m": round(R * (1 - tone), 6)}
    if failure:
        status.update(status="failed", failure=failure, failure_cause=health.cause)
        write_json(rd.run_json, status)
        progress.message(f"FAILED: {failure}")
        log.close()
        raise SimulationUnstable(failure, health.cause)
    write_wall_displacement(out, p)
    status.update(frame_statistics(out, p.fluid.rho0_kg_m3, plan.settle_steps,
                                   p.numerics.fluid_spacing_m))
    status["status"] = "complete"
    write_json(rd.run_json, status)
    progress.message(f"complete: {plan.total_steps} steps in {wall:.1f} s wall; "
                     f"max density deviation {health.max_density_deviation_settled:.4f}")
    log.close()
    return status


def ensure_run(p: SimulationParams, cfg: dict, out: Path, ranks: int = 1,
               quiet: bool = False) -> tuple[dict, bool]:
    """The complete run in `out`: reused when complete, resumed when interrupted, started when
    absent. Returns (run.json, whether LAMMPS ran now).

    A run the health monitor stopped (a recorded `failure_cause`: NaN, lost particles, leakage,
    density) is not run again when the same configuration, the same committed code, the same
    LAMMPS and the same rank count made it: the engine is deterministic, so its resumption
    would stop at the same step for the same cause (measured: a discovery reusing a directory
    resumed such a run and lost ≈ 40 s at the test profile before the same stop). Its recorded
    stop is raised instead, naming the directory to remove for a fresh try. Anything else is
    resumed as before: code with uncommitted changes (`code_version` ending in -dirty), another
    commit, LAMMPS or rank count, and a LAMMPS that ended without a health cause (killed from
    outside, out of memory: not a property of the run)."""
    path = Path(out) / "run.json"
    status = json.loads(path.read_text()) if path.exists() else None
    if status is not None and not same_simulation(out, status, cfg) \
            and status.get("status") in ("complete", "failed"):
        raise ConfigError(f"run directory '{out}' holds a {status['status']} run of another "
                          f"configuration (config hash {status.get('config_hash')}, wanted "
                          f"{config_hash(cfg)}); allowed: remove it, or give another "
                          "directory for the runs")
    if status is not None and status.get("status") == "complete":
        return status, False
    if status is not None and status.get("status") == "failed" \
            and status.get("failure_cause") in Health.STOPS and status.get("ranks") == ranks \
            and _same_engine(status):
        raise SimulationUnstable(
            f"{status.get('failure')} (recorded in {path} by an earlier attempt of this "
            f"configuration on this code, commit {status.get('code_version')}; remove "
            f"'{out}' to run it again)", status.get("failure_cause"))
    return simulate(p, cfg, Path(out), ranks=ranks, resume=status is not None, quiet=quiet), True


def _same_engine(status: dict) -> bool:
    """Whether a recorded run was made by this committed code and this LAMMPS."""
    now = code_provenance()
    return (not str(now["code_version"]).endswith("-dirty") and now["code_version"] != "unknown"
            and status.get("code_version") == now["code_version"]
            and status.get("lammps_version") == now["lammps_version"])


def _resume_point(rd: RunDirectory, thermo_rows: list[dict]) -> dict | None:
    """The newest checkpoint whose restart file exists and whose thermo rows (`thermo_rows`,
    the run's thermo.csv as read) are all on disk: a resumed run continues thermo.csv from it
    without a gap. None: start again from step 0."""
    covered = max((int(r["step"]) for r in thermo_rows), default=0)
    usable = [c for c in rd.checkpoints()
              if c["step"] <= covered and (rd.path / c["file"]).exists()]
    return usable[-1] if usable else None


def _read_thermo_csv(path: Path) -> list[dict]:
    """The complete rows of a run's thermo.csv (none if there is no file)."""
    if not path.exists():
        return []
    rows = []
    with open(path, newline="") as fh:
        for rec in csv.DictReader(fh):
            if None in rec.values() or "" in rec.values():
                break        # the last row of a killed run, cut off mid-line
            row = {k: float(rec[k]) for k in THERMO_KEYS}
            row["occlusion"] = [float(v) for k, v in rec.items() if k.startswith("occlusion_")]
            rows.append(row)
    return rows


def write_wall_displacement(out: Path, p: SimulationParams) -> None:
    """Achieved occlusion per segment vs time since the wave started (the DCM's wall curve)."""
    with open(out / "thermo.csv", newline="") as fh, \
            open(out / "wall_displacement.csv", "w", newline="") as oh:
        w = csv.writer(oh)
        w.writerow(["time_s", "segment", "occlusion"])
        for rec in csv.DictReader(fh):
            t = float(rec["time_s"]) - p.numerics.settle_s
            if t < -1e-9:
                continue
            for k in range(1, p.geometry.segments + 1):
                w.writerow([f"{t:.5f}", k, rec[f"occlusion_{k}"]])


def frame_statistics(out: Path, rho0: float, settle_steps: int, spacing_m: float) -> dict:
    """Over every fluid particle of every frame after settling: |rho/rho0 - 1| (p99, p99.9);
    and the particles' clustering: the fraction with a neighbour closer than half the fluid
    spacing and the median nearest-neighbour distance / spacing (an SPH fluid spreads to about
    one spacing; Lucy's kernel lets particles pair and clump: docs/engine.md, section 7)."""
    from scipy.spatial import cKDTree
    devs, close, nearest = [], [], []
    for path in sorted((out / "frames").glob("fluid_c*.lammpstrj.gz")):
        for step, cols, data in read_dump(path):
            if step <= settle_steps or data.shape[0] < 2:
                continue
            devs.append(abs(data[:, cols.index("c_rho")] / rho0 - 1.0))
            xyz = data[:, [cols.index("x"), cols.index("y"), cols.index("z")]]
            d = cKDTree(xyz).query(xyz, k=2)[0][:, 1] / spacing_m
            close.append(float(np.mean(d < 0.5)))
            nearest.append(float(np.median(d)))
    if not devs:
        return {}
    allv = np.concatenate(devs)
    return {"density_deviation_p99": round(float(np.percentile(allv, 99)), 5),
            "density_deviation_p999": round(float(np.percentile(allv, 99.9)), 5),
            "clustered_particle_fraction": round(float(np.mean(close)), 4),
            "median_nearest_neighbour_over_spacing": round(float(np.median(nearest)), 3)}
