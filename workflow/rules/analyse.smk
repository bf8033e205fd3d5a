# Metrics of every twin run (both resolutions) and measured data set; TSS, ANOVA, USP II.


rule metrics_twin:
    input:
        f"{RESULTS}/twin_runs/{{cond}}.done",
    output:
        metrics=f"{RESULTS}/metrics/twin/{{cond}}/metrics.csv",
        contraction=f"{RESULTS}/metrics/twin/{{cond}}/contraction.csv",
    params:
        cmd=lambda w: ["metrics", "--run", f"{RESULTS}/twin_runs/{w.cond}",
                       "--out", f"{RESULTS}/metrics/twin/{w.cond}",
                       "--segments", ",".join(map(str, WF["slices"])),
                       "--shear-convention", WF["shear_convention"]],
    log:
        f"logs/{PROFILE}/metrics_twin/{{cond}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/metrics_twin_{{cond}}.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/dcmdt_command.py"


rule metrics_measured:
    input:
        f"{DATA}/{{cond}}/manifest.json",
    output:
        metrics=f"{RESULTS}/metrics/measured/{{cond}}/metrics.csv",
        contraction=f"{RESULTS}/metrics/measured/{{cond}}/contraction.csv",
    params:
        cmd=lambda w: ["metrics", "--measured", f"{DATA}/{w.cond}",
                       "--out", f"{RESULTS}/metrics/measured/{w.cond}",
                       "--shear-convention", WF["shear_convention"]],
    log:
        f"logs/{PROFILE}/metrics_measured/{{cond}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/metrics_measured_{{cond}}.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/dcmdt_command.py"


rule validate:
    input:
        twin=expand(f"{RESULTS}/metrics/twin/{{cond}}/metrics.csv", cond=CONDITIONS),
        measured=expand(f"{RESULTS}/metrics/measured/{{cond}}/metrics.csv", cond=CONDITIONS),
    output:
        metrics=f"{RESULTS}/validation/validation_metrics.json",
        tss=f"{RESULTS}/validation/tss.csv",
        design=f"{RESULTS}/validation/design.csv",
    params:
        conditions=CONDITIONS,
        workflow=WF,
        profile=PROFILE,
    log:
        f"logs/{PROFILE}/validate.log",
    benchmark:
        f"{RESULTS}/benchmarks/validate.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/validate.py"
