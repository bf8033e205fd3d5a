# Config, design table and paths shared by the rules.
import functools
import json
from pathlib import Path

from snakemake.exceptions import WorkflowError

from dcmdt.config import (ConfigError, config_hash, fluid_volume_ml, load_config,
                          merge_overrides, resolve, typed_overrides)
from dcmdt.validation import condition_named, design

PROFILE = config.get("profile", "quick")
# --config overrides with their types (Snakemake hands nested values over as strings)
OVERRIDES = {k: v for k, v in typed_overrides(dict(config)).items() if k != "profile"}
try:
    CFG = load_config(PROFILE, OVERRIDES)
except ConfigError as exc:
    raise WorkflowError(f"dcmdt config: {exc}")
WF = CFG["workflow"]
# the overrides a twin run takes (the workflow's own keys are not the run's)
RUN_OVERRIDES = {k: v for k, v in OVERRIDES.items() if k != "workflow"}
CONDITIONS = [c.name for c in design(WF)]
RANKS = WF["ranks"]
SIM_RES = WF["resources"]["simulate"]
ANA_RES = WF["resources"]["analysis"]
RESULTS = f"results/{PROFILE}"
SYNTHETIC = f"data_synthetic/{PROFILE}"       # the committed synthetic DCM (`snakemake synthetic`)
# the measured data sets the twin is compared with: one directory per condition, maps
# (synthetic or imported DICOM) or metrics-only (docs/observation.md)
DATA = WF["measured_dir"] or SYNTHETIC


wildcard_constraints:
    cond="|".join(CONDITIONS),
    kind="twin|truth",


def simulate_args(cond, kind):
    c = condition_named(WF, cond)
    args = ["--profile", PROFILE, "--speed", c.speed, "--fluid", c.fluid, "--fill", str(c.fill),
            "--ranks", str(RANKS), "--quiet"]
    duration = WF["duration_s"][c.speed]
    if duration != "auto":
        args += ["--duration", str(duration)]
    for key, value in RUN_OVERRIDES.items():   # --config overrides reach every run as --set
        args += ["--set", f"{key}={json.dumps(value)}"]
    if kind == "truth":
        for effect in WF["truth_effects"]:
            args += ["--effect", effect]
        for item in WF.get("truth_set", []):
            args += ["--set", item]
    return args


@functools.cache
def _longest_first():
    def cost(name):
        c = condition_named(WF, name)
        run = {"speed": c.speed, "fluid": c.fluid, "fill": c.fill,
               "duration_s": WF["duration_s"][c.speed]}
        cfg = load_config(PROFILE, merge_overrides(RUN_OVERRIDES, {"run": run}))
        p = resolve(cfg)
        steps = (p.run.duration_s + p.numerics.settle_s) / p.numerics.dt_s
        return steps * fluid_volume_ml(cfg, c.fill)
    return sorted(CONDITIONS, key=cost)


def simulate_priority(cond):
    """Longest first: a design point's rank by its run's cost (steps x fluid volume), so that
    the slowest runs do not finish last beside an idle core (a fill-0.8 run takes 1.3 times a
    fill-0.6 one of the same wave on the `test` workflow, 1.7 times on `quick`)."""
    return _longest_first().index(cond)


def mpi_job(tasks):
    """Snakemake's `mpi` resource marks a job of several MPI tasks: the SLURM executor then
    allocates the tasks and leaves starting them to the job (dcmdt runs `srun -n TASKS`); it
    refuses the mark on a one-task job, which runs as a plain job step (dcmdt.cluster)."""
    return {"mpi": "tasks started by dcmdt"} if tasks > 1 else {}


def noise_seed(cond):
    return WF["noise_seed"] + CONDITIONS.index(cond)


# the command of one channel run (rules/channel.smk: CHANNEL_RUNS, CH and CHANNEL are defined there)
def channel_args(name):
    args = ["channel", "--profile", PROFILE, "--out", f"{CHANNEL}/{name}",
            "--ranks", str(CH["ranks"]), "--quiet", "--reuse"]
    for key, value in CHANNEL_RUNS[name].items():
        args += ["--set", f"channel.run.{key}={json.dumps(value)}"]
    for key, value in OVERRIDES.items():   # --config overrides reach every run as --set
        if key == "channel":               # (not the sweep's list: it defines no run)
            value = {k: v for k, v in value.items() if k != "sweep"}
        if value != {}:
            args += ["--set", f"{key}={json.dumps(value)}"]
    return args
