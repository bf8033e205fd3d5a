# Discrepancy discovery (issue 6) on every synthetic data set of this profile:
# data_synthetic/<profile>/<cond>/ (the workflow's synthetic DCM) and
# data_synthetic/discovery_<profile>/<case>/<cond>/ (one hidden effect each).
# Data sets of one group (data_synthetic/<profile>/, data_synthetic/discovery_<profile>/) share
# one simulation directory, results/<profile>/discovery/runs/<group>/<condition>/: the
# single-effect cases of a condition share their baseline, replicate and signature runs (a
# job wanting a run another job is making waits for it and reuses it: dcmdt.discovery's run
# lock). A group's data sets must share their scan protocol (make_discovery_cases.py makes
# them so); a run of another configuration in the directory stops the job, naming it.

DISCOVERY_SETS = sorted(
    str(p.parent.relative_to("data_synthetic"))
    for p in list(Path("data_synthetic", PROFILE).glob("*/manifest.json"))
    + list(Path("data_synthetic", f"discovery_{PROFILE}").glob("*/*/manifest.json"))
)


rule discover_one:
    input:
        "data_synthetic/{dset}/manifest.json",
    output:
        f"{RESULTS}/discovery/{{dset}}/verdict.json",
    params:
        cmd=lambda w: ["discover", "--measured", f"data_synthetic/{w.dset}", "--profile", PROFILE,
                       "--out", f"{RESULTS}/discovery/{w.dset}", "--jobs", "1", "--quiet",
                       "--runs", f"{RESULTS}/discovery/runs/{w.dset.split('/')[0]}"],
    log:
        f"logs/{PROFILE}/discover/{{dset}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/discover/{{dset}}.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=SIM_RES["mem_mb"],
        runtime=SIM_RES["runtime_min"] * 4,
        tasks=1,
        mpi_launcher="mpiexec",       # srun in workflow/profiles/slurm (docs/cluster.md)
        **mpi_job(1),
    script:
        "../scripts/dcmdt_command.py"


rule discover:
    input:
        expand(f"{RESULTS}/discovery/{{dset}}/verdict.json", dset=DISCOVERY_SETS),
    output:
        f"{RESULTS}/discovery/summary.json",
        f"{RESULTS}/discovery/summary.html",
    params:
        profile=PROFILE,
    log:
        f"logs/{PROFILE}/discover_summary.log",
    benchmark:
        f"{RESULTS}/benchmarks/discover_summary.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/discover_summary.py"
