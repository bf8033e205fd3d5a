"""Real LAMMPS runs on the `test` profile: health, wall support, occlusion tracking, resume.

The `test` profile has the quick profile's resolution (4 mm is the coarsest stable spacing;
5 mm drifts beyond 5 % in density) and runs 4-5 s of wave after 1.5 s of settling.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from dcmdt import trajectory
from dcmdt.config import load_config, resolve
from dcmdt.motility import schedule_for
from dcmdt.trajectory import read_dump

from .conftest import ROOT, simulate, start_simulation

pytestmark = pytest.mark.lammps


@pytest.fixture(scope="session")
def slow_run(runs_dir):
    out = runs_dir / "test_slow"
    return out, simulate(out, "--profile", "test", "--speed", "slow", "--ranks", "2")


def test_health_and_provenance(slow_run):
    out, meta = slow_run
    assert meta["status"] == "complete"
    assert meta["lost_particles"] == 0
    assert meta["leaked_particles"] == 0
    # density: 99.9 % of particle-frames within 2 %; the single-particle extreme within the
    # health bound (5 %) and reported, not hidden
    assert meta["density_deviation_p999"] <= 0.02
    assert meta["max_density_deviation"] <= 0.05
    for key in ("config_hash", "code_version", "lammps_version", "seed", "parameters",
                "particle_steps_per_second", "wall_seconds", "viscosity_calibration"):
        assert key in meta
    from dcmdt.config import simulation_hash
    made = json.loads((out / "config.json").read_text())["config"]
    assert meta["simulation_hash"] == simulation_hash(made) != meta["config_hash"]
    assert "22 Jul 2025" in meta["lammps_version"]


def test_fluid_never_outside_lumen_and_tank(slow_run):
    out, meta = slow_run
    p = resolve(load_config("test"))
    R_p = meta["geometry"]["membrane_radius_m"]
    for f in trajectory.frames(out, wave_only=False):
        r = np.hypot(f.position_m[:, 1], f.position_m[:, 2])
        in_compartment = f.position_m[:, 0] < p.geometry.weir_x_m
        # inside the relaxed membrane (R_p + 0.2 R) in the compartment, the tank elsewhere
        assert (r[in_compartment] <= R_p + 0.2 * p.geometry.lumen_radius_m).all()
        assert (r[~in_compartment] <= R_p).all()
        assert f.position_m[:, 0].min() > -p.numerics.wall_cutoff_m


def test_last_frame_reads_the_last_of_the_stream(slow_run):
    """trajectory.last_frame (the last chunk only) returns what the whole stream ends with."""
    out, _ = slow_run
    *_, last = trajectory.frames(out)
    quick = trajectory.last_frame(out)
    assert quick.step == last.step and quick.time_s == last.time_s
    for a, b in ((quick.position_m, last.position_m), (quick.velocity_m_s, last.velocity_m_s),
                 (quick.density_kg_m3, last.density_kg_m3)):
        assert np.array_equal(a, b)


def test_neutral_wall_sag_below_5_percent(slow_run):
    """Membrane under the fluid's weight, before the wave: outward sag <= 5 % of R."""
    out, meta = slow_run
    p = resolve(load_config("test"))
    dt = meta["parameters"]["numerics"]["dt_s"]
    R, R_p = p.geometry.lumen_radius_m, meta["geometry"]["membrane_radius_m"]
    checked = 0
    for path in sorted((out / "ovito").glob("*.gz")):
        for step, cols, d in read_dump(path):
            t_wave = step * dt - p.numerics.settle_s
            if not (-1.0 < t_wave < -0.01):      # settled, wave not started
                continue
            c = {k: i for i, k in enumerate(cols)}
            mobile = np.isin(d[:, c["type"]], (2, 3))
            r = np.hypot(d[mobile, c["y"]], d[mobile, c["z"]])
            assert (r - R_p).max() <= 0.05 * R
            checked += 1
    assert checked >= 1


def _achieved(out, segment):
    wd = pd.read_csv(out / "wall_displacement.csv")
    d = wd[wd.segment == segment]
    return d.time_s.to_numpy(), d.occlusion.to_numpy()


def test_relaxation_tracks_schedule_slow(slow_run):
    out, _ = slow_run
    p = resolve(load_config("test", {"run": {"speed": "slow"}}))
    ev = schedule_for(p.motility, p.geometry).events(1)
    t, occ = _achieved(out, 1)
    assert ev["relaxed_s"] < t[-1]
    assert occ[np.argmin(abs(t - ev["relaxed_s"]))] == pytest.approx(-0.20, abs=0.05)


