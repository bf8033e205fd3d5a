"""The twin's compiled LAMMPS plugin: pair styles and a fix that the stock ones do more slowly,
or not at all.

- `dcmdt/drag` (dcmdt/plugin/pair_dcmdt_drag.cpp), the no-slip wall drag. The stock
  `dpd/ext/tstat` at zero temperature computes it, plus a random force of amplitude 0 for which
  it draws four Gaussian numbers per fluid-wall pair (16-24 % of the twin's pair time,
  docs/engine.md 6). The plugin style evaluates the same expression in the same order and
  nothing else: its trajectories equal the stock style's bit for bit (tests/test_plugin.py).
- `dcmdt/rhosum` (dcmdt/plugin/pair_dcmdt_rhosum.cpp), the summation density of `sph/rhosum`
  on a half neighbour list: each pair visited once instead of twice, and no full list built
  beside the half list (a step x 0.76-0.85, docs/engine.md 6a). The sums run in another order,
  so the densities differ from the stock style's in their last bits (within 1e-15 relative,
  tests/test_plugin.py) and with them every chaotic trajectory: the twin's trajectories, golden
  files and synthetic data are those of the plugin. Its `wendland` option sums Wendland's C2
  kernel instead of sph/rhosum's quartic one.
- `dcmdt/sph` (dcmdt/plugin/pair_dcmdt_sph.cpp), the fluid momentum of `sph/taitwater/morris`
  with Lucy's kernel (the stock forces to the last bit, tests/test_plugin.py; used only where
  the switch names `sph`) or Wendland's C2 (`numerics.<set>.kernel: wendland`, which has no
  stock style: positive definite in 3D, so the pressure force does not pair particles,
  docs/engine.md 7). Its pair loop reads each neighbour's position, velocity, density and
  pressure term from one cache line (a step x 0.95, the forces unchanged to the bit).
- `dcmdt/drive` (dcmdt/plugin/fix_dcmdt_drive.cpp), the segment drive's force: the additions
  of `fix addforce 0.0 v_fy v_fz` with the atom-style variables `f_drive_state[1]`, `[2]`, to
  the last bit (tests/test_plugin.py). Fix addforce with atom-style variables asks LAMMPS for
  the energy and virial at every step, which every pair style then tallies for every pair;
  this fix reads the stored columns and asks for neither (a quick step x 0.88 on one
  rank, docs/engine.md 6).

All are compiled once per LAMMPS build into one library, against the headers the `lammps`
wheel ships, into ~/.cache/dcmdt/plugin/ (or $XDG_CACHE_HOME), and loaded with `plugin load`.
Without a C++ compiler, or if the build fails, the twin uses the stock styles where they carry
the same physics and says why in run.json (`wall_drag`, `density_summation`,
`fluid_momentum`): slower, and (for the density) other last bits. The hydrostatic subtraction
(the default numerics since 2026-12-22) and the Wendland kernel exist in the plugin only: they
then stop the run before it starts, saying what runs without the plugin.
DCMDT_COMPILED_STYLES chooses for Lucy's scheme: unset or empty, `drag,rhosum,drive`; `none`,
the stock styles; a comma-separated list of `drag`, `rhosum`, `sph`, `drive`, those (the
bit-identity test runs `rhosum` against `drag,rhosum` for the drag, and `drag,rhosum` against
the default for the drive).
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

PLUGIN_DIR = Path(__file__).resolve().parent / "plugin"
# the library's entry point (which registers the styles), the three pair styles and the fix
SOURCES = tuple(PLUGIN_DIR / n for n in ("dcmdt_plugin.cpp", "pair_dcmdt_drag.cpp",
                                         "pair_dcmdt_rhosum.cpp", "pair_dcmdt_sph.cpp",
                                         "fix_dcmdt_drive.cpp"))
HEADERS = (PLUGIN_DIR / "dcmdt_pair.h",)        # what the styles share (in the build's key)
SWITCH = "DCMDT_COMPILED_STYLES"
DRAG, DENSITY, MOMENTUM, DRIVE = "dcmdt/drag", "dcmdt/rhosum", "dcmdt/sph", "dcmdt/drive"
STOCK = {"drag": "dpd/ext/tstat", "rhosum": "sph/rhosum", "sph": "sph/taitwater/morris",
         "drive": "addforce"}
COMPILED = {"drag": DRAG, "rhosum": DENSITY, "sph": MOMENTUM,     # by the switch's names
            "drive": DRIVE}
# what an unset switch uses: Lucy's scheme without the hydrostatic subtraction keeps the stock
# momentum style by default (its compiled copy computes the same forces to the last bit; it
# was no faster before its loop read one cache line per neighbour, docs/engine.md 6a)
DEFAULT = "drag,rhosum,drive"
# no fused multiply-adds: the stock styles' build has none, and the drag's bit-identity needs
# the same rounding of every product and sum
FLAGS = ("-O2", "-fPIC", "-shared", "-std=c++17", "-ffp-contract=off", "-DLAMMPS_SMALLBIG")


def _mpi_include() -> Path | None:
    for f in metadata.files("mpich") or []:
        if str(f).endswith("include/mpi.h"):
            return Path(f.locate()).resolve().parent
    return None


@functools.lru_cache(maxsize=1)
def wanted() -> frozenset[str]:
    """The compiled styles the switch asks for. A value other than those allowed is an error
    (ValueError), not a silent choice."""
    value = (os.environ.get(SWITCH) or DEFAULT).strip()
    if value == "none":
        return frozenset()
    names = [n.strip() for n in value.split(",")]
    if not names or any(n not in COMPILED for n in names):
        raise ValueError(f"environment variable {SWITCH}={value!r}: allowed are unset or empty "
                         f"({DEFAULT}, the default), 'none' (the stock dpd/ext/tstat, "
                         "sph/rhosum, sph/taitwater/morris and addforce), or a comma-separated "
                         "list of 'drag', 'rhosum', 'sph' and 'drive'")
    return frozenset(names)


@functools.lru_cache(maxsize=1)
def library() -> tuple[Path | None, str]:
    """(path of the built plugin, or None; None's reason). Built only if a style is wanted."""
    if not wanted():
        return None, f"{SWITCH}=none"
    cxx = cxx_compiler()
    if not cxx:
        return None, "no C++ compiler found to build the dcmdt plugin"
    lammps_dir = lammps_env.lmp_binary().parent
    include, mpi = lammps_dir / "include" / "lammps", _mpi_include()
    if not (include / "pair.h").exists() or mpi is None:
        return None, "the lammps or mpich wheel ships no headers"
    try:
        compiler = subprocess.run([cxx, "--version"], capture_output=True, text=True,
                                  timeout=60).stdout.splitlines()[:1]
    except (OSError, subprocess.SubprocessError) as exc:
        return None, f"the compiler {cxx} does not run: {exc}"
    key = hashlib.sha256("\n".join([*(f.read_text() for f in SOURCES + HEADERS),
                                    lammps_env.lammps_version(), str(lammps_dir), *compiler,
                                    *FLAGS]).encode()).hexdigest()[:16]
    lib = cache_dir("plugin") / key / "libdcmdt.so"
    if lib.exists():
        return lib, ""
    # built beside its final name and renamed: two runs starting at once both build, and
    # each finds either no library or a whole one
    try:
        lib.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(suffix=".so", dir=lib.parent)
        os.close(fd)
    except OSError as exc:
        return None, f"no place to build the dcmdt plugin: {exc}"
    cmd = compile_command(cxx, SOURCES, Path(tmp))
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.SubprocessError) as exc:
        Path(tmp).unlink(missing_ok=True)
        return None, f"building the dcmdt plugin failed: {exc}"
    if proc.returncode != 0:
        Path(tmp).unlink(missing_ok=True)
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        return None, f"building the dcmdt plugin failed: {last}"
    os.replace(tmp, lib)
    return lib, ""


