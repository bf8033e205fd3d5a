# dcmdt validation workflow (issue 5): the paper's 2^3 design from twin runs to the report.
#
#   snakemake --cores 2                          # the quick profile (default)
#   snakemake --cores 2 --config profile=test    # a few minutes; what the tests run
#   snakemake --cores 2 regress                  # compare with tests/golden/<profile>/
#   snakemake --cores 2 synthetic                # regenerate data_synthetic/<profile>/ (truth runs)
#   snakemake --cores 2 discover                 # dcmdt discover on every data_synthetic/ set
#   snakemake --cores 2 channel                  # the 2D channel sweep and its report section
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


rule all:
    input:
        f"reports/{PROFILE}/report.html",
        f"reports/{PROFILE}/validation_metrics.json",
    default_target: True
