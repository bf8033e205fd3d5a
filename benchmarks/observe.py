"""Observation cost: one run through the synthetic PC-MRI scanner (3 slices, all frames).

    python benchmarks/observe.py --run RUN_DIR [--repeat 3]
    python benchmarks/observe.py --synthetic paper [--repeat 3]

With --synthetic a run directory of the profile's particle count is written first (frames
of a settled lattice moving with a known field, in the engine's dump format) so the paper
resolution can be timed without its tens of core-minutes of LAMMPS. Prints JSON: median wall
seconds of `observe_run`, frames, particles, peak memory (MiB). Targets (issue 4): quick <= 10 s,
paper <= 60 s; frames are streamed (memory independent of the run's length).
"""
from __future__ import annotations

import argparse
import gzip
import json
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dcmdt import geometry as geo  # noqa: E402
from dcmdt.config import load_config, resolve  # noqa: E402
from dcmdt.observation import Protocol, observe_run  # noqa: E402


def synthetic_run(profile: str, root: Path) -> Path:
    """A run directory with the profile's fluid particles, 0.25 s frames over its duration."""
    cfg = load_config(profile, {"run": {"duration_s": 60.0}})
    p = resolve(cfg)
    parts = geo.build(p.geometry, p.numerics, p.fluid.volume_ml,
                      gravity_direction=p.fluid.gravity_direction)
    fluid = parts.position_m[parts.atom_type == geo.FLUID]
    out = root / f"synthetic_{profile}"
    (out / "frames").mkdir(parents=True)
    (out / "config.json").write_text(json.dumps({"config": cfg}))
    dt = p.numerics.dt_s
    settle = int(round(p.numerics.settle_s / dt))
    every = int(round(p.run.output_interval_s / dt))
    (out / "run.json").write_text(json.dumps({"status": "complete", "seed": 1,
                                              "parameters": p.to_dict(),
                                              "geometry": parts.summary(p.geometry)}))
    n = len(fluid)
    ids = np.arange(1, n + 1)
    with gzip.open(out / "frames" / "fluid_c0000.lammpstrj.gz", "wt") as fh:
        for k in range(int(round(60.0 / p.run.output_interval_s)) + 1):
            step = settle + k * every
            t = k * p.run.output_interval_s
            v = 0.01 * np.sin(2 * np.pi * t / 20.0) * (1 - (fluid[:, 1] ** 2 + fluid[:, 2] ** 2) / 4e-4)
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n"
                     "ITEM: BOX BOUNDS ff ff ff\n0 1\n-1 1\n-1 1\n"
                     "ITEM: ATOMS id x y z vx vy vz c_rho\n")
            data = np.column_stack([ids, fluid, v, np.zeros(n), np.zeros(n),
                                    np.full(n, p.fluid.rho0_kg_m3)])
            np.savetxt(fh, data, fmt=["%d"] + ["%.6g"] * 7)
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", type=Path)
    src.add_argument("--synthetic", choices=("test", "quick", "paper"))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run = args.run or synthetic_run(args.synthetic, Path(tmp))
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            images = observe_run(run, Protocol())
            times.append(time.perf_counter() - t0)
        meta = json.loads((run / "run.json").read_text())
        frames = sum(1 for _ in (run / "frames").glob("*.gz"))
        print(json.dumps({
            "run": str(args.run) if args.run else f"synthetic {args.synthetic}",
            "profile": meta["parameters"]["run"]["profile"],
            "slices": sorted(images), "dynamics": int(next(iter(images.values()))["roi"].shape[0]),
            "fluid_particles": (meta.get("geometry") or {}).get("fluid_particles"),
            "frame_files": frames,
            "wall_seconds": [round(t, 2) for t in times],
            "median_wall_seconds": round(statistics.median(times), 2),
            "peak_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)},
            indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
