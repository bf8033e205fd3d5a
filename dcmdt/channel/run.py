"""Run one channel simulation in real LAMMPS and analyse it (issue 7).

`run_channel` builds the particles, writes `system.data` and `in.lmp`, runs LAMMPS over MPI
with progress (steps, simulated time, ETA) in `simulate.log`, and stops a run that goes
unstable with the cause, the step and a remedy: NaN, density beyond its bound, fluid lost
other than through the overflow (through the membrane or out of the domain: the mass
bookkeeping, fluid in the pockets + deleted overflow = initial fluid, must hold on every
thermo row). `analyse` turns the frames into x_F(t), tracer counts per pocket after every
wave, alpha, u_F, u_P, u_S, the groups and the mode (dcmdt.channel.analysis).
"""
from __future__ import annotations

import csv
import glob
import json
import math
import re
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .. import lammps_env
from ..config import ConfigError, config_hash
from ..jsonio import write_json
from ..runner import Progress, SimulationUnstable, code_provenance
from . import analysis as an
from .geometry import ChannelGeometry, build
from .lammps import COMPRESSED, ChannelPhysics, clock, input_script, write_data
from .wave import ChannelWave

THERMO = ("step", "time_s", "atoms", "fluid", "deleted", "rho_min", "rho_max",
          "compressed", "v_max", "tracer0", "tracer5")


@dataclass(frozen=True)
class ChannelRun:
    geometry: ChannelGeometry
    physics: ChannelPhysics
    wave: ChannelWave
    waves: float
    output_interval_s: float
    tracer_pockets: tuple[int, ...]
    seed: int
    density_bound: float                # the most compressed particle (a squeeze, an overlap)
    compressed_fraction_bound: float    # fluid compressed beyond COMPRESSED (a drift)

    def to_dict(self) -> dict:
        return {"geometry": asdict(self.geometry), "physics": asdict(self.physics),
                "wave": {**asdict(self.wave), "period_s": self.wave.period_s,
                         "speed_m_s": self.wave.speed_m_s},
                "waves": self.waves, "output_interval_s": self.output_interval_s,
                "tracer_pockets": list(self.tracer_pockets), "seed": self.seed,
                "density_bound": self.density_bound,
                "compressed_fraction_bound": self.compressed_fraction_bound}


def _parse(line: str, n_pockets: int) -> dict | None:
    parts = line.split()
    if len(parts) != len(THERMO) + n_pockets or not parts[0].isdigit():
        return None
    try:
        vals = [float(v) for v in parts]
    except ValueError:
        return None
    row = dict(zip(THERMO, vals))
    row["lift_m"] = vals[len(THERMO):]
    return row


def _check(row: dict, n0: int, rho0: float, r: "ChannelRun", settle_steps: int) -> str | None:
    step = int(row["step"])
    if any(math.isnan(v) for v in (row["rho_min"], row["rho_max"], row["v_max"])):
        return (f"NaN in the fluid state at step {step}; likely remedy: a smaller time step "
                "(numerics cfl) or a higher viscosity")
    if row["fluid"] + row["deleted"] != n0:
        return (f"fluid lost other than through the overflow at step {step}: "
                f"{int(row['fluid'])} in the channel + {int(row['deleted'])} deleted != {n0} "
                "initial (through the membrane or out of the domain); likely remedy: a stiffer "
                "membrane (bond_eps_j) or a stronger repulsion (repulsion_safety)")
    if step <= settle_steps:
        return None
    dev = row["rho_max"] / rho0 - 1          # compression (the free surface reads low, not judged)
    if dev > r.density_bound:
        return (f"density deviation {dev:.3f} of the most compressed particle beyond its bound "
                f"{r.density_bound} at step {step}; likely remedy: a higher speed of sound "
                "(c0_m_s) or a smaller time step")
    share = row["compressed"] / max(row["fluid"], 1)
    if share > r.compressed_fraction_bound:
        return (f"density drift: {share:.1%} of the fluid compressed by more than "
                f"{COMPRESSED:.0%} at step {step} (bound {r.compressed_fraction_bound:.0%}); "
                "likely remedy: a higher speed of sound (c0_m_s) or a smaller time step")
    return None


