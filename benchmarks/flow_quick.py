"""Flow physics on the `quick` profile (SPEC 1.6; issue 2, items 3 and 5; issue 4): the checks
that need the quick profile's long waves, run as a benchmark since the test suite runs the
`test` profile only (its 9 minutes were a sixth of the suite).

LOVIS/slow and HIVIS/slow up to the end of segment 6's local contraction episode (48 s of
wave: the slice whose peaks are read, released at 47.1 s), and LOVIS/fast over its whole wave
(36 s), fill 0.6, each run on 2 ranks (about 3 + 3 + 2.5 min on 2 cores at ~300 steps/s
per rank), and two more seeds of each slow case for the HIVIS check (below; 28 min in all on
2026-12-21, on a machine whose speed varied 1.8x). Slice means are interval-averaged from positions and smoothed over 1 s
(`dcmdt.metrics`), so that particle noise does not decide a peak; the peaks are those of
segment 6's local contraction episode (relaxation start to the return to its neutral lumen).

    python benchmarks/flow_quick.py [--out DIR]     # DIR keeps the runs; a rerun reuses them
    python benchmarks/flow_quick.py --set numerics.consistent.kernel=wendland --out DIR
                                                    # the same checks with a config key changed
    python benchmarks/flow_quick.py --seeds 1 --out DIR
                                # single runs only (the HIVIS check then on one pair of runs)

Prints JSON: every check with its value, its bound and whether it holds, and the wall seconds
of each run; exits 1 when a check fails. The checks (each an answer known independently of
the twin: the paper's reported range and ordering, the wave's own schedule, the scanner's
noise model):
- LOVIS/slow, segment 6: antegrade (> 0.1 cm/s) while it relaxes, before its contraction
  starts; backflow between -5 and -0.2 cm/s once it contracts (issue 2, item 5);
- HIVIS damps the backflow (|HIVIS| < |LOVIS|, slow wave); the fast wave's is stronger. The
  two fluids' peaks differ by less than one run's chaotic spread (single-run peaks move by up
  to 10 % with the seed of the perturbed start, docs/engine.md 6c), so the check compares
  them on `--seeds N`-seed ensembles (default 3: `run.seed` + 0, 1, 2, four more slow runs),
  mean and standard error, and holds on the means;
- every segment whose relaxation and contraction fall within the run (slow, 48 s: 1 to 7;
  fast: all ten) reaches the targets -0.2 and +0.6 within 0.05;
- every run healthy: complete, no leaked or lost particle, 99.9th-percentile density
  deviation <= 2 %, and at its last frame at most 1 % of the fluid above its settled level
  (+ 2 spacings) where the wall is at rest (`dcmdt.metrics.suspended_fluid`; hydrostatics:
  a liquid at rest is level; the hydrostatic subtraction before 2026-12-22 held 13 % there);
- issue 4: LOVIS/slow through `dcmdt observe` (noise on) and `dcmdt metrics`: per 2 s
  dynamic, the MRI-resolution ROI mean velocity against the twin's slice mean over the same
  window; noise alone would allow 3e-4 cm/s (6.4e-3 / sqrt(~500 voxels)), the rest is partial
  volume (the scanner sees the SPH field, kernel support 9.6 mm, through a 0.5-fill ROI; the
  twin counts particle centres in a sharp 8 mm slab). Measured (docs/observation.md): bias
  -0.003 / -0.007 / 0.001 cm/s, rms 0.040 / 0.032 / 0.003 cm/s at slices 2 / 6 / 10, largest
  0.099 cm/s, flow-rate ratio 0.83 / 0.90 at segments 2 / 6; held to |bias| <= 0.03,
  rms <= 0.06, every dynamic <= 0.2 cm/s, flow-rate ratio 0.7-1.1 at segments 2 and 6.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dcmdt.config import ConfigError, load_config, resolve, with_sets  # noqa: E402
from dcmdt.metrics import slice_velocity_peaks, suspended_fluid  # noqa: E402
from dcmdt.motility import schedule_for  # noqa: E402

# `--set KEY=VALUE` items, passed to every run and used to resolve its parameters
SETS: list[str] = []
# runs per fluid for the HIVIS-against-LOVIS check (--seeds): seed offsets 0 .. SEEDS - 1
SEEDS = 3

# name: (fluid, speed, seconds of wave simulated; None = the whole wave)
CASES = {"LOVIS_slow": ("LOVIS", "slow", 48.0), "HIVIS_slow": ("HIVIS", "slow", 48.0),
         "LOVIS_fast": ("LOVIS", "fast", None)}


def _cli(*args: str) -> None:
    proc = subprocess.run([sys.executable, "-m", "dcmdt.cli", *args], cwd=ROOT,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"dcmdt {' '.join(args)} failed ({proc.returncode}):\n"
                         f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")


def _params(speed: str):
    return resolve(load_config("quick", with_sets({"run": {"speed": speed}}, SETS)))


def _seed_dir(out: Path, name: str, k: int) -> Path:
    return out / (name if k == 0 else f"{name}_seed{k}")


def _run(out: Path, name: str, k: int = 0) -> float:
    """The case's run in out/<name> (reused when complete), or with the run seed + k in
    out/<name>_seed<k>; its wall seconds (0 if reused)."""
    fluid, speed, duration = CASES[name]
    d = _seed_dir(out, name, k)
    meta = d / "run.json"
    seed = ("--set", f"run.seed={_params(speed).run.seed + k}") if k else ()
    if meta.exists() and json.loads(meta.read_text()).get("status") == "complete":
        return 0.0
    t0 = time.perf_counter()
    _cli("simulate", "--quiet", "--out", str(d), "--profile", "quick", "--fluid", fluid,
         "--speed", speed, "--fill", "0.6", "--ranks", "2",
         *(("--duration", f"{duration:g}") if duration else ()),
         *(a for item in SETS for a in ("--set", item)), *seed)
    return round(time.perf_counter() - t0, 1)


class Checks:
    def __init__(self):
        self.rows: list[dict] = []

    def add(self, name: str, value, bound: str, ok: bool) -> None:
        self.rows.append({"check": name, "value": value, "bound": bound, "ok": bool(ok)})


def _segment6(out: Path, name: str, k: int = 0) -> dict:
    return slice_velocity_peaks(_seed_dir(out, name, k), _params(CASES[name][1]), segments=(6,))


def mean_se(values: list[float]) -> tuple[float, float]:
    """Mean and standard error of the mean (nan for a single value)."""
    se = float(np.std(values, ddof=1) / np.sqrt(len(values))) if len(values) > 1 else float("nan")
    return float(np.mean(values)), se


def _ensemble(out: Path, name: str) -> tuple[float, float, list[float]]:
    """Mean, standard error and values of segment 6's backflow peak over the seeds."""
    vals = [_segment6(out, name, k)["segment_6_peak_backflow_cm_s"] for k in range(SEEDS)]
    return (*mean_se(vals), vals)