def compiled(name: str) -> bool:
    """Whether the twin uses the compiled style `name` ('drag', 'rhosum', 'sph' or 'drive') for
    Lucy's scheme (another kernel has the plugin's density and momentum styles only)."""
    return name in wanted() and library()[0] is not None


def require(kernel: str, hydrostatic_subtraction: bool = False,
            continuity: bool = False) -> None:
    """A kernel other than Lucy's, the hydrostatic subtraction and the continuity density exist
    in the plugin only: without it, stop (ValueError) with the reason, before anything is
    written."""
    if kernel == "lucy" and not hydrostatic_subtraction and not continuity:
        return
    lib, why = library()
    if lib is None:
        what = (f"numerics kernel {kernel!r}" if kernel != "lucy"
                else "numerics hydrostatic_subtraction" if hydrostatic_subtraction
                else "numerics density 'continuity'")
        raise ValueError(f"{what} needs the compiled dcmdt plugin, which is not available: "
                         f"{why}. Make a C++ compiler (g++ or clang++) available, or run on the "
                         "stock SPH styles, Lucy's kernel without the hydrostatic subtraction "
                         "with the summation density (--set numerics.consistent.kernel=lucy --set "
                         "numerics.consistent.hydrostatic_subtraction=false --set "
                         "numerics.consistent.density=summation; the fluid then "
                         "holds a yield stress under its weight, docs/engine.md section 7)")


