# The workflow on a SLURM cluster (issue 8; docs/cluster.md), through Snakemake's SLURM executor:
#
#   snakemake --profile workflow/profiles/slurm                         # quick profile
#   snakemake --profile workflow/profiles/slurm --config profile=test   # any dcmdt profile
#
# Every rule's threads, mem_mb, runtime and MPI tasks come from dcmdt's config
# (workflow.resources, workflow.ranks, channel.sweep); this file names only what is the
# cluster's: the executor, the partition (and account), and srun as the simulations' MPI
# launcher (resource mpi_launcher). Set slurm_partition to your cluster's (`sinfo -s` lists
# them); `dcmdt` is the partition of workflow/cluster/slurm-local.
executor: slurm
jobs: 16                        # jobs queued at once
latency-wait: 60                # shared file systems show outputs late
slurm-status-command: squeue    # no accounting database needed (finished jobs: MinJobAge)
default-resources:
  slurm_partition: dcmdt
  # slurm_account: my_account   # where the cluster requires one
set-resources:
  simulate:
    mpi_launcher: srun
  channel_run:
    mpi_launcher: srun
  discover_one:
    mpi_launcher: srun
