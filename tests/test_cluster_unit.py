"""The cluster checks made before anything is submitted (issue 8), on partitions as sinfo
reports them: the answers follow from the partition table alone."""
from __future__ import annotations

import pytest

from dcmdt import cluster, lammps_env

PARTS = [("dcmdt", False, 2), ("big", False, 64)]


def test_no_partition_on_a_cluster_without_default():
    (msg,) = cluster.check_slurm_jobs([("simulate", {"tasks": 1}), ("report", {})], PARTS)[:1]
    assert "no SLURM partition named" in msg and "slurm_partition=NAME" in msg
    assert "dcmdt, big" in msg
    # a default partition (sinfo's "*") serves the jobs that name none
    assert cluster.check_slurm_jobs([("simulate", {"tasks": 1})], [("dcmdt", True, 2)]) == []


def test_more_tasks_than_the_node_has():
    jobs = [("simulate", {"slurm_partition": "dcmdt", "tasks": 4}),
            ("simulate", {"slurm_partition": "dcmdt", "tasks": 4}),     # said once
            ("channel_run", {"slurm_partition": "big", "tasks": 4})]
    (msg,) = cluster.check_slurm_jobs(jobs, PARTS)
    assert "rule simulate: 4 MPI tasks" in msg and "has 2" in msg and "at most 2" in msg
    assert cluster.check_slurm_jobs([("x", {"slurm_partition": "dcmdt", "tasks": 2,
                                            "cpus_per_task": 2})], PARTS)[0].count("4 CPUs") == 1


def test_unknown_partition():
    (msg,) = cluster.check_slurm_jobs([("simulate", {"slurm_partition": "gpu"})], PARTS)
    assert "'gpu' does not exist" in msg and "allowed: dcmdt, big" in msg


def test_launcher_of_the_job(monkeypatch):
    """The rule's `mpi_launcher` resource reaches the command line: MPICH's mpiexec by default,
    srun with the PMI2 wire-up on SLURM (one rank: the binary itself, in its job step);
    anything else is refused with what is allowed."""
    monkeypatch.delenv(cluster.LAUNCHER_ENV, raising=False)
    assert lammps_env.command("in.lmp", "log", 2)[1:3] == ["-n", "2"]
    monkeypatch.setenv(cluster.LAUNCHER_ENV, "srun")
    assert lammps_env.command("in.lmp", "log", 2)[:4] == ["srun", "--mpi=pmi2", "-n", "2"]
    assert lammps_env.command("in.lmp", "log", 1)[0] == str(lammps_env.lmp_binary())
    monkeypatch.setenv(cluster.LAUNCHER_ENV, "aprun")
    with pytest.raises(cluster.ClusterError, match="'aprun'.*allowed: mpiexec, srun"):
        lammps_env.command("in.lmp", "log", 2)
