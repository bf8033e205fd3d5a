"""Discrepancy discovery (SPEC 4, issue 6): where the twin and a measurement disagree, which
missing effect explains it, its calibrated size, and how much of the gap it closes.

Method (docs/discovery.md):
1. Observables, per condition, slice and dynamic, from the measured maps and from the twin seen
   by the same scanner in expectation over its noise (_through_scanner): ROI-mean velocity,
   wetted area, bottom-wall shear rate.
2. Noise: replicate baselines (other seeds of the perturbed start; `replicates`, 3) and the
   baseline measure the twin's own chaotic spread, the run-to-run variance v; sigma^2 of a
   difference = (2 v for one run, (1 + 1/R) v for a mean of R) + the scanner noise's variance
   + a model-form floor.
3. Signatures: one run per candidate at its probe magnitude, with the baseline's seed (common
   random numbers), s_k = (y_k - y_0) / probe; a weak one (signal-to-noise below
   `signature_snr_refine`) in contention (evidence in a selection) is averaged over
   `signature_seeds` such pairs, the further ones at the first replicates' seeds; the MRI
   background offset is analytic.
4. Selection on the calibration dynamics (even-numbered): the residual against the mean of the
   replicates no probe shares a seed with, standardised, projected on each signature
   (1 parameter), chi^2 and BIC against the no-effect model, the evidence scaled by the
   dispersion of the residual after all resolved signatures fitted at once; the winner must
   lower BIC by
   `bic_threshold`, else the verdict is "none". Candidates within `confound_chi2` of the
   winner are reported as not told apart.
5. Calibration with the real simulator: a run at the linear estimate, then (if needed) a run at
   the minimum of the parabola of chi^2 through theta = 0 (the mean over the no-effect runs),
   the probe and that run. A point the density bound stops takes every point, theta = 0
   included, to STIFFEN_C0 x the speed of sound.
6. Verification on the held-out dynamics (odd-numbered): TSS and chi^2 before and after, the
   twin before and after each the mean of its runs at the `signature_seeds` pair seeds
   (common random numbers): a calibration made at one seed has its best point run at the
   others.
"""
from __future__ import annotations

import contextlib
import fcntl
import math
import os
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import lammps_env, measured, metrics, observation
from .config import ConfigError, load_config, merge_overrides, resolve
from .effects import effect_override
from .jsonio import write_json

OBSERVABLES = ("mean_velocity_cm_s", "wetted_area_cm2", "bottom_wall_shear_rate_s")
# A calibration point stopped by the density bound is run again, with every other point of the
# calibration, at this many times the numerics' speed of sound (the stop's remedy; doubling c0
# moves the validation metrics by <= 5 %, docs/engine.md 6c, and costs ~1.8x per run)
STIFFEN_C0 = 2.0
PHASES = ("before", "during", "after")          # local contraction of the slice's segment
# MPI ranks of every discovery run (Simulator): one realisation per config, whatever the cores
RANKS = 1


@dataclass(frozen=True)
class Candidate:
    """One missing effect of the library: theta = 0 is the baseline twin."""
    name: str
    probe: float
    bounds: tuple[float, float]

    @property
    def scanner(self) -> bool:
        return self.name == "mri_background_offset"

    def effects(self, theta: float, eta_newtonian: float, gamma_ref: float,
                segments: int) -> list[str]:
        """`--effect` items of the twin with this candidate at theta."""
        t = float(theta)
        if self.name == "rheology":
            return ["rheology=power_law", f"rheology.n={1.0 - t:.6g}",
                    f"rheology.K={eta_newtonian * gamma_ref ** t:.6g}"]
        if self.name in ("occlusion_scale", "membrane_stiffness_scale"):
            return [f"{self.name}={1.0 + t:.6g}"]
        if self.name == "segment_irregularity":
            return ["segment_irregularity=" + ",".join(
                f"{1.0 + t if k % 2 else 1.0 - t:.6g}" for k in range(1, segments + 1))]
        if self.scanner:
            return []
        return [f"{self.name}={t:.6g}"]

    def parameters(self, theta: float, eta_newtonian: float, gamma_ref: float) -> dict:
        """The calibrated parameter in the extension's own terms."""
        t = float(theta)
        if self.name == "rheology":
            return {"rheology.n": round(1.0 - t, 5),
                    "rheology.K": round(eta_newtonian * gamma_ref ** t, 6),
                    "theta": round(t, 5)}
        if self.name in ("occlusion_scale", "membrane_stiffness_scale"):
            return {self.name: round(1.0 + t, 5), "theta": round(t, 5)}
        if self.name == "segment_irregularity":
            return {"odd_segment_factor": round(1.0 + t, 5),
                    "even_segment_factor": round(1.0 - t, 5), "theta": round(t, 5)}
        return {self.name if not self.scanner else "mri_background_offset_cm_s": round(t, 5),
                "theta": round(t, 5)}


def candidates(cfg: dict, library: Sequence[str] | None = None) -> list[Candidate]:
    """The library with the bounds the twin can run: a timing offset cannot start the wave
    before the settling phase ends (>= -motility.start_s; the config's check), so at the
    default start 0 it is one-sided and has no mirror (measured: the tilt 10 deg case at the
    quick profile stopped on a mirrored -0.5 s run). `library`: only these candidates (each
    costs its signature runs; the ones a user has ruled out need not be simulated)."""
    known = cfg["discovery"]["candidates"]
    if library is not None:
        unknown = sorted(set(library) - set(known))
        if unknown or not library:
            raise ConfigError(f"argument --candidates has value {','.join(library)!r}; allowed: a "
                              f"non-empty comma-separated subset of {', '.join(known)}")
    out = []
    for name, c in known.items():
        if library is not None and name not in library:
            continue
        lo, hi = float(c["bounds"][0]), float(c["bounds"][1])
        if name == "timing_offset_s":
            lo = max(lo, -float(cfg["motility"]["start_s"]))
        out.append(Candidate(name, float(c["probe"]), (lo, hi)))
    return out


def condition_overrides(condition: dict, cfg: dict) -> dict:
    """Config overrides of a measured condition: its named wave when the speed matches the
    config's, else a custom wave of the measured speed."""
    name, v = condition["speed"], condition.get("speed_cm_s")
    over = {"run": {"fluid": condition["fluid"], "fill": float(condition["fill"])}}
    known = cfg["motility"]["speed_m_s"].get(name)
    if v is None or (known is not None and abs(known * 100 - v) < 1e-9):
        over["run"]["speed"] = name
    else:
        custom = f"{v:g}cm_s"
        over["run"]["speed"] = custom
        over["motility"] = {"speed_m_s": {custom: v / 100.0}}
    return over


def load_data_sets(path: Path) -> list[measured.MeasuredDataSet]:
    """One data set (a directory with manifest.json) or a directory of them; discovery reads
    velocity maps (where the twin and the measurement disagree, voxel by voxel)."""
    path = Path(path)
    if (path / "manifest.json").exists():
        found = [path]
    elif not path.is_dir():
        raise measured.MeasuredDataError(f"{path}: no such data set directory")
    else:
        found = sorted(d for d in path.iterdir() if (d / "manifest.json").exists())
    if not found:
        raise measured.MeasuredDataError(f"{path}: holds no data set (no manifest.json in it or "
                                         "in its subdirectories)")
    sets = [measured.load(d) for d in found]
    for ds in sets:
        if ds.kind != "maps":
            raise measured.MeasuredDataError(
                f"{ds.path / 'manifest.json'}: field 'kind' has value {ds.kind!r}; allowed for "
                "discovery: 'maps' (it compares velocity maps; a metrics-only data set enters "
                "the validation workflow, not discovery)")
    return sets


def twin_protocol(ds: measured.MeasuredDataSet, n_dynamics: int) -> observation.Protocol:
    """The measurement's scanner for the first `n_dynamics` dynamics, noise off (the twin's
    maps; its noise is added in expectation by _through_scanner)."""
    pr = ds.protocol
    dyn = float(pr["dynamic_duration_s"])
    return observation.Protocol(
        segments=tuple(sorted(ds.slices)), slice_thickness_m=pr["slice_thickness_mm"] / 1000.0,
        voxel_m=ds.voxel_m, matrix=int(pr["matrix"][0]), dynamic_s=dyn, dynamics=n_dynamics,
        first_dynamic_start_s=float(ds.dynamic_times_s[0]) - dyn / 2,
        venc_cm_s=float(pr["venc_cm_s"]), noise=False)


def _observables(velocity: dict, roi: dict, voxel_m: float, times) -> dict[str, np.ndarray]:
    """Arrays (slices, dynamics) of each observable; the voxel maps ride along for the map."""
    segs = sorted(velocity)
    out = {k: np.zeros((len(segs), len(times))) for k in OBSERVABLES}
    for i, seg in enumerate(segs):
        rows = metrics.map_metrics(velocity[seg][: len(times)].astype(float),
                                   roi[seg][: len(times)], voxel_m, np.asarray(times), seg, "x")
        for d, r in enumerate(rows):
            out["mean_velocity_cm_s"][i, d] = r["mean_velocity_cm_s"]
            out["wetted_area_cm2"][i, d] = r["samples"] * (voxel_m * 100) ** 2
            out["bottom_wall_shear_rate_s"][i, d] = r["bottom_wall_shear_rate_s"]
    return out