def reusable(out: Path, cfg_hash: str) -> tuple[bool, str]:
    """The workflow's rule for a run directory: a complete run of this configuration is kept
    (analysed again, not rerun); anything else there (a run killed or failed part-way, or a
    complete run of another configuration) is discarded, so that a partial run is never taken
    for a complete one. A channel run is minutes long: the sweep's checkpoint is the run."""
    out = Path(out)
    path = out / "run.json"
    if not out.exists():
        return False, "started"
    status = json.loads(path.read_text()) if path.exists() else {}
    complete = status.get("status") == "complete"
    if complete and status.get("config_hash") == cfg_hash and "wave_end_steps" in status:
        return True, "complete already (same config hash): analysed, not rerun"
    why = (f"status {status.get('status', 'absent')}" if not complete
           else f"complete run of config hash {status.get('config_hash')}, wanted {cfg_hash}"
           if status.get("config_hash") != cfg_hash
           else "complete run made before the wave-aligned frames (its last wave unread)")
    shutil.rmtree(out)
    return False, f"started afresh ({why} discarded)"


def run_channel(r: ChannelRun, out: Path, ranks: int = 1, quiet: bool = False,
                config: dict | None = None) -> dict:
    out = Path(out)
    if (out / "run.json").exists():
        raise ConfigError(f"argument '--out' has value '{out}', which holds a run; "
                          "allowed: a new directory")
    (out / "frames").mkdir(parents=True, exist_ok=True)
    g, phys, wave = r.geometry, r.physics, r.wave
    particles = build(g, r.tracer_pockets)
    write_data(out / "system.data", g, particles, phys)
    c = clock(g, phys, wave, r.waves, r.output_interval_s)
    (out / "in.lmp").write_text(input_script(g, particles, phys, wave, c, r.seed))
    dt, settle, total = c.dt_s, c.settle, c.total
    n0 = particles.fluid_particles
    status = {"status": "running", "config_hash": config_hash(config or r.to_dict()),
              **code_provenance(), "parameters": r.to_dict(), "ranks": ranks,
              "fluid_particles": n0, "membrane_particles": int((particles.atom_type != 1).sum()),
              "tracers": {str(k): int((particles.tracer == i + 1).sum())
                          for i, k in enumerate(r.tracer_pockets)},
              "dt_s": dt, "total_steps": total, "settle_steps": settle,
              "output_every_steps": c.output_every, "wave_end_steps": list(c.wave_ends),
              "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
    write_json(out / "run.json", status)
    log = open(out / "simulate.log", "a")
    progress = Progress(log, total, dt, settle, 0, quiet)
    progress.message(f"starting: {n0} fluid + {status['membrane_particles']} membrane/wall "
                     f"particles, dt {dt:.3g} s, {total} steps, {ranks} MPI rank(s)")
    cmd = lammps_env.command("in.lmp", "log.lammps", ranks)
    rows = []
    with open(out / "thermo.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(THERMO) + [f"lift_{k}_m" for k in range(g.n_last + 1)])

        def on_row(row: dict) -> str | None:
            rows.append(row)
            w.writerow([row[k] for k in THERMO] + row["lift_m"])
            progress.update(int(row["step"]))
            return _check(row, n0, phys.rho0_kg_m3, r, settle)

        t0 = time.time()
        try:
            failure = lammps_env.follow(cmd, out, lambda line: _parse(line, g.n_last + 1), on_row)
        except KeyboardInterrupt:
            status.update(status="interrupted")
            write_json(out / "run.json", status)
            raise
    wall = time.time() - t0
    status.update(wall_seconds=round(wall, 2), finished=time.strftime("%Y-%m-%dT%H:%M:%S"))
    if failure:
        status.update(status="failed", failure=failure)
        write_json(out / "run.json", status)
        progress.message(f"FAILED: {failure}")
        log.close()
        raise SimulationUnstable(failure)
    lifts = np.array([row["lift_m"] for row in rows if row["step"] > settle])
    rest = np.array(rows[0]["lift_m"])
    settled = [rw for rw in rows if rw["step"] > settle]
    status.update(status="complete",
                  max_compression=round(max(rw["rho_max"] / phys.rho0_kg_m3 - 1
                                            for rw in settled), 5),
                  max_compressed_fraction=round(max(rw["compressed"] / max(rw["fluid"], 1)
                                                    for rw in settled), 5),
                  deleted_overflow=int(rows[-1]["deleted"]),
                  uplift_m=round(float(np.median((lifts - rest).max(axis=0))), 6),
                  mass_bookkeeping="fluid in pockets + deleted = initial on every thermo row")
    write_json(out / "run.json", status)
    progress.message(f"complete: {total} steps in {wall:.1f} s wall; uplift "
                     f"{status['uplift_m'] * 100:.2f} cm; {status['deleted_overflow']} deleted")
    log.close()
    return status


def _frames(out: Path, kind: str) -> list[tuple[int, np.ndarray]]:
    files = glob.glob(str(out / "frames" / f"{kind}.*.txt"))
    steps = sorted(int(re.findall(r"\.(\d+)\.txt$", f)[0]) for f in files)
    return [(s, np.loadtxt(out / "frames" / f"{kind}.{s}.txt", skiprows=9, ndmin=2))
            for s in steps]


def analyse(out: Path) -> dict:
    """The paper's analyses of one complete run (channel_metrics.json)."""
    status = json.loads((Path(out) / "run.json").read_text())
    par = status["parameters"]
    g = ChannelGeometry(**par["geometry"])
    wave = ChannelWave(**{k: par["wave"][k] for k in ("n_last", "subperiod_s",
                                                         "pocket_length_m", "wave")})
    phys = par["physics"]
    dt, settle = status["dt_s"], status["settle_steps"]
    b, n_last = g.pocket_length_m, g.n_last
    result = {"parameters": par, "tracer_groups": {}}
    for grp, pocket in enumerate(par["tracer_pockets"], start=1):
        n_p = status["tracers"][str(pocket)]
        t, xf, counts = [], [], []
        for step, a in _frames(out, "fluid"):
            if step < settle:
                continue
            time_s = (step - settle) * dt
            sel = a[a[:, 1] == 100 + grp]
            gone = n_p - len(sel)                      # deleted: at x_{N+1} = (N + 1) b
            x = np.concatenate([sel[:, 2], np.full(gone, (n_last + 1) * b)])
            t.append(time_s)
            xf.append(an.front_penetration(x - pocket * b))
            counts.append(an.pocket_counts(sel[:, 2], n_last, b, gone))
        t, xf, counts = np.array(t), np.array(xf), np.array(counts)
        fit = an.front_velocity(t, xf, wave.period_s, slack_s=dt)
        ends = [int(np.argmin(abs(t - j * wave.period_s))) for j in range(1, fit.waves_total + 1)]
        alpha = an.alpha_from_first_pocket(counts[ends, pocket], n_p, fit.waves_used)
        u_p = an.pouring_velocity(alpha, wave.speed_m_s, n_last)
        grp_ = an.groups(fit.u_front_m_s, phys["nu_m2_s"], status["uplift_m"], g.level_m,
                         wave.speed_m_s, b)
        re_p = b * u_p / phys["nu_m2_s"]
        result["tracer_groups"][str(pocket)] = {
            "tracers": n_p, "u_F_m_s": fit.u_front_m_s, "u_F_first_wave_m_s":
                float(xf[ends[0]] / wave.period_s) if ends else None,
            "fit_waves_used": fit.waves_used, "fit_waves_total": fit.waves_total,
            "fit_breakpoint_detected": fit.breakpoint_detected,
            "alpha": alpha, "u_P_m_s": u_p, "u_S_m_s": an.surfing_velocity(alpha, wave.speed_m_s),
            "Re": grp_.Re, "Re_P": re_p, "Ga": grp_.Ga, "Fr": grp_.Fr, "Lambda": grp_.Lambda,
            "mode": an.classify(fit.u_front_m_s, u_p, grp_.Re),
            "counts_after_wave": {str(j + 1): counts[e].tolist() for j, e in enumerate(ends)},
            "pet_profile_last_wave": an.pet_profile(counts[ends[-1]][:-1]).tolist() if ends else None,
            "x_F_m": {"t_s": t.round(4).tolist(), "x_F_m": xf.round(6).tolist()}}
    result.update(uplift_m=status["uplift_m"], deleted_overflow=status["deleted_overflow"],
                  wave_speed_m_s=wave.speed_m_s, period_s=wave.period_s)
    write_json(Path(out) / "channel_metrics.json", result)
    return result
