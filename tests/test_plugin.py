"""The compiled wall drag (dcmdt.lammps_plugin): the plugin style `dcmdt/drag` computes the
stock `dpd/ext/tstat`'s zero-temperature force without drawing the noise it would scale by 0,
so a twin run must be the same to the last bit with either (the known answer here is the stock
style's own run), and a machine without a compiler must get the stock style and be told why."""
from __future__ import annotations

import gzip
import json
import os
import re

import pytest

from dcmdt import lammps_plugin
from dcmdt.config import load_config, resolve
from dcmdt.lammps_input import pair_section

from .conftest import run_cli, start_simulation


@pytest.fixture
def fresh_choice(monkeypatch):
    """drag_library() decides once per process; each test here decides again."""
    lammps_plugin.drag_library.cache_clear()
    yield monkeypatch
    lammps_plugin.drag_library.cache_clear()


def _numbers(line: str) -> list[float]:
    return [float(t) for t in re.findall(r"[-+]?\d+\.\d+e[-+]\d+", line)]


def test_plugin_lines_carry_the_stock_coefficients(fresh_choice):
    p = resolve(load_config("test"))
    fresh_choice.setenv(lammps_plugin.SWITCH, "0")
    stock = pair_section(p)
    assert lammps_plugin.load_lines() == []
    fresh_choice.delenv(lammps_plugin.SWITCH)
    lammps_plugin.drag_library.cache_clear()
    lib, why = lammps_plugin.drag_library()
    assert lib is not None and lib.exists(), why     # this machine has a C++ compiler
    plugin = pair_section(p)
    assert lammps_plugin.load_lines() == [f"plugin load {lib}"]
    s_drag = [l for l in stock if " dpd/ext/tstat " in l]
    p_drag = [l for l in plugin if " dcmdt/drag " in l]
    assert len(s_drag) == len(p_drag) == 4                # the pair_style and 3 wall types
    assert _numbers(s_drag[0]) == _numbers(p_drag[0])     # the styles' cutoffs
    for s, q in zip(s_drag[1:], p_drag[1:]):
        assert s.split()[:3] == q.split()[:3]
        # gamma along, across, cutoff (the stock line's weight exponents 0.0 0.0 are not
        # in e-notation: only the plugin has none)
        assert _numbers(s) == _numbers(q) and len(_numbers(q)) == 3
    others = lambda lines: [l for l in lines if "dpd/ext/tstat" not in l and "dcmdt/drag" not in l]
    assert others(stock) == others(plugin)


@pytest.mark.parametrize("setting, reason", [
    ("compiler", "the compiler /nonexistent/c++ does not run"),
    ("cache", "no place to build dcmdt/drag"),
])
def test_without_compiler_or_cache_the_stock_style_is_used_and_why(fresh_choice, tmp_path,
                                                                   setting, reason):
    if setting == "compiler":
        fresh_choice.setenv("CXX", "/nonexistent/c++")
    else:                           # the cache root is a file: nothing can be made under it
        (tmp_path / "file").write_text("")
        fresh_choice.setenv("XDG_CACHE_HOME", str(tmp_path / "file"))
    lib, why = lammps_plugin.drag_library()
    assert lib is None
    assert why.startswith("dpd/ext/tstat (stock:") and reason in why, why
    p = resolve(load_config("test"))
    assert " dpd/ext/tstat 0.0 0.0 " in pair_section(p)[0]


@pytest.mark.parametrize("value", ["no", "false", "2"])
def test_a_bad_switch_stops_the_run_before_anything_is_written(fresh_choice, tmp_path, value):
    """Only 0 and 1 mean something: any other value would otherwise pick one silently."""
    fresh_choice.setenv(lammps_plugin.SWITCH, value)
    with pytest.raises(ValueError, match=f"{lammps_plugin.SWITCH}={value!r}: allowed are 1 .* and 0"):
        lammps_plugin.drag_library()
    out = tmp_path / "run"
    proc = run_cli("simulate", "--profile", "test", "--out", str(out), check=False)
    assert proc.returncode == 2 and f"{lammps_plugin.SWITCH}={value!r}" in proc.stderr, proc.stderr
    assert not out.exists()


@pytest.mark.lammps
def test_compiled_drag_run_is_bit_identical_to_the_stock_style(tmp_path):
    """Two test-profile runs side by side, one rank each: settling and 0.5 s of fast wave."""
    args = ("--profile", "test", "--speed", "fast", "--duration", "0.5", "--ranks", "1")
    runs = {"plugin": tmp_path / "plugin", "stock": tmp_path / "stock"}
    procs = [start_simulation(runs["plugin"], *args),
             start_simulation(runs["stock"], *args,
                              env={**os.environ, lammps_plugin.SWITCH: "0"})]
    assert [pr.wait() for pr in procs] == [0, 0]
    meta = {k: json.loads((d / "run.json").read_text()) for k, d in runs.items()}
    assert meta["plugin"]["wall_drag"].startswith("dcmdt/drag (compiled plugin")
    assert meta["stock"]["wall_drag"].startswith("dpd/ext/tstat (stock")
    for name in ("thermo.csv", "wall_displacement.csv"):
        assert (runs["plugin"] / name).read_bytes() == (runs["stock"] / name).read_bytes(), name
    frames = sorted(p.name for p in (runs["stock"] / "frames").glob("*.gz"))
    assert frames and frames == sorted(p.name for p in (runs["plugin"] / "frames").glob("*.gz"))
    for f in frames:
        with gzip.open(runs["plugin"] / "frames" / f) as a, gzip.open(runs["stock"] / "frames" / f) as b:
            assert a.read() == b.read(), f
