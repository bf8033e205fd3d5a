# Twin runs (baseline) and truth runs (the synthetic DCM), one per design point.


rule simulate:
    output:
        f"{RESULTS}/{{kind}}_runs/{{cond}}.done",
    params:
        run_dir=lambda w: f"{RESULTS}/{w.kind}_runs/{w.cond}",
        args=lambda w: simulate_args(w.cond, w.kind),
    log:
        f"logs/{PROFILE}/simulate/{{kind}}_{{cond}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulate_{{kind}}_{{cond}}.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: RANKS
    priority: lambda w: simulate_priority(w.cond)
    resources:
        mem_mb=SIM_RES["mem_mb"],
        runtime=SIM_RES["runtime_min"],
        tasks=RANKS,
        mpi_launcher="mpiexec",       # srun in workflow/profiles/slurm (docs/cluster.md)
        **mpi_job(RANKS),
    script:
        "../scripts/simulate.py"