def check_peaks(out: Path, c: Checks) -> None:
    ev = schedule_for(_params("slow").motility, _params("slow").geometry).events(6)
    lovis = _segment6(out, "LOVIS_slow")
    hivis = _segment6(out, "HIVIS_slow")
    fast = _segment6(out, "LOVIS_fast")
    a, b = lovis["segment_6_peak_antegrade_cm_s"], lovis["segment_6_peak_backflow_cm_s"]
    c.add("slow LOVIS seg 6 peak antegrade (cm/s)", a, "> 0.1", a > 0.1)
    t = lovis["segment_6_peak_antegrade_time_s"]
    c.add("  ... at (s), before the contraction starts", t, f"< {ev['contract_start_s']:.2f}",
          t < ev["contract_start_s"])
    c.add("slow LOVIS seg 6 peak backflow (cm/s)", b, "[-5, -0.2]", -5.0 <= b <= -0.2)
    t = lovis["segment_6_peak_backflow_time_s"]
    c.add("  ... at (s), once it contracts", t, f"> {ev['contract_start_s']:.2f}",
          t > ev["contract_start_s"])
    h = hivis["segment_6_peak_backflow_cm_s"]
    if SEEDS == 1:
        c.add("slow HIVIS seg 6 peak backflow (cm/s): damped", h, f"|.| < {abs(b):.3f} (LOVIS)",
              abs(h) < abs(b))
    else:
        (ml, sl, vl), (mh, sh, vh) = _ensemble(out, "LOVIS_slow"), _ensemble(out, "HIVIS_slow")
        z = (abs(ml) - abs(mh)) / float(np.hypot(sl, sh))
        c.add(f"slow seg 6 peak backflow, {SEEDS}-seed means (cm/s): LOVIS", round(ml, 4),
              f"runs {[round(v, 3) for v in vl]}, SE {sl:.3f}", True)
        c.add(f"slow HIVIS seg 6 peak backflow, {SEEDS}-seed mean (cm/s): damped", round(mh, 4),
              f"|.| < {abs(ml):.3f} (LOVIS's mean); runs {[round(v, 3) for v in vh]}, SE "
              f"{sh:.3f}; LOVIS - HIVIS = {z:.1f} SE", abs(mh) < abs(ml))
    f = fast["segment_6_peak_backflow_cm_s"]
    c.add("fast LOVIS seg 6 peak backflow (cm/s): stronger", f, f"|.| > {abs(b):.3f} (slow)",
          abs(f) > abs(b))


