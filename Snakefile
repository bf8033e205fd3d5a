# dcmdt validation workflow (issue 5): the paper's 2^3 design from twin runs to the report.
#
#   snakemake --cores 2                          # the quick profile (default)
#   snakemake --cores 2 --config profile=test    # a few minutes; what the tests run
#   snakemake --cores 2 regress                  # compare with tests/golden/<profile>/
#   snakemake --cores 2 synthetic                # regenerate data_synthetic/<profile>/ (truth runs)
#   snakemake --cores 2 discover                 # dcmdt discover on every data_synthetic/ set
#   snakemake --cores 2 channel                  # the 2D channel sweep and its report section
#   snakemake --profile workflow/profiles/slurm  # the same on a SLURM cluster (docs/cluster.md)
#
# The configuration is dcmdt's own (config/config.yaml + config/profiles/<profile>.yaml),
# validated against config/schema.yaml before any job; `--config KEY=VALUE` overrides keys.

from snakemake.utils import min_version

min_version("9.0")


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/observe.smk"
include: "workflow/rules/analyse.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/discover.smk"
include: "workflow/rules/channel.smk"


onstart:
    # on SLURM: what would fail once submitted is said now (docs/cluster.md)
    if workflow.executor_plugin is not None and workflow.executor_plugin.name == "slurm":
        from dcmdt.cluster import check_slurm_jobs, slurm_nodes

        partitions, error = slurm_nodes()
        if error:
            raise WorkflowError(f"dcmdt cluster check: sinfo failed: {error}")
        problems = check_slurm_jobs([(j.rule.name, dict(j.resources.items()))
                                     for j in workflow.dag.needrun_jobs()
                                     if not j.is_local], partitions)
        if problems:
            raise WorkflowError("dcmdt cluster check, nothing submitted:\n  "
                                + "\n  ".join(problems))


rule all:
    input:
        f"reports/{PROFILE}/report.html",
        f"reports/{PROFILE}/validation_metrics.json",
    default_target: True
