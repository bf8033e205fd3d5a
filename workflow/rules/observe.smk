# The synthetic DCM: truth runs (realistic effects on) through the PC-MRI forward model.
# The default DAG reads the committed data_synthetic/<profile>/ through the measured-data
# loader only; `snakemake synthetic` regenerates it (and says whether it is bit-identical).


rule synth_observe:
    input:
        f"{RESULTS}/truth_runs/{{cond}}.done",
    output:
        directory(f"{RESULTS}/synthetic/{{cond}}"),
    params:
        cmd=lambda w, output: ["observe", "--run", f"{RESULTS}/truth_runs/{w.cond}",
                               "--out", output[0], "--seed", str(noise_seed(w.cond)),
                               "--segments", ",".join(map(str, WF["slices"]))],
    log:
        f"logs/{PROFILE}/synth_observe/{{cond}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/synth_observe_{{cond}}.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/dcmdt_command.py"


rule synthetic:
    input:
        data=expand(f"{RESULTS}/synthetic/{{cond}}", cond=CONDITIONS),
        runs=expand(f"{RESULTS}/truth_runs/{{cond}}.done", cond=CONDITIONS),
    output:
        f"{RESULTS}/synthetic_installed.json",
    params:
        target=SYNTHETIC,
        conditions=CONDITIONS,
        truth_effects=WF["truth_effects"],
        noise_seeds={c: noise_seed(c) for c in CONDITIONS},
        config_hash=config_hash(CFG),
        profile=PROFILE,
    log:
        f"logs/{PROFILE}/synthetic.log",
    benchmark:
        f"{RESULTS}/benchmarks/synthetic.tsv"
    conda:
        "../envs/dcmdt.yaml"
    threads: 1
    resources:
        mem_mb=ANA_RES["mem_mb"],
        runtime=ANA_RES["runtime_min"],
    script:
        "../scripts/install_synthetic.py"