def check_schedule(out: Path, c: Checks) -> None:
    for name in ("LOVIS_slow", "LOVIS_fast"):
        speed = CASES[name][1]
        p = _params(speed)
        sch = schedule_for(p.motility, p.geometry)
        wd = pd.read_csv(out / name / "wall_displacement.csv")
        worst, checked = 0.0, 0
        for k in range(1, 11):
            ev = sch.events(k)
            if ev["contracted_s"] > wd.time_s.max():
                continue
            d = wd[wd.segment == k]
            t, occ = d.time_s.to_numpy(), d.occlusion.to_numpy()
            worst = max(worst, abs(occ[np.argmin(abs(t - ev["contracted_s"]))] - 0.60),
                        abs(occ[np.argmin(abs(t - ev["relaxed_s"]))] + 0.20))
            checked += 1
        want = 7 if speed == "slow" else 10
        c.add(f"{name}: segments reaching -0.2 / +0.6", checked, f"== {want}", checked == want)
        c.add(f"{name}: largest miss of a target", round(worst, 4), "<= 0.05", worst <= 0.05)


def check_health(out: Path, c: Checks) -> None:
    for name in CASES:
        m = json.loads((out / name / "run.json").read_text())
        ok = (m["status"] == "complete" and m["leaked_particles"] == 0
              and m["lost_particles"] == 0)
        c.add(f"{name}: complete, none leaked or lost", m["status"], "complete, 0, 0", ok)
        c.add(f"{name}: density deviation p99.9", m["density_deviation_p999"], "<= 0.02",
              m["density_deviation_p999"] <= 0.02)
        held = suspended_fluid(out / name, _params(CASES[name][1]))["suspended_fluid_fraction"]
        c.add(f"{name}: fluid held above its level where the wall is at rest (last frame)",
              held, "<= 0.01 (a liquid at rest is level)", held <= 0.01)


def check_scanner(out: Path, c: Checks) -> None:
    run = out / "LOVIS_slow"
    work = Path(tempfile.mkdtemp(prefix="flow_quick_"))
    _cli("observe", "--run", str(run), "--out", str(work / "mri"))
    _cli("metrics", "--run", str(run), "--out", str(work / "twin"))
    _cli("metrics", "--measured", str(work / "mri"), "--out", str(work / "meas"))
    twin = pd.read_csv(work / "twin" / "metrics.csv")
    meas = pd.read_csv(work / "meas" / "metrics.csv")
    tw = twin[twin.source == "twin"].copy()
    tw["k"] = np.floor(tw.time_s / 2.0).astype(int)
    for seg in (2, 6, 10):
        m = meas[meas.segment == seg].sort_values("time_s")
        w = tw[(tw.segment == seg) & (tw.k < len(m))].groupby("k").mean(numeric_only=True)
        d = m.mean_velocity_cm_s.to_numpy() - w.mean_velocity_cm_s.to_numpy()
        bias, rms, big = float(d.mean()), float(np.sqrt((d ** 2).mean())), float(np.abs(d).max())
        c.add(f"scanner - twin, slice {seg}: bias (cm/s)", round(bias, 4), "|.| <= 0.03",
              abs(bias) <= 0.03)
        c.add(f"scanner - twin, slice {seg}: rms (cm/s)", round(rms, 4), "<= 0.06", rms <= 0.06)
        c.add(f"scanner - twin, slice {seg}: largest (cm/s)", round(big, 4), "<= 0.2", big <= 0.2)
        if seg in (2, 6):
            f_m, f_t = m.flow_rate_ml_s.to_numpy(), w.flow_rate_ml_s.to_numpy()
            ratio = float((f_m @ f_t) / (f_t @ f_t))
            c.add(f"scanner / twin flow rate, slice {seg}", round(ratio, 3), "[0.7, 1.1]",
                  0.7 <= ratio <= 1.1)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=None,
                    help="directory of the runs (kept; complete runs are reused)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a config key for every run, as `dcmdt simulate --set`")
    ap.add_argument("--seeds", type=int, default=3,
                    help="runs per fluid (slow wave) for the HIVIS-against-LOVIS check")
    args = ap.parse_args(argv)
    global SEEDS
    if args.seeds < 1:
        ap.error(f"argument --seeds has value {args.seeds}; allowed: an integer >= 1")
    SEEDS = args.seeds
    SETS[:] = args.set
    try:                                # a bad --set stops here, before any run
        _params("slow")
    except ConfigError as exc:
        ap.error(str(exc))
    out = args.out or Path(tempfile.mkdtemp(prefix="flow_quick_runs_"))
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    wall = {name: _run(out, name) for name in CASES}
    for k in range(1, SEEDS):
        for name in ("LOVIS_slow", "HIVIS_slow"):
            wall[f"{name}_seed{k}"] = _run(out, name, k)
    c = Checks()
    check_peaks(out, c)
    check_schedule(out, c)
    check_health(out, c)
    check_scanner(out, c)
    failed = [r["check"] for r in c.rows if not r["ok"]]
    print(json.dumps({"benchmark": "flow_quick", "sets": SETS, "seeds": SEEDS,
                      "runs_dir": str(out), "run_wall_s": wall,
                      "wall_s": round(time.perf_counter() - t0, 1), "checks": c.rows,
                      "failed": failed}, indent=1))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