def choice(kernel: str = "lucy", viscosity: str = "morris",
           hydrostatic_subtraction: bool = False, density: str = "summation") -> dict[str, str]:
    """Which style computes the drag, the density, the fluid momentum and the segment drive,
    and why (run.json's `wall_drag`, `density_summation`, `fluid_momentum`, `segment_drive`;
    `density_summation` names the continuity update where the density is not summed)."""
    lib, why = library()
    out = {}
    for key, name in (("wall_drag", "drag"), ("density_summation", "rhosum"),
                      ("fluid_momentum", "sph"), ("segment_drive", "drive")):
        if name == "rhosum" and density == "continuity":
            out[key] = (f"{COMPILED[name]} continuity (the continuity equation updated with the "
                        f"drift; compiled plugin {lib})")
        elif name in ("rhosum", "sph") and (kernel != "lucy" or hydrostatic_subtraction
                                            or density == "continuity"):
            # the density's Lucy scheme sums sph/rhosum's quartic kernel: no kernel named
            named = f" {kernel}" if name == "sph" or kernel != "lucy" else ""
            extra = (" with the hydrostatic subtraction"
                     if name == "sph" and hydrostatic_subtraction else "")
            out[key] = f"{COMPILED[name]}{named}{extra} (compiled plugin {lib})"
        elif name == "sph" and viscosity != "morris":
            out[key] = "sph/taitwater (stock: Monaghan's viscosity has no compiled style)"
        elif compiled(name):
            out[key] = f"{COMPILED[name]} (compiled plugin {lib})"
        else:
            reason = why if name in wanted() else f"{SWITCH} leaves it out"
            out[key] = f"{STOCK[name]} (stock: {reason})"
    return out


def cxx_compiler() -> str | None:
    """The C++ compiler plugins are built with: $CXX, else c++ or g++ on the PATH."""
    return os.environ.get("CXX") or shutil.which("c++") or shutil.which("g++")


def compile_command(cxx: str, sources: tuple[Path, ...], output: Path) -> list[str]:
    """The command that builds the LAMMPS plugin from `sources` into `output` against the
    lammps wheel's library and headers."""
    lammps_dir = lammps_env.lmp_binary().parent
    return [cxx, *FLAGS, f"-I{lammps_dir / 'include' / 'lammps'}", f"-I{_mpi_include()}",
            *map(str, sources), "-o", str(output), f"-L{lammps_dir}", "-llammps",
            f"-Wl,-rpath,{lammps_dir}"]


def load_lines() -> list[str]:
    """The input lines that load the plugin (none when the stock style is used); they go
    before read_data / read_restart and any pair_style."""
    lib, _ = library()
    return [f"plugin load {lib}"] if lib else []
