"""Locate the LAMMPS executable of the `lammps[mpi]` wheel and the MPICH it needs.

The wheel's `lmp` links `libmpi.so.12`, which the `mpich` wheel installs into the
environment's `lib/`. We find both from package metadata, so no user exports anything.
"""
from __future__ import annotations

import contextlib
import functools
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
from importlib import metadata
from pathlib import Path


class LammpsNotFound(RuntimeError):
    pass


@functools.lru_cache(maxsize=1)
def mpich_lib_dir() -> Path:
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError as exc:
        raise LammpsNotFound("the 'mpich' package is not installed; reinstall dcmdt "
                             "(pip install -e .) so that lammps[mpi] brings it") from exc
    for f in files:
        if "libmpi.so" in str(f):
            return Path(f.locate()).resolve().parent
    raise LammpsNotFound("the 'mpich' package has no libmpi.so")


@functools.lru_cache(maxsize=1)
def lmp_binary() -> Path:
    try:
        import lammps  # noqa: F401  (only to find the package directory)
    except ImportError as exc:
        raise LammpsNotFound("the 'lammps' package is not installed") from exc
    path = Path(lammps.__file__).resolve().parent / "lmp"
    if not path.exists():
        raise LammpsNotFound(f"no LAMMPS executable at {path}")
    return path


@functools.lru_cache(maxsize=1)
def mpiexec() -> Path:
    candidates = [Path(sys.prefix) / "bin" / "mpiexec", Path(sys.executable).parent / "mpiexec"]
    for c in candidates:
        if c.exists():
            return c
    found = shutil.which("mpiexec")
    if found:
        return Path(found)
    raise LammpsNotFound("no mpiexec found beside the Python interpreter (mpich wheel)")


def environment() -> dict[str, str]:
    env = dict(os.environ)
    lib = str(mpich_lib_dir())
    env["LD_LIBRARY_PATH"] = lib + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def command(input_file: str, log_file: str, ranks: int, rheology_spec: str | None = None
            ) -> list[str]:
    """The MPI command line of a run: the `lmp` binary, or, for a run with shear-thinning
    rheology, the same LAMMPS library driven from Python (dcmdt.rheology_driver), started by
    the job's MPI launcher (dcmdt.cluster: MPICH's mpiexec, or srun inside a SLURM job)."""
    from .cluster import launcher
    if launcher() == "srun":
        # SLURM starts the ranks and hands them the PMI wire-up MPICH's simple client reads;
        # one rank runs as it is (an MPI singleton) in the job step the executor gave it
        prefix = ["srun", "--mpi=pmi2", "-n", str(ranks)] if ranks > 1 else []
    else:
        prefix = [str(mpiexec()), "-n", str(ranks)]
    if rheology_spec:
        return [*prefix, sys.executable, "-m", "dcmdt.rheology_driver", input_file,
                rheology_spec, log_file]
    return [*prefix, str(lmp_binary()), "-in", input_file, "-log", log_file, "-nocite"]


@functools.lru_cache(maxsize=1)
def lammps_version() -> str:
    out = subprocess.run([str(lmp_binary()), "-h"], capture_output=True, text=True,
                         env=environment(), timeout=60).stdout
    m = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.+)", out)
    return m.group(1).strip() if m else "unknown"


# LAMMPS processes that follow() is running in this process, and whether stop_all() asked
# them to stop: a run in a worker thread (a discovery's runs side by side) sees no
# KeyboardInterrupt, and LAMMPS, in a session of its own, no Ctrl-C.
_LIVE: set = set()
_LIVE_LOCK = threading.Lock()
_STOPPING = threading.Event()


def stop_all() -> None:
    """Stop every LAMMPS that follow() runs in this process (SIGTERM to its process group);
    each of those follow() calls then raises KeyboardInterrupt, so its run is recorded as
    interrupted, to be resumed. For the thread that catches a Ctrl-C or SIGTERM while others
    run the simulations (dcmdt.discovery.Simulator)."""
    _STOPPING.set()
    with _LIVE_LOCK:
        for proc in list(_LIVE):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)


def allow_runs() -> None:
    """Let follow() start runs again after stop_all() (a caller that handled the interrupt)."""
    _STOPPING.clear()


def follow(cmd: list[str], cwd: Path, parse, on_row, on_marker=None,
           tail_lines: int = 30) -> str | None:
    """Run a LAMMPS command line in its own process group and follow its screen to the end.

    `DCMDT_DONE` marks an input that finished; other `DCMDT_...` lines go to `on_marker` (their
    words); a line with `ERROR` is the failure; any other line that `parse` turns into a row goes
    to `on_row`, which returns a failure text (LAMMPS is then stopped) or None. Returns the
    failure, or None when the input finished and LAMMPS exited 0. Ctrl-C or a SIGTERM (what
    SLURM sends at a job's time limit) stops LAMMPS and raises KeyboardInterrupt, so that the
    caller records the run as interrupted, to be resumed.
    """
    def _terminate(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    restore = None
    if threading.current_thread() is threading.main_thread():
        restore = signal.signal(signal.SIGTERM, _terminate)
    proc, failure, done, tail = None, None, False, []
    try:
        with _LIVE_LOCK:
            if _STOPPING.is_set():
                raise KeyboardInterrupt("stop_all")
            proc = subprocess.Popen(cmd, cwd=cwd, env=environment(), stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True, bufsize=1,
                                    start_new_session=True)
            _LIVE.add(proc)
        for line in proc.stdout:
            tail = (tail + [line.rstrip()])[-tail_lines:]
            if line.startswith("DCMDT_DONE"):
                done = True
            elif line.startswith("DCMDT_"):
                if on_marker is not None:
                    on_marker(line.split())
            elif "ERROR" in line:
                failure = f"LAMMPS stopped: {line.strip()}"
            elif failure is None and (row := parse(line)) is not None:
                failure = on_row(row)
                if failure:
                    os.killpg(proc.pid, signal.SIGTERM)
                    break
        proc.wait()
        if _STOPPING.is_set():              # stop_all() ended it: interrupted, not failed
            raise KeyboardInterrupt("stop_all")
    except KeyboardInterrupt:
        if proc is not None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
            proc.wait()
        raise
    finally:
        with _LIVE_LOCK:
            _LIVE.discard(proc)
        if restore is not None:
            signal.signal(signal.SIGTERM, restore)
    if failure is None and (proc.returncode != 0 or not done):
        failure = (f"LAMMPS exited with code {proc.returncode} before finishing; last output:\n"
                   + "\n".join(tail[-10:]))
    return failure