@dataclass
class Observed:
    values: dict[str, np.ndarray]           # observable -> (slices, dynamics)
    velocity: dict[int, np.ndarray]         # segment -> (dynamics, rows, cols)
    roi: dict[int, np.ndarray]
    # a twin's: the variance of each observable over the scanner's noise (_through_scanner)
    scanner_var: dict[str, np.ndarray] | None = None


# The twin seen through the scanner in expectation: the mean over SCANNER_REALISATIONS
# realisations of the scanner's documented noise (SPEC 2) added to its maps, the same seeded
# realisations for every run (common random numbers: they cancel in a signature). The noise
# does not average out of every observable: it biases the bottom-wall shear rate upward
# (measured at the quick profile, segment 10, fluid at rest: 0.005 -> 0.039 1/s, sd 0.004),
# which a noise-free twin left in every null's residual (dispersion 5.8-8.6; docs/discovery.md).
SCANNER_REALISATIONS = 32        # the variance's own sampling error +-25 %; 25 ms each at quick
SCANNER_SEED = 20261222


def _through_scanner(vel: dict, roi: dict, protocol: observation.Protocol
                     ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(mean, variance) of each observable over the scanner noise's realisations, the noise
    added to the phase and wrapped as the forward model does (observation.phase_velocity)."""
    rng = np.random.default_rng(SCANNER_SEED)
    # the scanner's documented voxel noise (SPEC 2), as σ took it before the realisations
    pr, venc = observation.Protocol, protocol.venc_cm_s
    times = protocol.dynamic_times_s()
    runs = []
    for _ in range(SCANNER_REALISATIONS):
        noisy = {}
        for seg in sorted(vel):
            noise = rng.normal(pr.noise_mean_cm_s, pr.noise_std_cm_s, size=vel[seg].shape)
            with np.errstate(invalid="ignore"):
                wrapped = observation.phase_velocity(np.pi * (vel[seg] + noise) / venc, venc)
            noisy[seg] = np.where(roi[seg], wrapped, np.nan)
        runs.append(_observables(noisy, roi, protocol.voxel_m, times))
    stack = {k: np.stack([r[k] for r in runs]) for k in OBSERVABLES}
    return ({k: v.mean(axis=0) for k, v in stack.items()},
            {k: v.var(axis=0, ddof=1) for k, v in stack.items()})


def observe_measured(ds: measured.MeasuredDataSet, n: int) -> Observed:
    vel = {s: sl.velocity_cm_s[:n] for s, sl in ds.slices.items()}
    roi = {s: sl.roi[:n] for s, sl in ds.slices.items()}
    return Observed(_observables(vel, roi, ds.voxel_m, ds.dynamic_times_s[:n]), vel, roi)


def _observation_key(run_dir: Path, protocol: observation.Protocol) -> str:
    """What a twin observation depends on: the protocol, the run (its config hash and finish
    time: a rerun changes it) and the code that observes (scanner, metrics, observables)."""
    import hashlib
    import inspect
    import json
    meta = json.loads((Path(run_dir) / "run.json").read_text())
    h = hashlib.sha256(json.dumps(protocol.to_dict(), sort_keys=True).encode())
    h.update(f"{meta.get('config_hash')}|{meta.get('finished')}".encode())
    for src in (observation, metrics):
        h.update(Path(src.__file__).read_bytes())
    h.update(inspect.getsource(_observables).encode())
    h.update(inspect.getsource(_through_scanner).encode())
    h.update(f"{SCANNER_REALISATIONS}|{SCANNER_SEED}".encode())
    return h.hexdigest()[:20]


def observe_twin(run_dir: Path, protocol: observation.Protocol) -> Observed:
    """The twin seen through `protocol`. Cached beside the run (`observed/KEY.npz`, written
    whole or not at all): the shared runs of a condition serve every data set of it, and
    observing one costs seconds (measured: 2.6 s at the test profile, 22 s for the nine of a
    discovery)."""
    key = _observation_key(run_dir, protocol)
    cache = Path(run_dir) / "observed" / f"{key}.npz"
    with _lock_for(cache):
        if cache.exists():
            with np.load(cache) as z:
                segs = [int(x) for x in z["segments"]]
                return Observed({k: z[f"value_{k}"] for k in OBSERVABLES},
                                {s: z[f"velocity_{s}"] for s in segs},
                                {s: z[f"roi_{s}"] for s in segs},
                                {k: z[f"scanner_var_{k}"] for k in OBSERVABLES})
        images = observation.observe_run(run_dir, protocol)
        vel = {s: np.where(im["roi"], im["velocity_cm_s"].astype(float), np.nan)
               for s, im in images.items()}
        roi = {s: im["roi"] for s, im in images.items()}
        mean, var = _through_scanner(vel, roi, protocol)
        obs = Observed(mean, vel, roi, var)
        try:
            cache.parent.mkdir(exist_ok=True)
            tmp = cache.with_suffix(f".{os.getpid()}.tmp.npz")
            np.savez(tmp, segments=np.array(sorted(vel)),
                     **{f"value_{k}": v for k, v in obs.values.items()},
                     **{f"scanner_var_{k}": v for k, v in obs.scanner_var.items()},
                     **{f"velocity_{s}": v for s, v in vel.items()},
                     **{f"roi_{s}": r for s, r in roi.items()})
            os.replace(tmp, cache)
        except OSError:                 # a read-only run directory: observe again next time
            pass
        return obs


_LOCKS: dict[str, threading.Lock] = {}
_LOCKS_GUARD = threading.Lock()


def _lock_for(path: Path) -> threading.Lock:
    with _LOCKS_GUARD:
        return _LOCKS.setdefault(str(Path(path).resolve()), threading.Lock())


@contextlib.contextmanager
def _run_lock(out: Path) -> Iterator[None]:
    """One run directory made by one caller at a time: the threads of this process (a
    threading lock) and other processes (an advisory lock on OUT's sibling `.NAME.lock`, which
    the system releases if its holder dies) -- discoveries side by side, as the workflow's
    `discover` jobs sharing one directory of runs, each wait for a run another is making and
    then reuse it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with _lock_for(out), open(out.parent / f".{out.name}.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


class Simulator:
    """The real twin for one condition: named runs (reused when complete, resumed when not),
    `jobs` at a time, each on one MPI rank, whatever the batch: another rank count is another
    realisation of the same chaotic run (the decomposition moves coordinates by rounding
    errors), so a run's outcome, and a verdict, then depended on which runs a discovery found
    made and how many cores it had (measured: `null_b`'s rheology read ΔBIC 10.8 and 7.8 with
    one refinement run made alone on two ranks or beside another on one; docs/discovery.md).
    A run made on other ranks (by older dcmdt, which gave a lone run the idle cores) is
    refused by name."""

    def __init__(self, profile: str, condition: dict, duration_s: float, runs_dir: Path,
                 seed: int | None = None, jobs: int = 2, quiet: bool = True):
        self.profile, self.condition, self.duration = profile, condition, duration_s
        self.runs_dir, self.jobs, self.quiet = Path(runs_dir), max(1, jobs), quiet
        base = load_config(profile)
        self.base_overrides = merge_overrides(condition_overrides(condition, base),
                                              {"run": {"duration_s": float(duration_s)}})
        cfg = load_config(profile, self.base_overrides)
        self.seed = int(cfg["run"]["seed"] if seed is None else seed)
        p = resolve(cfg)
        self.eta_newtonian = p.fluid.viscosity_pa_s
        self.segments = p.geometry.segments
        self.numerics_set, self.c0_m_s = p.numerics.name, p.numerics.c0_m_s
        self.runs: list[str] = []          # simulated by this call
        self.used: set[str] = set()        # every run the verdict rests on

    def config(self, effects: list[str], seed: int, numerics: dict | None = None) -> dict:
        """The config of a run with these effects at this seed; `numerics`: an override of the
        numerics set's keys (the calibration's stiffened c0)."""
        over = merge_overrides(self.base_overrides, {"run": {"seed": int(seed)}})
        for item in effects:
            over = merge_overrides(over, effect_override(item))
        if numerics:
            over = merge_overrides(over, {"numerics": {self.numerics_set: numerics}})
        cfg = load_config(self.profile, over)
        resolve(cfg)
        return cfg

    def run(self, named: dict[str, tuple[list[str], int]],
            numerics: dict | None = None) -> dict[str, Path]:
        """Run every named (effects, seed); configs are validated before any run starts."""
        from .runner import ensure_run
        cfgs = {name: self.config(eff, seed, numerics) for name, (eff, seed) in named.items()}

        def one(name: str) -> Path:
            out = self.runs_dir / name
            with _run_lock(out):                # discoveries side by side may want one run
                return _one(name, out)

        def _one(name: str, out: Path) -> Path:
            _refuse_other_ranks(out)
            if ensure_run(resolve(cfgs[name]), cfgs[name], out, ranks=RANKS,
                          quiet=self.quiet)[1]:
                self.runs.append(name)
            self.used.add(name)
            return out
        # Ctrl-C or SIGTERM reach this thread only: the runs in the workers are stopped and
        # recorded as interrupted (their LAMMPS run in sessions of their own, which a Ctrl-C
        # does not reach -- measured: it took effect only once the runs in flight had finished,
        # 2.5 min at the test profile, and a SIGTERM left them marked running)
        lammps_env.allow_runs()
        pool = ThreadPoolExecutor(max_workers=self.jobs)
        futures = {name: pool.submit(one, name) for name in cfgs}
        try:
            return {name: f.result() for name, f in futures.items()}
        except KeyboardInterrupt:
            for f in futures.values():
                f.cancel()
            lammps_env.stop_all()
            raise
        finally:
            pool.shutdown(wait=True)


def _refuse_other_ranks(out: Path) -> None:
    """A run of `out` made (or begun) on another rank count than RANKS is another realisation:
    neither reused nor resumed."""
    from .runner import RunDirectory
    status = RunDirectory(out).status() or {}
    if status and status.get("ranks", RANKS) != RANKS:
        raise ConfigError(f"run directory '{out}' holds a {status.get('status')} run made on "
                          f"{status['ranks']} MPI ranks; discovery runs are made on {RANKS} so "
                          "that a verdict does not depend on the cores it ran on (another rank "
                          "count is another realisation of the chaotic flow); allowed: remove "
                          "that run directory, or give another --runs directory")


def _residual_vector(states: list, mask_of, twin_of, sigma_of) -> np.ndarray:
    """Standardised residual of every condition stacked (measurement - twin values, over
    sigma_of), on the dynamics mask_of selects."""
    return np.concatenate([
        _stack({k: (st.meas.values[k] - twin_of(st)[k]) / sigma_of(st)[k]
                for k in OBSERVABLES}, mask_of(st)) for st in states])


def _chi2_on(states: list, mask_of, twin: dict, sigma: dict) -> float:
    """chi2 of every condition's twin (condition -> Observed) on the dynamics mask_of selects,
    standardised by sigma (condition -> observable -> array)."""
    rr = np.nan_to_num(_residual_vector(states, mask_of, lambda st: twin[st.name].values,
                                        lambda st: sigma[st.name]))
    return float(rr @ rr)


def _split(n_dyn: int) -> tuple[np.ndarray, np.ndarray]:
    idx = np.arange(n_dyn)
    return idx % 2 == 0, idx % 2 == 1            # calibration, held-out


def _stack(values: dict[str, np.ndarray], mask: np.ndarray) -> np.ndarray:
    return np.concatenate([values[k][:, mask].ravel() for k in OBSERVABLES])


def _run_variance(runs: list[Observed]) -> dict[str, np.ndarray]:
    """Per observable, (slices, dynamics): the twin's run-to-run variance, the sample variance
    (ddof 1) over runs that differ only in the seed of their perturbed start (the baseline and
    the replicates); 0 where a run has no value. Two runs give half their squared difference."""
    return {k: np.nan_to_num(np.var(np.stack([r.values[k] for r in runs]), axis=0, ddof=1))
            for k in OBSERVABLES}


def _sigma(run_var: dict[str, np.ndarray], base: Observed, floor: float, window: int,
           runs_factor: float = 2.0) -> dict[str, np.ndarray]:
    """Per-observable, per-slice, per-dynamic sigma of a twin-vs-measurement difference: the
    run-to-run variance `run_var` times `runs_factor` (2 for measurement minus one run: twin
    and truth are two independent starts; 1 + 1/R against the mean of R replicates), averaged
    over `window` neighbouring dynamics (the spread is 10-50x larger during a local
    contraction than before it: measured, docs/discovery.md), the scanner's noise (one
    realisation in the measurement: the baseline's variance over the scanner's noise,
    _through_scanner) and the model-form floor."""
    sig = {}
    kernel = np.ones(max(1, window))
    for k in OBSERVABLES:
        d2 = runs_factor * run_var[k]
        local = np.array([np.convolve(row, kernel, mode="same")
                          / np.convolve(np.ones_like(row), kernel, mode="same") for row in d2])
        rms = np.sqrt(np.nanmean(base.values[k] ** 2))
        sig[k] = np.sqrt(local + np.nan_to_num(base.scanner_var[k]) + (floor * rms) ** 2)
    return sig


def _mean_of(runs: list[Observed]) -> dict[str, np.ndarray]:
    return {k: np.mean(np.stack([r.values[k] for r in runs]), axis=0) for k in OBSERVABLES}


def _mean_observed(runs: list[Observed]) -> Observed:
    """The observables averaged over runs (one run: itself); the voxel maps are the first's."""
    if len(runs) == 1:
        return runs[0]
    return Observed(_mean_of(runs), runs[0].velocity, runs[0].roi, runs[0].scanner_var)


def _replicate_runs(replicates: int) -> list[str]:
    """Run names of the replicate baselines (the first keeps its old name: runs are reused)."""
    return ["replicate"] + [f"replicate_{j + 1}" for j in range(1, replicates)]


def _at_pair_seeds(tag: str, pair_seeds: list[int], first: int, last: int) -> dict[str, int]:
    """Run names of `tag` at the pair seeds first..last-1 and their seeds: the baseline's seed
    keeps the bare tag, the j-th replicate's is `tag_with_<replicate run>` (runs are reused by
    name: signature, mirrored and calibration runs share this convention)."""
    names = ["baseline"] + _replicate_runs(len(pair_seeds))
    return {tag + (f"_with_{names[j]}" if j else ""): pair_seeds[j]
            for j in range(first, min(last, len(pair_seeds)))}


def _probe_run(c: Candidate, value: float | None = None) -> str:
    """Run name of the candidate's signature run at its probe (or at `value`: the mirror)."""
    return f"probe_{c.name}_{c.probe if value is None else value:+g}"


def _mirror_of(c: Candidate) -> float:
    """The probe mirrored through the baseline, held to the bounds (0 = no mirror there)."""
    m = min(max(-c.probe, c.bounds[0]), c.bounds[1])
    return m if m * c.probe < 0 else 0.0


def select(r: np.ndarray, signatures: dict[str, np.ndarray], bounds: dict[str, tuple],
           bic_threshold: float, confound_chi2: float,
           signature_snr: dict[str, float] | None = None, snr_min: float = 0.0,
           deattenuate: dict[str, float] | None = None) -> dict:
    """Rank the candidates on the standardised residual r (no-effect chi^2 = |r|^2).
    A simulated signature is the difference of two chaotic runs: where it is no larger than
    the twin's own run-to-run difference (signal-to-noise `signature_snr` below `snr_min`) it
    fits noise as well as any effect, so the candidate is reported as unresolved and never
    named. The evidence is scaled by the residual's own dispersion (quasi-likelihood, as an F
    test estimates the variance from the residual): sigma from a few runs and residuals
    correlated over neighbouring dynamics leave the null chi2 / n at 0.7-2.4 (measured), which
    a known-variance test would read as evidence. The dispersion is that of the largest model,
    every resolved signature fitted at once, phi = max(1, chi2_all / (n - p)) with p their
    rank (the error variance of Mallows' Cp): after the best single fit, a second effect in
    the data counts as noise and divides every candidate's evidence (the workflow's synthetic
    DCM, three effects at once: timing's delta BIC 12.2 at phi 1.60 after the best fit, 13.6
    at 1.47 from all; docs/discovery.md). `dispersion_best_fit`, chi2_best / (n - 1), is
    reported beside it."""
    from scipy.stats import chi2 as chi2_dist
    n = r.size
    chi0 = float(r @ r)
    snr = signature_snr or {}
    scores = {}
    for name, s in signatures.items():
        ss = float(s @ s)
        theta = float(s @ r) / ss if ss > 0 else 0.0
        theta = min(max(theta, bounds[name][0]), bounds[name][1])
        res = r - theta * s
        chi = float(res @ res)
        dchi = chi0 - chi
        est = theta * (deattenuate or {}).get(name, 1.0)
        est = min(max(est, bounds[name][0]), bounds[name][1])
        scores[name] = {"theta_linear": round(est, 5), "theta_least_squares": round(theta, 5),
                        "chi2": round(chi, 3),
                        "delta_chi2": round(dchi, 3),
                        "signature_norm": round(math.sqrt(ss), 4),
                        "signature_snr": round(snr.get(name, math.inf), 3)
                        if math.isfinite(snr.get(name, math.inf)) else None,
                        "resolved": snr.get(name, math.inf) >= snr_min}
    first = lambda k: (not scores[k]["resolved"], scores[k]["chi2"])
    phi_best = max(1.0, scores[min(scores, key=first)]["chi2"] / max(n - 1, 1)) if scores else 1.0
    resolved = [k for k in scores if scores[k]["resolved"]]
    if resolved:
        sig = np.column_stack([signatures[k] for k in resolved])
        coef, _, rank, _ = np.linalg.lstsq(sig, r, rcond=None)
        res = r - sig @ coef
        phi = max(1.0, float(res @ res) / max(n - rank, 1))
    else:
        phi = phi_best
    for sc in scores.values():
        d = sc["delta_chi2"] / phi
        sc["delta_bic"] = round(d - math.log(n), 3)
        sc["p_likelihood_ratio"] = float(chi2_dist.sf(max(d, 0.0), 1))
    # a noisy signature fits noise better than an exact one: its BIC threshold grows by
    # SNR / (SNR - 1), the factor by which its noise inflates s.s
    for name, sc in scores.items():
        v = snr.get(name, math.inf)
        sc["bic_threshold"] = round(bic_threshold * (v / (v - 1.0) if math.isfinite(v) and v > 1
                                                     else 1.0), 3)
    passes = lambda k: scores[k]["resolved"] and scores[k]["delta_bic"] >= scores[k]["bic_threshold"]
    ranked = sorted(scores, key=first)
    best = ranked[0]
    named = passes(best)
    confounded = [k for k in ranked[1:] if passes(k)
                  and (scores[k]["chi2"] - scores[best]["chi2"]) / phi < confound_chi2] if named else []
    names = list(signatures)
    cos = {}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            na, nb = np.linalg.norm(signatures[a]), np.linalg.norm(signatures[b])
            if na > 0 and nb > 0:
                cos[f"{a}|{b}"] = round(float(signatures[a] @ signatures[b] / (na * nb)), 3)
    return {"n_observations": n, "chi2_no_effect": round(chi0, 3), "dispersion": round(phi, 4),
            "dispersion_best_fit": round(phi_best, 4),
            "scores": scores,
            "ranking": ranked, "effect": best if named else "none", "confounded_with": confounded,
            "signature_cosine": cos}


def weak_in_contention(sel: dict, weak: set[str], done: set[str]) -> list[str]:
    """The weak signatures (one seed) a selection puts in contention: evidence, delta BIC > 0,
    resolved or not, and not refined (or mirrored, at every seed) already. Only these are
    refined (docs/discovery.md, step 3)."""
    return [k for k in sel["ranking"] if k in weak and k not in done
            and sel["scores"][k]["delta_bic"] > 0]


def to_mirror(sel: dict, cands: dict, done: set[str]) -> list[str]:
    """The candidates a selection puts in contention whose theta lies on the other side of
    the baseline than their probe, not mirrored already: each is re-scored with runs at the
    mirrored probe (docs/discovery.md, step 5). A response that is not odd in theta (a
    contracted lumen's area goes as (1 - occlusion)^2) is mis-scaled and mis-shaped by the
    one-sided signature, which then loses to a wrong candidate (measured at the quick profile:
    occlusion x 0.75 ranked second, delta BIC 8.0, behind the power law's 33.6). In contention:
    one of the two best with evidence (delta BIC > 0), or any candidate whose evidence passes
    its own threshold (it could be named) -- the two best alone missed occlusion x 0.75 in the
    whole library at the test profile, third with delta BIC 30.8 behind segment irregularity's
    mirrored 112 and the timing offset's 66.9 (2026-12-22). A null data set's also-rans, with
    no evidence that passes, cost no runs."""
    sc = sel["scores"]
    top = set(sel["ranking"][:2])
    return [k for k in sel["ranking"] if k not in done and not cands[k].scanner
            and _mirror_of(cands[k]) != 0.0
            and sc[k]["theta_least_squares"] * cands[k].probe < 0 and sc[k]["resolved"]
            and (sc[k]["delta_bic"] >= sc[k]["bic_threshold"]
                 or (k in top and sc[k]["delta_bic"] > 0))]


def _parabola_minimum(points: list[tuple[float, float]], bounds: tuple[float, float]) -> float | None:
    """theta minimising the parabola through three (theta, chi2) points, within the bounds and
    the points' span widened by half of it."""
    (a, fa), (b, fb), (c, fc) = sorted(points)
    den = (b - a) * (fb - fc) - (b - c) * (fb - fa)
    if abs(den) < 1e-300:
        return None
    num = (b - a) ** 2 * (fb - fc) - (b - c) ** 2 * (fb - fa)
    t = b - 0.5 * num / den
    curv = fa / ((a - b) * (a - c)) + fb / ((b - a) * (b - c)) + fc / ((c - a) * (c - b))
    if curv <= 0:
        return None
    span = c - a
    return float(min(max(t, a - span / 2, bounds[0]), c + span / 2, bounds[1]))


def _bracket_point(points: list[tuple[float, float]], bounds: tuple[float, float],
                   wide: float = 1.5) -> float | None:
    """The calibration's bracketing point (`calibration_runs: 3`): where the best of the
    (theta, chi2) points run lies between two others and the wider of its two intervals is
    more than `wide` times its own |theta|, the golden-section point of that interval (0.382 of
    it from the best point), within the bounds; else None. A parabola through points that far
    apart can sit beside the best point while chi2's minimum lies well inside the wide side:
    at the quick profile the timing 0.5 s case's parabola through theta = 0, 0.329 and the
    probe 1.0 had its minimum at 0.344 (docs/discovery.md, 2026-12-24)."""
    pts = sorted(p for p in points if math.isfinite(p[1]))
    k = min(range(len(pts)), key=lambda i: pts[i][1]) if pts else 0
    if not 0 < k < len(pts) - 1:
        return None
    t, left, right = pts[k][0], pts[k - 1][0], pts[k + 1][0]
    side = right if right - t >= t - left else left
    if abs(side - t) <= wide * abs(t):
        return None
    return float(min(max(t + 0.381966 * (side - t), bounds[0]), bounds[1]))


def _phase_of(schedule, seg: int, t: float) -> str:
    ev = schedule.events(seg)
    if t < ev["contract_start_s"]:
        return "before"
    return "during" if t < ev["released_s"] else "after"


def disagreement(meas: Observed, base: Observed, sigma: dict, segs: list[int], times,
                 schedule, condition: str) -> list[dict]:
    """Where twin and measurement disagree, by segment, phase, observable and slice region:
    chi2 per degree of freedom of the standardised residual; flagged beyond p < 0.01."""
    from scipy.stats import chi2 as chi2_dist
    rows = []
    for i, seg in enumerate(segs):
        phase = np.array([_phase_of(schedule, seg, t) for t in times])
        for ph in PHASES:
            m = phase == ph
            if not m.any():
                continue
            for k in OBSERVABLES:
                res = meas.values[k][i, m] - base.values[k][i, m]   # NaN where a slice is dry
                z = res / sigma[k][i, m]
                dof = int(np.isfinite(z).sum())
                c = float(np.nansum(z ** 2))
                rows.append({"condition": condition, "segment": seg, "phase": ph,
                             "observable": k, "region": "slice", "n": dof,
                             "mean_residual": round(float(np.nanmean(res)), 5)
                             if np.isfinite(res).any() else None,
                             "chi2_per_dof": round(c / max(dof, 1), 3),
                             "flagged": bool(dof and chi2_dist.sf(c, dof) < 0.01)})
            # regions of the slice: the velocity residual in the bottom-wall layer, the lower and
            # the upper half of the wetted lumen (voxels wetted in both)
            both = meas.roi[seg][m] & base.roi[seg][m]
            diff = np.where(both, meas.velocity[seg][m] - base.velocity[seg][m], np.nan)
            rows_idx = np.arange(both.shape[-2])[None, :, None]
            wet = both.sum(axis=(1, 2), keepdims=True)
            centre = np.where(wet > 0, (rows_idx * both).sum(axis=(1, 2), keepdims=True)
                              / np.maximum(wet, 1), np.nan)      # NaN: no voxel wet in both
            regions = {"bottom_wall_layer": metrics.bottom_layer(both),
                       "lower_half": both & (rows_idx >= centre),
                       "upper_half": both & (rows_idx < centre)}
            s = float(np.nanmean(sigma["mean_velocity_cm_s"][i, m]))
            for name, mask in regions.items():
                per_dyn = np.array([np.nanmean(diff[d][mask[d]]) if mask[d].any() else np.nan
                                    for d in range(diff.shape[0])])
                z = per_dyn / s
                dof = int(np.isfinite(z).sum())
                c = float(np.nansum(z ** 2))
                rows.append({"condition": condition, "segment": seg, "phase": ph,
                             "observable": "mean_velocity_cm_s", "region": name, "n": dof,
                             "mean_residual": round(float(np.nanmean(per_dyn)), 5) if dof else None,
                             "chi2_per_dof": round(c / max(dof, 1), 3),
                             "flagged": bool(dof and chi2_dist.sf(c, dof) < 0.01)})
    return rows


@dataclass
class ConditionState:
    ds: measured.MeasuredDataSet
    name: str
    sim: Simulator
    protocol: observation.Protocol
    meas: Observed
    base: Observed
    reps: list[Observed]           # the replicate baselines (other seeds, no effect)
    pair_seeds: list[int]          # seeds of the no-effect runs a signature is paired with
    run_var: dict                  # the twin's run-to-run variance (baseline and replicates)
    sigma: dict                    # of measurement minus one run
    sigma_r: dict                  # of measurement minus the reference replicates' mean
    sig_runs: dict                 # candidate -> [Observed at probe, paired with pair_bases]
    noise_args: tuple              # _sigma's model-form floor and window

    def sigma_of_mean(self, k: int) -> dict:
        """sigma of the measurement minus the mean of k runs (k = 1: `sigma`)."""
        if k == 1:
            return self.sigma
        return _sigma(self.run_var, self.base, *self.noise_args, runs_factor=1.0 + 1.0 / k)

    @property
    def pair_bases(self) -> list[Observed]:
        """The no-effect runs the probe runs are paired with (same seeds): the baseline, then
        the first replicates."""
        return [self.base] + self.reps[: len(self.pair_seeds) - 1]

    @property
    def reference(self) -> list[Observed]:
        """The replicates the selection's residual is taken against (no probe shares a seed)."""
        return self.reps[len(self.pair_seeds) - 1:]

    @property
    def rep_mean(self) -> dict[str, np.ndarray]:
        return _mean_of(self.reference)


def _condition_name(c: dict) -> str:
    return f"{c['speed']}_{c['fluid']}_fill{float(c['fill']):g}"


def discover(data: Path, profile: str, out: Path, jobs: int | None = None,
             quiet: bool = True, log=print, runs: Path | None = None,
             calibrate: bool = True, library: Sequence[str] | None = None,
             reference: dict[str, float] | None = None) -> dict:
    """`dcmdt discover`: the verdict (written to OUT/verdict.json with OUT/discovery.html).
    Simulations go to `runs` (default OUT/runs), one directory per condition; complete runs
    there are reused, so discoveries of several data sets of one condition share the baseline,
    replicate and signature runs. With `calibrate=False` (`--name-only`) the named effect keeps
    its linear estimate from the signature and no calibration run is made: the verdict then
    rests on the shared runs per condition alone, and its "after" is the baseline. `library`
    (`--candidates`) restricts the candidates to those named (default: the config's eight); a
    name outside the config's library is an error before any simulation. `reference`
    ({candidate: theta}, one item): a stated model scored beside the calibrated twin on the
    held-out dynamics (`stated_model` in the verdict, `_stated_model`); None: none."""
    t0 = time.time()
    out = Path(out)
    runs_root = Path(runs) if runs is not None else out / "runs"
    sets = load_data_sets(data)
    cfg = load_config(profile)
    dc = cfg["discovery"]
    cands = {c.name: c for c in candidates(cfg, library)}
    stated_candidate, stated_theta = None, 0.0      # the stated model's candidate and theta
    if reference is not None:
        known = {c.name: c for c in candidates(cfg)}
        if len(reference) != 1 or not set(reference) <= set(known):
            raise ConfigError(f"stated model {reference!r}: allowed one candidate of "
                              f"{', '.join(known)} with its theta")
        (name, th), = reference.items()
        lo, hi = known[name].bounds
        if not lo <= float(th) <= hi:
            raise ConfigError(f"stated model {name}={th!r}: allowed theta within the "
                              f"candidate's bounds [{lo:g}, {hi:g}]")
        stated_candidate, stated_theta = known[name], float(th)
    gamma_ref = float(dc["rheology_reference_shear_s"])
    jobs = jobs or min(2, os.cpu_count() or 1)
    states: list[ConditionState] = []
    pairs = int(dc["signature_seeds"])         # <= replicates (config.validate_config)
    for ds in sets:
        name = _condition_name(ds.condition)
        dyn = float(ds.protocol["dynamic_duration_s"])
        ends = ds.dynamic_times_s + dyn / 2
        horizon = dc["duration_s"] if dc["duration_s"] is not None else float(ends[-1])
        n = int((ends <= horizon + 1e-9).sum())
        if n < 4:
            raise ConfigError(f"config key 'discovery.duration_s' has value {dc['duration_s']!r}; "
                              f"allowed: long enough for 4 of the measurement's dynamics "
                              f"(they end at {ends[:4].tolist()} s)")
        duration = float(math.ceil(ends[n - 1] / 0.25) * 0.25)
        sim = Simulator(profile, ds.condition, duration, runs_root / name, jobs=jobs, quiet=quiet)
        protocol = twin_protocol(ds, n)
        replicates = _replicate_runs(int(dc["replicates"]))
        named = {"baseline": ([], sim.seed)}
        named.update({rn: ([], sim.seed + int(dc["seed_offset_replicate"]) + j)
                      for j, rn in enumerate(replicates)})
        pair_seeds = [named[rn][1] for rn in ["baseline"] + replicates[: pairs - 1]]
        for c in cands.values():
            if not c.scanner:
                named[_probe_run(c)] = (c.effects(c.probe, sim.eta_newtonian, gamma_ref,
                                                  sim.segments), sim.seed)
        log(f"dcmdt discover: {name}: {len(named)} signature runs of {duration:g} s "
            f"({n} dynamics)")
        dirs = sim.run(named)
        meas = observe_measured(ds, n)
        base = observe_twin(dirs["baseline"], protocol)
        reps = [observe_twin(dirs[rn], protocol) for rn in replicates]
        run_var = _run_variance([base] + reps)
        noise_args = (dc["floor_fraction"], int(dc["noise_window_dynamics"]))
        sigma = _sigma(run_var, base, *noise_args)
        sigma_r = _sigma(run_var, base, *noise_args,
                         runs_factor=1.0 + 1.0 / (len(reps) - pairs + 1))
        sig_runs = {c: [observe_twin(dirs[_probe_run(cands[c])], protocol)] for c in cands
                    if not cands[c].scanner}
        states.append(ConditionState(ds, name, sim, protocol, meas, base, reps, pair_seeds,
                                     run_var, sigma, sigma_r, sig_runs, noise_args))

    vectors = lambda mask_of, twin_of, sigma_of=lambda st: st.sigma: _residual_vector(
        states, mask_of, twin_of, sigma_of)

    cal = lambda st: _split(st.meas.values[OBSERVABLES[0]].shape[1])[0]
    held = lambda st: _split(st.meas.values[OBSERVABLES[0]].shape[1])[1]
    # The selection's residual is taken against the mean of the reference replicates, the
    # signatures against the no-effect runs of their own seeds (the baseline, then the first
    # replicates): both are differences of chaotic runs, and sharing a run would correlate a
    # noise-like signature with a noise-like residual (measured: null data sets "explained"
    # with BIC 10-20 that way). The residual is standardised by its own sigma
    # (measurement minus the mean of R runs), and so are the signatures it is fitted with;
    # a signature's signal-to-noise by the sigma of a difference of two runs (step 2).
    r = np.nan_to_num(vectors(cal, lambda st: st.rep_mean, lambda st: st.sigma_r))

    def run_signature(runs_of: dict, probe: float, sigma_of=lambda st: st.sigma_r) -> np.ndarray:
        """Standardised signature on the calibration dynamics: the mean over the probe runs of
        (probe run - the no-effect run of its seed) / (probe sigma)."""
        return np.nan_to_num(np.concatenate([_stack(
            {k: np.mean([(p.values[k] - b.values[k]) for p, b in zip(runs_of[st.name],
                                                                     st.pair_bases)], axis=0)
             / (probe * sigma_of(st)[k]) for k in OBSERVABLES}, cal(st)) for st in states]))

    def offset_signature() -> np.ndarray:
        """The scanner offset's analytic signature: 1 on every velocity, 0 on area and shear."""
        return np.nan_to_num(np.concatenate([_stack(
            {k: (np.where(np.isfinite(st.base.values[k]), 1.0, 0.0)
                 if k == "mean_velocity_cm_s" else np.zeros_like(st.base.values[k]))
             / st.sigma_r[k] for k in OBSERVABLES}, cal(st)) for st in states]))

    def snr_of(runs_of: dict, probe: float) -> float:
        """Signal-to-noise of a simulated signature: its |mean difference|^2 per observation
        over the variance of that mean's noise, sigma^2 of a difference of two runs / the
        number of pairs (a pure chaotic difference gives ~1)."""
        s = run_signature(runs_of, probe, lambda st: st.sigma)
        k = len(next(iter(runs_of.values())))
        return float(k * probe ** 2 * (s @ s) / r.size)
    runs_of = lambda name: {st.name: st.sig_runs[name] for st in states}
    snr = {name: snr_of(runs_of(name), c.probe) for name, c in cands.items() if not c.scanner}
    def probe_runs(wanted: dict[str, float], first: int, last: int) -> dict[str, dict]:
        """Signature runs of each candidate at its value (the probe or its mirror), at the pair
        seeds first..last-1 (0: the baseline's), all of a condition made side by side:
        candidate -> condition -> the observed runs in seed order."""
        out = {w: {} for w in wanted}
        for st in states:
            named = {(w, n): (cands[w].effects(m, st.sim.eta_newtonian, gamma_ref,
                                               st.sim.segments), seed)
                     for w, m in wanted.items()
                     for n, seed in _at_pair_seeds(_probe_run(cands[w], m), st.pair_seeds,
                                                   first, last).items()}
            dirs = st.sim.run({n: v for (_, n), v in named.items()})
            for w, n in named:
                out[w].setdefault(st.name, []).append(observe_twin(dirs[n], st.protocol))
        return out

    signatures = {name: offset_signature() if c.scanner else run_signature(runs_of(name), c.probe)
                  for name, c in cands.items()}
    # the signature's own noise inflates s.s by ~n / probe^2 and so shrinks the least-squares
    # theta by (SNR - 1) / SNR (errors in variables): `select` undoes it for resolved ones
    deattenuate = {name: v / (v - 1.0) for name, v in snr.items() if v > 1.0}

    def rescore(names: Sequence[str], runs: dict | None = None, probe: dict | None = None):
        """New signatures of `names` (from their runs, or from `runs` at `probe`), then select."""
        for name in names:
            ro = runs[name] if runs else runs_of(name)
            pr = probe[name] if probe else cands[name].probe
            signatures[name], snr[name] = run_signature(ro, pr), snr_of(ro, pr)
            deattenuate.pop(name, None)
            if snr[name] > 1.0:
                deattenuate[name] = snr[name] / (snr[name] - 1.0)
        return select(r, signatures, bounds, dc["bic_threshold"], dc["confound_chi2"], snr,
                      dc["signature_snr_min"], deattenuate)
    from .runner import SimulationUnstable
    bounds = {k: c.bounds for k, c in cands.items()}
    sel = rescore([])
    # A weak signature (signal-to-noise below signature_snr_refine) is refined -- probe runs at
    # the seeds of the first replicates, each paired with its no-effect run (common random
    # numbers), average its noise down by the number of pairs -- once it is in contention:
    # with evidence (delta BIC > 0) in a selection. Only such a candidate can be named or
    # confounded with the winner; a noisier signature understates a true effect's evidence
    # (by (1 - 1/SNR) against the refined one's (1 - 1/SNR_refined): about half at the
    # SNRs measured), so an effect that passes its threshold refined shows evidence unrefined.
    # A null data set's also-rans then cost no runs (since 2026-12-21; before, every weak
    # signature was refined: 5 of the quick discovery's 19 runs).
    weak = {name for name, v in snr.items() if v < dc["signature_snr_refine"]} if pairs > 1 else set()
    first_snr: dict[str, float] = {}
    # Candidates in contention whose theta lies on the other side of the baseline than the
    # probe are re-scored, before anything is named, with a signature run at the mirrored
    # probe (`to_mirror`); repeated until none is left. Refinement comes first: the mirror is
    # decided on the refined signature's theta.
    mirrored: dict[str, dict] = {}
    mirrored_obs: dict[str, dict[str, Observed]] = {}
    while True:
        refine = weak_in_contention(sel, weak, set(first_snr) | set(mirrored))
        if refine:
            log(f"dcmdt discover: refining the weak signatures in contention "
                f"{', '.join(f'{w} (signal-to-noise {snr[w]:.2f})' for w in refine)}: "
                f"{pairs} seeds each")
            first_snr.update({w: round(snr[w], 3) for w in refine})
            for w, by_condition in probe_runs({w: cands[w].probe for w in refine}, 1,
                                              pairs).items():
                for st in states:
                    st.sig_runs[w] += by_condition[st.name]
            sel = rescore(refine)
            continue
        todo = to_mirror(sel, cands, set(mirrored))
        if not todo:
            break
        for name in todo:
            c, m = cands[name], _mirror_of(cands[name])
            try:
                # at every pair seed at once: the mirrored signature decides between the two
                # best, and whether one seed would do (its signal-to-noise) is itself a noisy
                # reading — measured: the same single-seed mirror on two ranks instead of one
                # read above signature_snr_refine, was not refined, and occlusion x 0.75 lost
                # to timing; refined, it is named (test profile; docs/discovery.md)
                runs_m = probe_runs({name: m}, 0, pairs)[name]
                v, seeds = snr_of(runs_m, m), pairs
            except SimulationUnstable as exc:
                mirrored[name] = {"probe": m, "unstable": str(exc)}
                continue
            mirrored[name] = {"probe": m, "signature_snr": round(v, 3), "seeds": seeds,
                              "signature_snr_probe": round(snr[name], 3),
                              "delta_bic_probe": sel["scores"][name]["delta_bic"]}
            log(f"dcmdt discover: {name} re-scored with its probe mirrored to {m:+g} "
                f"(theta on the data's side; signal-to-noise {v:.2f}, {seeds} seed(s))")
            mirrored_obs[name] = runs_m
            sel = rescore([name], {name: runs_m}, {name: m})
    effect = sel["effect"]
    calibration = []
    stiffened = None                    # the calibration's stiffer numerics, where it took them
    after_twin = {st.name: st.base for st in states}
    theta = 0.0
    # The calibration's seeds: an effect whose signal in the data is weak against the twin's
    # own chaos -- its chi2 decrease per observation in the selection below
    # signature_snr_refine, the bound under which a signature is refined -- is calibrated on
    # the mean of runs at the pair seeds, every point (no effect, probe, estimates) at the same
    # seeds (common random numbers), and its gap measured between those means: single chaotic
    # runs could not tell its calibration points apart (measured: occlusion x 1.15's one run at
    # the estimate raised the held-out TSS 0.41 -> 0.87; docs/discovery.md).
    effect_snr = (sel["scores"][effect]["delta_chi2"] / max(sel["n_observations"], 1)
                  if effect != "none" else None)
    seeds_k = (pairs if effect != "none" and not cands[effect].scanner and calibrate
               and pairs > 1 and effect_snr < dc["signature_snr_refine"] else 1)
    # The verification's seeds: a calibrated effect's twin, before and after, is the mean of
    # the runs at every pair seed (common random numbers), whatever seeds its calibration
    # took: the held-out TSS of one chaotic run is a draw, not the model's (measured at the
    # quick profile: occlusion x 1.15's one run at the calibrated +0.129 scored 0.037, its
    # runs at +0.143 and +0.15 0.011 and 0.009, the no-effect runs 0.025-0.042;
    # docs/discovery.md). It costs the calibrated point's runs at the other seeds.
    seeds_v = (pairs if effect != "none" and not cands[effect].scanner and calibrate
               else seeds_k)
    before_twin = {st.name: _mean_observed(st.pair_bases[:seeds_v]) for st in states}
    sigma_k = {st.name: st.sigma_of_mean(seeds_k) for st in states}
    sigma_v = {st.name: st.sigma_of_mean(seeds_v) for st in states}
    stiff: dict = {}                   # numerics override of the calibration's runs (STIFFEN_C0)

    def runs_at(c: Candidate, th: float, numerics: dict, first: int = 0,
                last: int | None = None) -> dict:
        """The twin with candidate c at th (condition -> runs, one per seed, at the pair seeds
        first..last-1, by default the calibration's) at the numerics override; raises
        SimulationUnstable. th is taken to the
        5 decimals of the runs' names and of the verdict, so that one name is one config (a
        stated model at a verdict's rounded theta reuses the calibration's runs; before,
        the runs had theta to 6 significant digits and such a model met a run of another
        config under its name)."""
        obs, th = {}, round(float(th), 5)
        tag = f"calibrate_{c.name}_{th:+.5f}" + (f"_c0_{numerics['c0_m_s']:g}" if numerics
                                                 else "")
        for st in states:
            named = {n: (c.effects(th, st.sim.eta_newtonian, gamma_ref, st.sim.segments), seed)
                     for n, seed in _at_pair_seeds(tag, st.pair_seeds, first,
                                                   seeds_k if last is None else last).items()}
            dirs = st.sim.run(named, numerics)
            obs[st.name] = [observe_twin(dirs[n], st.protocol) for n in named]
        return obs
    if effect != "none":
        c = cands[effect]
        theta = sel["scores"][effect]["theta_linear"]
        if c.scanner:
            after_twin = {st.name: _offset(st.base, theta) for st in states}
            calibration.append({"theta": theta, "chi2": sel["scores"][effect]["chi2"],
                                "source": "analytic (scanner offset)"})
        elif not calibrate:
            calibration.append({"theta": theta, "chi2": sel["scores"][effect]["chi2"],
                                "source": "linear estimate (named only: no calibration run)"})
        else:
            def real(th: float) -> tuple[float, dict, Exception | None]:
                """chi2 of real runs at th (one per seed); an unstable run (e.g. an occlusion
                the membrane cannot hold) is recorded and scores infinity."""
                try:
                    obs = runs_at(c, th, stiff)
                except SimulationUnstable as exc:
                    calibration.append({"theta": round(th, 5), "chi2": None,
                                        "source": f"simulator: unstable ({exc})"})
                    return math.inf, {}, exc
                return chi2_of(obs), obs, None

            def recorded(th: float, source: str) -> tuple[float, float, dict]:
                """(chi2, th, runs) of a further calibration point, recorded in the verdict."""
                chi, obs, _ = real(th)
                calibration.append({"theta": round(th, 5), "chi2": round(chi, 3)
                                    if math.isfinite(chi) else None, "source": source})
                return chi, th, obs

            def chi2_of(obs: dict) -> float:
                """chi2 of the mean of a point's runs (condition -> runs, one per seed) on the
                calibration dynamics."""
                return _chi2_on(states, cal, {k: _mean_observed(v) for k, v in obs.items()},
                                sigma_k)
            # the signature run is the calibration's first point: the mirrored one where the
            # selection re-scored the effect on the data's side (a -0.25 occlusion truth was
            # estimated at -0.12 from the +0.25 probe, at -0.28 from the mirrored one)
            if effect in mirrored_obs:
                probe, probe_obs = mirrored[effect]["probe"], dict(mirrored_obs[effect])
                source = "simulator (the mirrored signature run"
            else:
                probe, probe_obs = c.probe, {st.name: st.sig_runs[effect] for st in states}
                source = "simulator (the signature run"
            have = min(len(v) for v in probe_obs.values())
            if have < seeds_k:                  # an unrefined signature: its other seeds
                for name_, more in probe_runs({effect: probe}, have, seeds_k)[effect].items():
                    probe_obs[name_] = probe_obs[name_] + more
            probe_obs = {k: v[:seeds_k] for k, v in probe_obs.items()}
            source += f"s at {seeds_k} seeds)" if seeds_k > 1 else ")"
            chi_probe = chi2_of(probe_obs)
            calibration.append({"theta": probe, "chi2": round(chi_probe, 3), "source": source})
            twin_probe = (chi_probe, probe_obs)
            chi1, obs1, exc = real(theta)
            if exc is not None and exc.cause == "density":
                # A compressing effect (a tilt that fills the lumen's low end to the membrane)
                # can take the weakly compressible fluid past its density bound where the
                # truth held: the stop's own remedy, a stiffer fluid, for every point of the
                # calibration at the same seeds, so that they differ by the effect alone
                # (measured: the tilt 10 deg case's estimate 8.74 stopped at 5.2 % with c0 =
                # 5 m/s and the calibration ended at the stable 6.84; docs/discovery.md)
                stiff = {"c0_m_s": STIFFEN_C0 * states[0].sim.c0_m_s}
                stiffened = {"c0_m_s": stiff["c0_m_s"], "factor": STIFFEN_C0,
                             "reason": str(exc)}
                log(f"dcmdt discover: the calibration of {effect} goes on at c0 = "
                    f"{stiff['c0_m_s']:g} m/s ({STIFFEN_C0:g} x) for every point: {exc}")
                # the no-effect point at those numerics is the "before" twin: the gap the
                # verdict shows closing is the effect's alone, not the numerics'
                chi0_stiff, obs0, exc_0 = real(0.0)
                chi_probe, probe_obs, exc_p = (real(probe) if exc_0 is None
                                               else (math.inf, {}, exc_0))
                if exc_p is None:
                    for th_, chi_ in ((0.0, chi0_stiff), (probe, chi_probe)):
                        calibration.append({"theta": th_, "chi2": round(chi_, 3), "source":
                                            f"simulator (c0 {stiff['c0_m_s']:g} m/s)"})
                    before_twin = {k: _mean_observed(v) for k, v in obs0.items()}
                    chi1, obs1, exc = real(theta)
                else:                           # no stable start at the stiffer numerics
                    stiff, stiffened["abandoned"] = {}, str(exc_p)
                    chi_probe, probe_obs = twin_probe
            if not math.isfinite(chi1):            # halfway back towards the stable probe
                theta = 0.5 * (theta + probe)
                chi1, obs1, _ = real(theta)
            calibration.append({"theta": theta, "chi2": round(chi1, 3) if math.isfinite(chi1)
                                else None, "source": "simulator" + (
                                    f" (c0 {stiff['c0_m_s']:g} m/s)" if stiff else "")})
            best = min([(chi1, theta, obs1), (chi_probe, probe, probe_obs)], key=lambda b: b[0])
            if dc["calibration_runs"] >= 2:
                # theta = 0: with one seed, the mean chi2 of the single runs without the effect
                # (the baseline and the replicates), like the single runs at theta and the
                # probe; with several, the chi2 of the mean of the no-effect runs of the seeds;
                # at stiffened numerics, the no-effect runs of the seeds at those numerics
                if stiff:
                    chi0 = chi0_stiff
                elif seeds_k == 1:
                    chi0 = float(np.mean([chi2_of({st.name: [([st.base] + st.reps)[j]]
                                                   for st in states})
                                          for j in range(1 + len(states[0].reps))]))
                else:
                    chi0 = chi2_of({st.name: st.pair_bases[:seeds_k] for st in states})
                pts = [(0.0, chi0), (theta, chi1), (probe, chi_probe)]
                ran = list(pts)                 # every point run: the bracket's choice
                if len({round(p[0], 9) for p in pts}) == 3 and math.isfinite(chi1):
                    t2 = _parabola_minimum(pts, c.bounds)
                    # a minimum on a point already run adds no information, only the chaos of
                    # another run (measured at the quick profile: the parabola at -0.24991 beside
                    # the probe -0.25, the same seeds: chi2 86 against 57)
                    tol = 0.05 * max(abs(theta), abs(probe))
                    extra = []                  # (chi2, theta, runs) of the points after
                    if t2 is not None and abs(t2 - theta) > tol and abs(t2 - probe) > tol:
                        extra.append(recorded(t2, "simulator (parabola)"))
                        ran.append((t2, extra[-1][0]))
                    t3 = (_bracket_point(ran, c.bounds) if dc["calibration_runs"] >= 3
                          else None)
                    if t3 is not None:
                        extra.append(recorded(t3, "simulator (bracket)"))
                    best = min([best] + extra, key=lambda b: b[0])
                calibration.append({"points": [(round(a, 5), round(b, 3)) for a, b in pts]})
            _, theta, obs = best
            if seeds_v > seeds_k:
                # the verification's other seeds: the best point's runs (the signature's
                # where it is the probe at the default numerics) and, at stiffened numerics,
                # the no-effect runs the "before" twin is made of
                try:
                    more = (probe_runs({effect: probe}, seeds_k, seeds_v)[effect]
                            if theta == probe and not stiff
                            else runs_at(c, theta, stiff, seeds_k, seeds_v))
                    obs = {k: v + more[k] for k, v in obs.items()}
                    if stiff:
                        more0 = runs_at(c, 0.0, stiff, seeds_k, seeds_v)
                        before_twin = {k: _mean_observed(obs0[k] + more0[k]) for k in obs0}
                except SimulationUnstable as exc:
                    log(f"dcmdt discover: the verification at {seeds_v} seeds stopped ({exc}); "
                        f"it is made at the calibration's {seeds_k}")
                    seeds_v, sigma_v = seeds_k, sigma_k
                    before_twin = ({k: _mean_observed(v) for k, v in obs0.items()} if stiff else
                                   {st.name: _mean_observed(st.pair_bases[:seeds_k])
                                    for st in states})
                    obs = {k: v[:seeds_k] for k, v in obs.items()}
            after_twin = {k: _mean_observed(v) for k, v in obs.items()}
    further = (_further_effect(effect, signatures, after_twin, sigma_v, states, cal,
                               select_args=(bounds, dc["bic_threshold"], dc["confound_chi2"],
                                            snr, dc["signature_snr_min"], deattenuate))
               if effect != "none" and calibrate and not cands[effect].scanner
               and not stiffened else None)
    if further and further["effect"] != "none":
        log(f"dcmdt discover: after {effect}'s calibration the residual still names "
            f"{further['effect']} (delta BIC {further['scores'][further['effect']]['delta_bic']:.1f}"
            f"): a further missing effect, not calibrated")
    # verification on held-out dynamics
    per_segment = []
    tss_before, tss_after, tss_floor = {}, {}, {}
    for st in states:
        h = held(st)
        v_key = "mean_velocity_cm_s"
        for i, seg in enumerate(sorted(st.ds.slices)):
            key = f"{st.name}/seg{seg}"
            b, chi_b, n_b = _held_out_misfit(st.meas, before_twin[st.name], sigma_v[st.name], i, h)
            a, chi_a, _ = _held_out_misfit(st.meas, after_twin[st.name], sigma_v[st.name], i, h)
            # the TSS a perfect model would score: the truth is one chaotic run, the twin the
            # mean of seeds_v runs: they differ by (1 + 1/seeds_v) x the run-to-run variance
            # (baseline and replicates), plus the scanner's noise on the ROI mean
            f = float(np.nansum((1.0 + 1.0 / seeds_v) * st.run_var[v_key][i, h])
                      + np.nansum(st.base.scanner_var[v_key][i, h]))
            tss_floor[key] = round(f, 6)
            tss_before[key], tss_after[key] = round(b, 6), round(a, 6)
            per_segment.append({"condition": st.name, "segment": seg,
                                "tss_before": round(b, 6), "tss_after": round(a, 6),
                                "tss_noise_floor": round(f, 6),
                                "chi2_before": round(chi_b, 3), "chi2_after": round(chi_a, 3),
                                "n_held_out": n_b})
    # the calibrated point's own runs, whichever name they were made under (the signature
    # run's where the best point is the probe): a stated model there is the calibrated twin
    calibrated = ((effect, theta, after_twin, seeds_v * len(states))
                  if effect != "none" and calibrate and not cands[effect].scanner else None)
    stated = (_stated_model(stated_candidate, stated_theta,
                            lambda c_, th_, n_: runs_at(c_, th_, n_, 0, seeds_v), stiff, states,
                            cal, held, sigma_v, gamma_ref, calibrated)
              if stated_candidate else None)
    dis = []
    from .motility import schedule_for
    for st in states:
        sp = resolve(st.sim.config([], st.sim.seed))
        dis += disagreement(st.meas, st.base, st.sigma, sorted(st.ds.slices),
                            st.protocol.dynamic_times_s(), schedule_for(sp.motility, sp.geometry),
                            st.name)
    c = cands.get(effect)
    warning = None
    if sel["confounded_with"]:
        warning = (f"{effect} and {', '.join(sel['confounded_with'])} explain the residual "
                   f"about equally well (chi2 within {dc['confound_chi2']}): they cannot be told "
                   "apart with these data")
    from .runner import code_provenance
    verdict = {
        "effect": effect,
        "parameters": c.parameters(theta, states[0].sim.eta_newtonian, gamma_ref) if c else {},
        "scores": sel["scores"], "ranking": sel["ranking"],
        "chi2_no_effect_calibration": sel["chi2_no_effect"],
        "dispersion_calibration": sel["dispersion"],
        "dispersion_best_fit_calibration": sel["dispersion_best_fit"],
        "n_observations_calibration": sel["n_observations"],
        "confounded_with": sel["confounded_with"], "warning": warning,
        "signature_cosine": sel["signature_cosine"], "mirrored_signatures": mirrored,
        "library": list(cands),
        "calibration": calibration, "calibration_numerics": stiffened,
        "further_effect": further, "stated_model": stated,
        "calibrated": effect != "none" and (cands[effect].scanner or calibrate),
        "effect_signal_to_noise": round(effect_snr, 3) if effect_snr is not None else None,
        "calibration_seeds": seeds_k, "verification_seeds": seeds_v,
        "tss_before": tss_before, "tss_after": tss_after,
        "tss_before_total": round(sum(tss_before.values()), 6),
        "tss_after_total": round(sum(tss_after.values()), 6),
        "tss_noise_floor": tss_floor,
        "tss_noise_floor_total": round(sum(tss_floor.values()), 6),
        "chi2_before_held_out": round(sum(s["chi2_before"] for s in per_segment), 3),
        "chi2_after_held_out": round(sum(s["chi2_after"] for s in per_segment), 3),
        # the twin after on the calibration dynamics, at the verification's seeds (with one
        # calibration seed, not the calibration's own figure for its best point)
        "chi2_after_calibration_dynamics": round(_chi2_on(states, cal, after_twin, sigma_v), 3),
        "n_held_out": sum(s["n_held_out"] for s in per_segment),
        "per_segment": per_segment, "disagreement": dis,
        "conditions": [st.name for st in states],
        "sigma": {st.name: {k: round(float(np.nanmean(st.sigma[k])), 6) for k in OBSERVABLES}
                  for st in states},
        "simulator_runs": {"total": sum(len(st.sim.used) for st in states),
                           "run_this_call": sum(len(st.sim.runs) for st in states),
                           "names": {st.name: sorted(st.sim.used) for st in states},
                           "directory": str(runs_root)},
        "method": {"observables": list(OBSERVABLES), "calibration_dynamics": "even-numbered",
                   "held_out_dynamics": "odd-numbered", "bic_threshold": dc["bic_threshold"],
                   "floor_fraction": dc["floor_fraction"],
                   "replicates": int(dc["replicates"]),
                   "refined_signatures": {"seeds": pairs, "snr_one_seed": first_snr,
                                          "weak_not_in_contention": {
                                              w: round(snr[w], 3) for w in sorted(weak)
                                              if w not in first_snr and w not in mirrored}},
                   "noise_window_dynamics": dc["noise_window_dynamics"],
                   "signature_snr_min": dc["signature_snr_min"],
                   "rheology_reference_shear_s": gamma_ref,
                   "duration_s": {st.name: st.sim.duration for st in states}},
        "data": str(Path(data).resolve()), "profile": profile, **code_provenance(),
        "wall_seconds": round(time.time() - t0, 1)}
    write_json(out / "verdict.json", verdict)
    from .discovery_report import write_page
    write_page(out / "discovery.html", verdict, states, after_twin, before_twin)
    return verdict


def _further_effect(effect: str, signatures: dict, after_twin: dict, sigma_k: dict,
                    states: list, cal, select_args: tuple) -> dict:
    """The selection again, on the residual left by the calibrated twin (calibration dynamics,
    standardised by sigma of the measurement minus that twin, the signatures restandardised
    by the same sigma): does the data hold a further effect? The named effect stays in the
    library, so that what its calibration left along its own signature is not read as
    another's. Linear about the baseline (no run at the calibrated point per candidate), and
    reported, not calibrated: the method calibrates one effect per verdict (docs/discovery.md,
    step 7). Not for the scanner offset, whose calibrated twin is the baseline run that every
    signature is a difference from (their noise would correlate), nor at stiffened numerics,
    whose residual holds the numerics' change besides."""
    r = np.nan_to_num(_residual_vector(states, cal, lambda st: after_twin[st.name].values,
                                       lambda st: sigma_k[st.name]))
    ratio = np.nan_to_num(np.concatenate([_stack(
        {k: st.sigma_r[k] / sigma_k[st.name][k] for k in OBSERVABLES}, cal(st))
        for st in states]))
    again = select(r, {k: s * ratio for k, s in signatures.items()}, *select_args)
    keep = ("delta_bic", "bic_threshold", "theta_linear", "chi2", "resolved")
    return {"effect": again["effect"] if again["effect"] != effect else "none",
            "chi2_no_effect": again["chi2_no_effect"], "n_observations": again["n_observations"],
            "dispersion": again["dispersion"], "ranking": again["ranking"],
            "scores": {k: {f: again["scores"][k][f] for f in keep} for k in again["ranking"]},
            "confounded_with": again["confounded_with"]}


def _held_out_misfit(meas: Observed, twin: Observed, sigma: dict, i: int,
                     held: np.ndarray) -> tuple[float, float, int]:
    """On the held-out dynamics of the i-th slice: the TSS of the slice-mean velocity (cm2/s2),
    the chi2 of all observables standardised by sigma, and their number."""
    v = "mean_velocity_cm_s"
    tss = float(np.nansum((twin.values[v][i, held] - meas.values[v][i, held]) ** 2))
    z = np.concatenate([((meas.values[k] - twin.values[k]) / sigma[k])[i, held]
                        for k in OBSERVABLES])
    return tss, float(np.nansum(z ** 2)), int(np.isfinite(z).sum())


def _stated_model(c: Candidate, theta: float, runs_at, numerics: dict, states: list, cal,
                  held, sigma_k: dict, gamma_ref: float,
                  calibrated: tuple | None = None) -> dict:
    """A model stated by the caller -- one candidate at a given theta, e.g. a synthetic data
    set's truth in `benchmarks/discovery.py --stated-truth` -- scored on the held-out dynamics
    like the calibrated twin: at the verification's seeds and the calibration's numerics
    (runs_at(c, theta, numerics) gives its runs at those seeds), so that what it leaves
    is what a perfect calibration of that effect would leave of the TSS (the data's own chaos
    and noise), measured rather than estimated as the noise floor is. The scanner offset
    shifts the baseline's velocities, as its calibration does. `calibrated` = (effect, theta,
    its twin by condition, its runs): a stated model at that point (theta to the 5 decimals of
    the runs' names) is scored from those runs, so that it costs no run whichever name they
    were made under -- the probe's where the calibration's best point is the signature run
    (runs_at would name them calibrate_..., and run that configuration again). Its chi2 on
    the calibration dynamics too, at the same seeds: beside the calibrated twin's
    (`chi2_after_calibration_dynamics` in the verdict) it tells whether the calibration's data
    prefer the calibrated point to the stated one, or the calibration missed their minimum."""
    if (calibrated is not None and c.name == calibrated[0]
            and round(float(theta), 5) == round(float(calibrated[1]), 5)):
        twin, runs = calibrated[2], calibrated[3]
    elif c.scanner:
        twin = {st.name: _offset(st.base, theta) for st in states}
        runs = 0
    else:
        obs = runs_at(c, theta, numerics)
        twin = {k: _mean_observed(v) for k, v in obs.items()}
        runs = sum(len(v) for v in obs.values())
    fits = [_held_out_misfit(st.meas, twin[st.name], sigma_k[st.name], i, held(st))
            for st in states for i in range(len(st.ds.slices))]
    return {"effect": c.name, "theta": round(theta, 5),
            "parameters": c.parameters(theta, states[0].sim.eta_newtonian, gamma_ref),
            "tss_total": round(sum(f[0] for f in fits), 6),
            "chi2_held_out": round(sum(f[1] for f in fits), 3),
            "chi2_calibration_dynamics": round(_chi2_on(states, cal, twin, sigma_k), 3),
            "runs": runs}


def _offset(obs: Observed, c: float) -> Observed:
    vel = {s: v + c for s, v in obs.velocity.items()}
    values = dict(obs.values)
    values["mean_velocity_cm_s"] = obs.values["mean_velocity_cm_s"] + c
    return Observed(values, vel, obs.roi, obs.scanner_var)
