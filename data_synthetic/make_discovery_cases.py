"""Make the single-effect discovery data sets data_synthetic/discovery_<profile>/<case>/ with
`dcmdt synth` (issue 6): four effects at two magnitudes each and three seeds of no effect, all
on one condition (fast wave, LOVIS, fill 0.6), each truth run with a seed of its own
(independent of the baseline twin's and its replicates').

    python data_synthetic/make_discovery_cases.py --profile quick   # 11 truth runs, 2 at a time
    python data_synthetic/make_discovery_cases.py --profile quick --cases tilt_5 null_a

The protocol is the profile's: `test` 8 s, slices 1-3, 0.5 s dynamics (what segments 1 and 2
see in the test profile's short fast wave); `quick` the scanner's 2 s dynamics at the
workflow's slices over `discovery.duration_s` (20 s). The truth runs go to
results/<profile>/discovery_truth/<case>/ (not committed; `--runs` of synth); the data sets
record their truth in truth.json, which the discovery never reads. data_synthetic/discovery_test
was made by these commands at commit 0b06167 and remade on 2026-12-22 with that day's default
numerics (docs/engine.md 6a, item 2); its truth.json files name the code version.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# case -> (effects, seed). Rheology: a power law through the fluid's Newtonian viscosity
# (LOVIS 26 mPa s) at discovery.rheology_reference_shear_s = 27 1/s: K = 0.026 x 27^(1 - n).
CASES = {                   # the rheology truths (the costliest: 495 s against ≈ 400 s) first
    "rheology_0.5": (["rheology=power_law", "rheology.n=0.5", "rheology.K=0.1351"], 31),
    "rheology_0.7": (["rheology=power_law", "rheology.n=0.3", "rheology.K=0.26117"], 32),
    "timing_0.5": (["timing_offset_s=0.5"], 13),
    "timing_1.0": (["timing_offset_s=1.0"], 14),
    "occlusion_0.75": (["occlusion_scale=0.75"], 16),
    "tilt_5": (["tilt_deg=5"], 17),
    "tilt_10": (["tilt_deg=10"], 18),
    "occlusion_1.15": (["occlusion_scale=1.15"], 19),
    "null_a": ([], 21),
    "null_b": ([], 22),
    "null_c": ([], 23),
}
CONDITION = ["--speed", "fast", "--fluid", "LOVIS", "--fill", "0.6"]
PROTOCOL = {
    "test": ["--duration", "8", "--segments", "1,2,3", "--dynamic-s", "0.5"],
    "quick": ["--duration", "20"],
}


def command(profile: str, case: str) -> list[str]:
    effects, seed = CASES[case]
    return [sys.executable, "-m", "dcmdt.cli", "synth", "--profile", profile, *CONDITION,
            *PROTOCOL[profile], *(a for e in effects for a in ("--effect", e)),
            "--seed", str(seed), "--ranks", "1", "--quiet",
            "--runs", str(ROOT / "results" / profile / "discovery_truth" / case),
            "--out", str(ROOT / "data_synthetic" / f"discovery_{profile}" / case)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--profile", choices=sorted(PROTOCOL), required=True)
    ap.add_argument("--cases", nargs="*", choices=sorted(CASES), default=list(CASES))
    ap.add_argument("--jobs", type=int, default=2, help="truth runs at a time (one core each)")
    args = ap.parse_args()

    def one(case: str) -> tuple[str, int, str]:
        proc = subprocess.run(command(args.profile, case), cwd=ROOT, capture_output=True, text=True)
        return case, proc.returncode, proc.stdout + proc.stderr

    failed = []
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for case, rc, out in pool.map(one, args.cases):
            print(f"{case}: {'ok' if rc == 0 else f'FAILED ({rc})'}", flush=True)
            if rc:
                failed.append(case)
                print(out[-3000:], file=sys.stderr)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
