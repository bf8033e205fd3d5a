# The 2D partially filled channel (issue 7; docs/channel.md): every run of config
# `channel.sweep` (a reduced sweep by default, the paper's 104 runs in the paper profile),
# channel_metrics.json over them and the report's channel section.
#
#   snakemake --cores 2 channel

from dcmdt.channel.sweep import sweep_runs

try:
    CHANNEL_RUNS = sweep_runs(CFG)
except ConfigError as exc:
    raise WorkflowError(f"dcmdt config: {exc}")
CH = CFG["channel"]["sweep"]
CHANNEL = f"{RESULTS}/channel"


wildcard_constraints:
    chrun="|".join(CHANNEL_RUNS),


rule channel_run:
    output:
        f"{CHANNEL}/{{chrun}}/channel_metrics.json",
    params:
        cmd=lambda w: channel_args(w.chrun),
    log:
        f"logs/{PROFILE}/channel/{{chrun}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/channel/{{chrun}}.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: CH["ranks"]
    resources:
        mem_mb=CH["resources"]["mem_mb"],
        runtime=CH["resources"]["runtime_min"],
        tasks=CH["ranks"],
        mpi_launcher="mpiexec",       # srun in workflow/profiles/slurm (docs/cluster.md)
        **mpi_job(CH["ranks"]),
    script:
        "../scripts/dcmdt_command.py"


rule channel:
    input:
        expand(f"{CHANNEL}/{{chrun}}/channel_metrics.json", chrun=list(CHANNEL_RUNS)),
    output:
        metrics=f"reports/{PROFILE}/channel_metrics.json",
        html=f"reports/{PROFILE}/channel.html",
    params:
        names=list(CHANNEL_RUNS),
        profile=PROFILE,
        config_hash=config_hash(CFG["channel"]),
    log:
        f"logs/{PROFILE}/channel_report.log",
    benchmark:
        f"{RESULTS}/benchmarks/channel_report.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/channel_report.py"