def test_contraction_tracks_schedule_fast(fast_run):
    out, _ = fast_run
    p = resolve(load_config("test", {"run": {"speed": "fast"}}))
    sch = schedule_for(p.motility, p.geometry)
    t, occ = _achieved(out, 1)
    ev = sch.events(1)
    assert occ[np.argmin(abs(t - ev["contracted_s"]))] == pytest.approx(0.60, abs=0.05)
    assert occ[np.argmin(abs(t - ev["relaxed_s"]))] == pytest.approx(-0.20, abs=0.05)
    # the whole achieved curve follows the target
    assert np.abs(occ - sch.target(t, 1)).max() < 0.05
    t2, occ2 = _achieved(out, 2)
    ev2 = sch.events(2)
    assert ev2["relaxed_s"] < t2[-1]
    assert occ2[np.argmin(abs(t2 - ev2["relaxed_s"]))] == pytest.approx(-0.20, abs=0.05)



def test_metrics_of_a_run_read_its_frames_once_and_equal_two_separate_passes(fast_run, tmp_path):
    """`dcmdt metrics --run` reads each frame once for the particles' metrics and the
    scanner's images (observe_run's tap): its table must equal the two computed by separate
    passes over the frames, to the digit it writes."""
    from dcmdt import metrics, observation
    from dcmdt.cli import main
    out, meta = fast_run
    assert main(["metrics", "--run", str(out), "--out", str(tmp_path)]) == 0
    table = pd.read_csv(tmp_path / "metrics.csv")
    protocol = observation.without_noise(observation.Protocol(seed=int(meta["seed"])))
    twin = metrics.twin_metrics(out, protocol.segments, protocol.slice_thickness_m)
    scanner = metrics.scanner_metrics(observation.observe_run(out, protocol), protocol.voxel_m,
                                      protocol.dynamic_times_s(), "twin_scanner")
    expected = pd.DataFrame(twin + scanner, columns=metrics.COLUMNS)
    expected.to_csv(tmp_path / "expected.csv", index=False, float_format="%.6g")
    assert len(table) == len(twin) + len(scanner) > 0
    assert (tmp_path / "metrics.csv").read_text() == (tmp_path / "expected.csv").read_text()

