# The report and the regression check against the golden validation metrics.


rule report:
    input:
        metrics=f"{RESULTS}/validation/validation_metrics.json",
        tss=f"{RESULTS}/validation/tss.csv",
        runs=expand(f"{RESULTS}/twin_runs/{{cond}}.done", cond=CONDITIONS),
        data=expand(f"{DATA}/{{cond}}/manifest.json", cond=CONDITIONS),
        twin=expand(f"{RESULTS}/metrics/twin/{{cond}}/metrics.csv", cond=CONDITIONS),
        measured=expand(f"{RESULTS}/metrics/measured/{{cond}}/metrics.csv", cond=CONDITIONS),
    output:
        html=f"reports/{PROFILE}/report.html",
        metrics=f"reports/{PROFILE}/validation_metrics.json",
    params:
        conditions=CONDITIONS,
        workflow=WF,
        profile=PROFILE,
        config_hash=config_hash(CFG),
    log:
        f"logs/{PROFILE}/report.log",
    benchmark:
        f"{RESULTS}/benchmarks/report.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/report.py"


rule regress:
    input:
        new=f"reports/{PROFILE}/validation_metrics.json",
        golden=f"tests/golden/{PROFILE}/validation_metrics.json",
    output:
        f"{RESULTS}/regress.txt",
    log:
        f"logs/{PROFILE}/regress.log",
    benchmark:
        f"{RESULTS}/benchmarks/regress.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/regress.py"
