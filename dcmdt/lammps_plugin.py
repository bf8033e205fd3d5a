"""The twin's compiled LAMMPS plugin: the no-slip wall drag without its noise generator.

The wall drag is the dissipative part of a DPD interaction. The stock `dpd/ext/tstat` at zero
temperature computes it, plus a random force of amplitude 0 for which it draws four Gaussian
numbers per fluid-wall pair: 16-24 % of the twin's pair time (docs/engine.md 6). The plugin
pair style `dcmdt/drag` (dcmdt/plugin/pair_dcmdt_drag.cpp) evaluates the same expression in the
same order and nothing else, so its trajectories equal the stock style's bit for bit
(tests/test_plugin.py). It is compiled once per LAMMPS build against the headers the
`lammps` wheel ships, into ~/.cache/dcmdt/plugin/ (or $XDG_CACHE_HOME), and loaded with
`plugin load`. Without a C++ compiler, or if the build fails, the twin uses the stock style
and says why in run.json (`wall_drag`): the same numbers, slower. DCMDT_COMPILED_DRAG=0 asks
for the stock style (the bit-identity test runs both).
"""
from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path

from . import cache_dir, lammps_env

SOURCE = Path(__file__).resolve().parent / "plugin" / "pair_dcmdt_drag.cpp"
HEADER = SOURCE.with_name("dcmdt_plugin_record.h")     # included by SOURCE
SWITCH = "DCMDT_COMPILED_DRAG"      # 1 (default): build and use the plugin; 0: the stock style
STYLE = "dcmdt/drag"
# no fused multiply-adds: the stock style's build has none, and the bit-identity needs the
# same rounding of every product and sum
FLAGS = ("-O2", "-fPIC", "-shared", "-std=c++17", "-ffp-contract=off", "-DLAMMPS_SMALLBIG")


def _stock(why: str) -> tuple[None, str]:
    """No plugin: the stock style, and why (recorded in run.json's `wall_drag`)."""
    return None, f"dpd/ext/tstat (stock: {why})"


def _mpi_include() -> Path | None:
    for f in metadata.files("mpich") or []:
        if str(f).endswith("include/mpi.h"):
            return Path(f.locate()).resolve().parent
    return None


@functools.lru_cache(maxsize=1)
def drag_library() -> tuple[Path | None, str]:
    """(path of the built plugin, or None; what was used and why). A value of the switch
    other than 0 or 1 is an error (ValueError), not a silent choice of either."""
    switch = os.environ.get(SWITCH) or "1"        # set but empty: as if unset
    if switch not in ("0", "1"):
        raise ValueError(f"environment variable {SWITCH}={switch!r}: allowed are 1 (build and use "
                         "the compiled drag, the default) and 0 (the stock dpd/ext/tstat)")
    if switch == "0":
        return _stock(f"{SWITCH}=0")
    cxx = cxx_compiler()
    if not cxx:
        return _stock("no C++ compiler found to build dcmdt/drag")
    lammps_dir = lammps_env.lmp_binary().parent
    include, mpi = lammps_dir / "include" / "lammps", _mpi_include()
    if not (include / "pair.h").exists() or mpi is None:
        return _stock("the lammps or mpich wheel ships no headers")
    try:
        compiler = subprocess.run([cxx, "--version"], capture_output=True, text=True,
                                  timeout=60).stdout.splitlines()[:1]
    except (OSError, subprocess.SubprocessError) as exc:
        return _stock(f"the compiler {cxx} does not run: {exc}")
    key = hashlib.sha256("\n".join([SOURCE.read_text(), HEADER.read_text(),
                                    lammps_env.lammps_version(), str(lammps_dir), *compiler,
                                    *FLAGS]).encode()).hexdigest()[:16]
    lib = cache_dir("plugin") / key / "libdcmdt_drag.so"
    if lib.exists():
        return lib, f"{STYLE} (compiled plugin {lib})"
    # built beside its final name and renamed: two runs starting at once both build, and
    # each finds either no library or a whole one
    try:
        lib.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(suffix=".so", dir=lib.parent)
        os.close(fd)
    except OSError as exc:
        return _stock(f"no place to build dcmdt/drag: {exc}")
    cmd = compile_command(cxx, SOURCE, Path(tmp))
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.SubprocessError) as exc:
        Path(tmp).unlink(missing_ok=True)
        return _stock(f"building dcmdt/drag failed: {exc}")
    if proc.returncode != 0:
        Path(tmp).unlink(missing_ok=True)
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        return _stock(f"building dcmdt/drag failed: {last}")
    os.replace(tmp, lib)
    return lib, f"{STYLE} (compiled plugin {lib})"


def cxx_compiler() -> str | None:
    """The C++ compiler plugins are built with: $CXX, else c++ or g++ on the PATH."""
    return os.environ.get("CXX") or shutil.which("c++") or shutil.which("g++")


def compile_command(cxx: str, source: Path, output: Path) -> list[str]:
    """The command that builds the LAMMPS plugin `source` into `output` against the lammps
    wheel's library and headers (also used by benchmarks/engine.py for its prototypes)."""
    lammps_dir = lammps_env.lmp_binary().parent
    return [cxx, *FLAGS, f"-I{lammps_dir / 'include' / 'lammps'}", f"-I{_mpi_include()}",
            str(source), "-o", str(output), f"-L{lammps_dir}", "-llammps",
            f"-Wl,-rpath,{lammps_dir}"]


def load_lines() -> list[str]:
    """The input lines that load the plugin (none when the stock style is used); they go
    before read_data / read_restart and any pair_style."""
    lib, _ = drag_library()
    return [f"plugin load {lib}"] if lib else []
