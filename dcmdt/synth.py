"""`dcmdt synth`: a measured data set from a truth model (SPEC 4, issue 6).

A truth model is the twin with model extensions switched on (`--effect`, dcmdt/effects.py,
any number, any magnitude, or none) and, optionally, a scanner artefact
(`--effect mri_background_offset=CM_S`: a phase offset the MRI adds, not the flow). Each
design point is simulated in LAMMPS and seen through the PC-MRI forward model
(dcmdt.observation); the data set is written in the measured-data format (dcmdt.measured).

    OUT/<condition>/manifest.json, slice_segNN.npz    the measurement: protocol and condition
    OUT/truth.json                                     the truth: effects, seeds, runs, and each
                                                       condition's forward model (noise seed,
                                                       background offset, source run)
    OUT/truth_runs/<condition>/                        the truth simulations (resumable)

A condition directory holds what a scanner would hand over and nothing else: `dcmdt observe`'s
forward_model.json (its settings, the truth run's path) is moved into truth.json, since the
scanner's background offset is itself a candidate effect and the run's path may name the case
(until 2026-12-21 it stayed beside the manifest: the loader never read it, but the data set
revealed its truth to anyone who opened it). Readers of the measurement (`dcmdt metrics
--measured`, `dcmdt discover`) open the condition directories through `dcmdt.measured.load`,
which reads the manifest and the slice files; nothing there names an effect.

Seeds: `--seed S` seeds the truth run's perturbed start (`run.seed`, an independent particle
noise from the baseline twin's) and the scanner noise of design point i (S + i); without it the
config's `run.seed` and `workflow.noise_seed` + i (the workflow's synthetic DCM) are used.
"""
from __future__ import annotations

import itertools
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from . import observation
from .config import ConfigError, load_config, merge_overrides, resolve, with_sets
from .effects import PUBLIC_NAMES, effect_override
from .jsonio import write_json
from .validation import Condition, design

# scanner artefacts: public name -> (Protocol field, what is allowed)
SCANNER_EFFECTS = {"mri_background_offset": ("background_offset_cm_s",
                                             "a background phase offset in cm/s")}


@dataclass(frozen=True)
class TruthJob:
    condition: Condition
    index: int                  # position in the design (noise seed offset)
    cfg: dict
    protocol: observation.Protocol


def split_effects(items: list[str]) -> tuple[list[str], dict]:
    """--effect items -> (simulator effects, scanner settings); a bad value names itself."""
    model, scanner = [], {}
    for item in items:
        name, sep, raw = item.partition("=")
        if name.strip() in SCANNER_EFFECTS:
            field, allowed = SCANNER_EFFECTS[name.strip()]
            try:
                scanner[field] = float(raw)
            except ValueError:
                raise ConfigError(f"argument --effect {name.strip()} has value {raw!r}; "
                                  f"allowed: {allowed}") from None
        elif name.strip() in PUBLIC_NAMES:
            model.append(item)
        else:
            raise ConfigError(f"argument --effect has value {item!r}; allowed: NAME=VALUE with "
                              f"NAME one of {sorted(PUBLIC_NAMES) + sorted(SCANNER_EFFECTS)}")
    return model, scanner


def conditions(profile: str, speed: str | None, fluid: str | None,
               fill: float | None) -> list[tuple[int, Condition]]:
    """The design points selected: a factor given on the command line is fixed, the others
    range over the design's levels (none given: all eight). Returned with their design index."""
    wf = load_config(profile)["workflow"]
    full = design(wf)
    levels = wf["design"]
    chosen = [Condition(s, f, float(v)) for s, f, v in itertools.product(
        [speed] if speed else levels["speed"], [fluid] if fluid else levels["fluid"],
        [fill] if fill is not None else levels["fill"])]
    return [(full.index(c) if c in full else len(full) + i, c) for i, c in enumerate(chosen)]


def plan(profile: str, chosen: list[tuple[int, Condition]], effects: list[str],
         seed: int | None, duration_s: float | None = None,
         segments: tuple[int, ...] | None = None, dynamic_s: float | None = None,
         dynamics: int | None = None) -> list[TruthJob]:
    """Every truth run's validated config and scanner, built before anything runs."""
    model, scanner = split_effects(effects)
    base = load_config(profile)
    wf = base["workflow"]
    jobs = []
    for index, c in chosen:
        overrides: dict = {"run": {"speed": c.speed, "fluid": c.fluid, "fill": c.fill}}
        duration = duration_s if duration_s is not None else wf["duration_s"].get(c.speed, "auto")
        if duration != "auto":
            overrides["run"]["duration_s"] = float(duration)
        if seed is not None:
            overrides["run"]["seed"] = int(seed)
        for item in model:
            overrides = merge_overrides(overrides, effect_override(item))
        cfg = load_config(profile, with_sets(overrides, wf.get("truth_set", [])))   # every value valid before any run
        noise = (seed if seed is not None else wf["noise_seed"]) + index
        dyn = dynamic_s or observation.Protocol.dynamic_s
        p = resolve(cfg)
        count = dynamics or min(observation.Protocol.dynamics,
                                int(math.floor(p.run.duration_s / dyn + 1e-9)))
        protocol = observation.Protocol(seed=noise, segments=tuple(segments or wf["slices"]),
                                        dynamic_s=dyn, dynamics=count, **scanner)
        jobs.append(TruthJob(c, index, cfg, protocol))
    return jobs


def synthesize(jobs: list[TruthJob], out: Path, effects: list[str], seed: int | None,
               ranks: int = 1, quiet: bool = False, runs: Path | None = None) -> dict:
    """Run (or resume, or reuse) each truth run and observe it; truth.json last."""
    from .runner import code_provenance, ensure_run
    out = Path(out)
    runs = Path(runs) if runs is not None else out / "truth_runs"
    truth = {"note": "the truth behind this synthetic data set; never read by dcmdt discover",
             "effects": list(effects), "seed": seed, **code_provenance(), "conditions": {}}
    for job in jobs:
        run_dir = runs / job.condition.name
        if not quiet:
            print(f"dcmdt synth: truth run {job.condition.name} -> {run_dir}", file=sys.stderr)
        status, _ = ensure_run(resolve(job.cfg), job.cfg, run_dir, ranks=ranks, quiet=quiet)
        data = observation.write_observation(run_dir, out / job.condition.name, job.protocol)
        forward = data / "forward_model.json"
        forward_model = json.loads(forward.read_text())
        forward.unlink()
        truth["conditions"][job.condition.name] = {
            **job.condition.as_dict(), "data_set": str(data.relative_to(out)),
            "truth_run": str(run_dir), "run_seed": status.get("seed"),
            # another rank count is another realisation: regenerating bit for bit needs it
            "run_ranks": status.get("ranks"),
            "config_hash": status.get("config_hash"), "noise_seed": job.protocol.seed,
            "scanner": {"background_offset_cm_s": job.protocol.background_offset_cm_s},
            "effects_resolved": status.get("effects"), "forward_model": forward_model}
    write_json(out / "truth.json", truth)
    return truth