def _kill_after_checkpoint(out, args: list[str], after_step: int) -> None:
    """Start `dcmdt simulate` on `out`, kill it (as hard as a power cut) once it has written
    a checkpoint beyond `after_step`; the run must be left incomplete and unreadable."""
    cmd = [sys.executable, "-m", "dcmdt.cli", "simulate", "--quiet", *args, "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True)
    deadline = time.time() + 900
    ckpt = out / "checkpoints" / "checkpoints.json"
    while time.time() < deadline:
        if ckpt.exists() and any(c["step"] > after_step for c in json.loads(ckpt.read_text())):
            break
        # a run that ended before the checkpoint cannot be interrupted: say so now, not at
        # the deadline
        assert proc.poll() is None, f"dcmdt simulate exited ({proc.returncode}) before a checkpoint"
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert json.loads((out / "run.json").read_text())["status"] != "complete"
    with pytest.raises(ValueError, match="not complete"):
        next(trajectory.frames(out))


def _settle_steps(meta: dict) -> int:
    n = meta["parameters"]["numerics"]
    return round(n["settle_s"] / n["dt_s"])


def test_interrupted_run_resumes_to_the_same_result(slow_run, runs_dir):
    """Kill a 2-rank run after its first post-settling checkpoint, resume it, compare."""
    ref_out, ref = slow_run
    out = runs_dir / "test_resume"
    args = ["--profile", "test", "--speed", "slow", "--ranks", "2"]
    settle_steps = _settle_steps(ref)
    _kill_after_checkpoint(out, args, settle_steps + 10)
    resumed = simulate(out, *args, "--resume")
    assert resumed["status"] == "complete" and resumed["resumed_from_step"] > settle_steps
    a = pd.read_csv(ref_out / "wall_displacement.csv")
    b = pd.read_csv(out / "wall_displacement.csv")
    assert len(a) == len(b)
    assert np.abs(a.occlusion.to_numpy() - b.occlusion.to_numpy()).max() < 0.01
    p = resolve(load_config("test"))
    for seg in (1, 2):
        x = p.geometry.segment_centre_x_m(seg)
        ta, va = trajectory.slice_mean_velocity(ref_out, x)
        tb, vb = trajectory.slice_mean_velocity(out, x)
        assert np.allclose(ta, tb)
        # The runs diverge slowly after the restart's neighbour rebuild (particle noise is
        # chaotic): frame by frame the slice means agree within 5 mm/s (their noise level is
        # ~2 mm/s; the flow signals ~1 cm/s), their time averages within 1 mm/s.
        assert np.abs(va - vb).max() < 0.005
        assert abs(va.mean() - vb.mean()) < 0.001


@pytest.mark.parametrize("density", ["summation", "continuity", "traction"])
def test_resumed_one_rank_run_is_bit_identical(runs_dir, density):
    """On one rank a run killed after a checkpoint and resumed writes exactly the frames of the
    uninterrupted run (checkpoints on drive refresh steps, no `balance`: docs/engine.md).
    Before that, a resume moved the peak wall shear of a 2 s workflow run by 30 %. The
    continuity density is the fluid's state in the restart file and is not updated at the
    resumed run's set-up (dcmdt/plugin/pair_dcmdt_rhosum.cpp): the same holds for it. With
    `hydrostatic_level: traction` (summation density) the rest state frozen at the end of
    settling is read back from checkpoints/traction_rest.txt: a resumed run that froze it
    again from the fluid as it is then would not be the uninterrupted run."""
    import gzip
    sets = ({"traction": "numerics.consistent.hydrostatic_level=traction"}.get(density)
            or f"numerics.consistent.density={density}")
    args = ["--profile", "test", "--speed", "fast", "--duration", "1.0",
            "--set", "run.checkpoint_interval_s=0.25", "--ranks", "1", "--set", sets]
    # the reference on one core while the interrupted run goes on the other (independent runs)
    ref_proc = start_simulation(runs_dir / f"bit_ref_{density}", *args)
    out = runs_dir / f"bit_resumed_{density}"
    n = resolve(load_config("test")).numerics
    settle = round(n.settle_s / n.dt_s)
    # beyond the first post-settling checkpoint: the resume starts during the wave
    _kill_after_checkpoint(out, args, settle + 10)
    assert ref_proc.wait(timeout=1800) == 0
    ref_dir = runs_dir / f"bit_ref_{density}"
    ref = json.loads((ref_dir / "run.json").read_text())
    assert settle == _settle_steps(ref)
    resumed = simulate(out, *args, "--resume")
    assert resumed["resumed_from_step"] > _settle_steps(ref)
    names = sorted(p.name for p in (ref_dir / "frames").glob("*.gz"))
    assert names == sorted(p.name for p in (out / "frames").glob("*.gz")) and len(names) > 4
    for name in names:
        a = gzip.decompress((ref_dir / "frames" / name).read_bytes())
        b = gzip.decompress((out / "frames" / name).read_bytes())
        assert a == b, name
    if density == "traction":
        log = out / f"log.{resumed['resumed_from_step']}.lammps"   # the resumed part's
        assert "rest state read from" in log.read_text()


def test_unstable_run_stops_with_cause_step_and_remedy(runs_dir):
    """A wall far too weak for the fluid's weight: the monitor must stop the run, say why,
    when, and what to change, and leave it marked failed (never complete)."""
    from .conftest import run_cli
    out = runs_dir / "test_weak_wall"
    proc = run_cli("simulate", "--quiet", "--profile", "test", "--ranks", "2", "--out", str(out),
                   "--set", "numerics.wall.force_safety=0.02",
                   "--set", "numerics.wall.cutoff_over_ring_spacing=0.5", check=False)
    assert proc.returncode == 3
    assert "leaked through the membrane by step" in proc.stderr or "lost" in proc.stderr
    assert "likely remedy" in proc.stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "failed" and "step" in meta["failure"]
    # the cause a caller acts on, as the message says it (the discovery stiffens c0 on
    # "density" only: a leak is a wall that cannot hold, which a stiffer fluid does not mend)
    assert meta["failure_cause"] == ("leak" if "leaked" in meta["failure"] else "lost")


def test_out_directory_holding_another_run(slow_run):
    """Same directory, other configuration (HIVIS): refused before LAMMPS, run untouched."""
    from .conftest import run_cli
    out, meta = slow_run
    before = (out / "run.json").read_text()
    proc = run_cli("simulate", "--profile", "test", "--fluid", "HIVIS", "--out", str(out),
                   check=False)
    assert proc.returncode == 2
    assert "holds another run" in proc.stderr and "--out" in proc.stderr
    proc = run_cli("simulate", "--profile", "test", "--speed", "slow", "--out", str(out),
                   check=False)
    assert proc.returncode == 2 and "complete run" in proc.stderr
    assert (out / "run.json").read_text() == before


def test_the_settled_fluids_density_is_the_rest_state_it_is_told(tmp_path):
    """The subtracted fluid at rest, after settling (the wave's first frame, test profile,
    fill 0.8, 0.25 s): with `rest_density: hydrostatic` (the default) its density carries
    the hydrostatic pressure, so in the bulk it grows with depth as rho0 g / c0^2 (weakly
    compressible theory: 0.392 per m at c0 = 5 m/s, within 10 %; measured 0.955 x here,
    0.96-0.98 x at quick and paper resolution); with `uniform` it is rho0 at every depth
    (the slope within 5 % of the hydrostatic one, the bulk's mean within 0.05 % of rho0;
    measured 0 and 0: every particle at rho0 to 6 digits). The bulk: fluid-like particles
    more than 2 spacings inside the lumen's wall and below the top, between the caecum's cap
    and the flexure's weir; a least-squares line of rho / rho0 - 1 against height."""
    common = ("--profile", "test", "--speed", "fast", "--fill", "0.8", "--duration", "0.25",
              "--ranks", "1")
    procs = {r: start_simulation(tmp_path / r, *common, "--set",
                                 f"numerics.consistent.rest_density={r}")
             for r in ("hydrostatic", "uniform")}
    assert all(proc.wait() == 0 for proc in procs.values())
    fits = {}
    for r in procs:
        out = tmp_path / r
        p = trajectory.run_params(out)
        frame = next(trajectory.frames(out))
        rho0, s, radius = p.fluid.rho0_kg_m3, p.numerics.fluid_spacing_m, p.geometry.lumen_radius_m
        x, y, z = frame.position_m.T
        dev = frame.density_kg_m3 / rho0 - 1
        lumen = (dev > -0.3) & (x > 0.05) & (x < p.geometry.weir_x_m - 0.02)
        bulk = lumen & (np.hypot(y, z) < radius - 2 * s) & (z < z[lumen].max() - 2 * s)
        assert bulk.sum() > 300
        slope, _ = np.polyfit(z[bulk], dev[bulk], 1)
        fits[r] = (slope, dev[bulk].mean(), p.fluid.gravity_m_s2 / p.numerics.c0_m_s ** 2)
    slope, mean, theory = fits["hydrostatic"]
    assert -slope == pytest.approx(theory, rel=0.1), fits
    assert mean > 0.002
    slope, mean, theory = fits["uniform"]
    assert abs(slope) < 0.05 * theory and abs(mean) < 5e-4, fits


def test_a_wall_that_fills_the_kernel_holds_the_uniform_fluid_at_its_boundary(tmp_path):
    """`wall_fill_reach_over_spacing` (docs/engine.md 7, "A wall that fills the kernel"): the
    walls fill the fluid's summation kernel at its first layer and push back with its pressure
    term. The fluid uniform at rest (`rest_density: uniform`) then keeps its outer layer where
    the wall's placement puts it, half a spacing inside the lumen's boundary R (docs/engine.md
    3), and not a spacing further in, where the kernel's deficiency packs it without the fill.
    Test profile, fill 0.8, the wave's first frame, the bottom (0°), ±30° and ±90° sectors
    (`benchmarks/free_surface.py`'s `wall_gap_by_angle_mm`): with the fill within 0.1 spacing
    of s/2 (measured 2.33, 2.05-2.07, 2.04-2.09 mm for 2.0), without it at least 0.15 spacing
    further out at the bottom (2.98 mm); the ±60° sectors, beside the fixed longitudinal rows
    at ±65°, stand 3.5-3.7 mm in with or without it and are left out. Both runs complete, none
    leaked or lost, every particle within 2 % of rho0."""
    from .test_free_surface_unit import free_surface   # benchmarks/free_surface.py, loaded
    common = ("--profile", "test", "--speed", "fast", "--fill", "0.8", "--duration", "0.25",
              "--ranks", "1", "--set", "numerics.consistent.rest_density=uniform")
    procs = {w: start_simulation(tmp_path / str(w), *common, "--set",
                                 f"numerics.consistent.wall_fill_reach_over_spacing={w}")
             for w in (0, 1)}
    assert all(proc.wait() == 0 for proc in procs.values())
    gaps = {}
    for w in procs:
        out = tmp_path / str(w)
        run = json.loads((out / "run.json").read_text())
        assert (run["status"], run["leaked_particles"], run["lost_particles"]) == ("complete", 0, 0)
        assert run["max_density_deviation"] <= 0.02
        gaps[w] = free_surface.surface(out)["wall_gap_by_angle_mm"]
    s_mm = trajectory.run_params(tmp_path / "1").numerics.fluid_spacing_m * 1e3
    for sector in ("-90", "-30", "0", "30", "90"):
        assert abs(gaps[1][sector] - 0.5 * s_mm) <= 0.1 * s_mm, gaps
    assert gaps[0]["0"] >= gaps[1]["0"] + 0.15 * s_mm, gaps
