"""The twin's compiled plugin (dcmdt.lammps_plugin). The drag style `dcmdt/drag` computes the
stock `dpd/ext/tstat`'s zero-temperature force without drawing the noise it would scale by 0,
and the fix `dcmdt/drive` makes fix addforce's additions without its atom-style variables, so
a twin run must be the same to the last bit with either (the known answer here is the stock
styles' own run). The density style `dcmdt/rhosum` sums sph/rhosum's kernel over a half list:
its densities must equal the stock style's to rounding (the known answer: the stock style on
the same configuration). A machine without a compiler must get the stock styles and be told
why."""
from __future__ import annotations

import gzip
import json
import os
import re
import subprocess

import numpy as np
import pytest

from dcmdt import kernels, lammps_env, lammps_input, lammps_plugin
from dcmdt.config import load_config, resolve
from dcmdt.lammps_input import pair_section
from dcmdt.verification import checkpoint_input, one_force_evaluation

from .conftest import clear_plugin_choice, run_cli, start_simulation


# the test profile on Lucy's stock-comparable styles: the hydrostatic subtraction (the default)
# exists in the plugin's momentum style only, and the stock styles are these tests' reference
NO_SUBTRACTION = {"numerics": {"consistent": {"hydrostatic_subtraction": False}}}


def _numbers(line: str) -> list[float]:
    return [float(t) for t in re.findall(r"[-+]?\d+\.\d+e[-+]\d+", line)]


def test_plugin_lines_carry_the_stock_coefficients(fresh_choice):
    p = resolve(load_config("test", NO_SUBTRACTION))
    fresh_choice.setenv(lammps_plugin.SWITCH, "none")
    stock = pair_section(p)
    assert lammps_plugin.load_lines() == []
    fresh_choice.delenv(lammps_plugin.SWITCH)
    clear_plugin_choice()
    lib, why = lammps_plugin.library()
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
    # the density: the same lines with the style's name changed (the pair_style line and one
    # pair_coeff per fluid-fluid and fluid-wall type pair)
    s_rho = [l for l in stock if "sph/rhosum" in l]
    p_rho = [l for l in plugin if "dcmdt/rhosum" in l]
    assert len(s_rho) == len(p_rho) == 5
    assert [l.replace("dcmdt/rhosum", "sph/rhosum") for l in p_rho[1:]] == s_rho[1:]
    others = lambda lines: [l for l in lines if not re.search("tstat|drag|rhosum", l)]
    assert others(stock) == others(plugin)


@pytest.mark.parametrize("setting, reason", [
    ("compiler", "the compiler /nonexistent/c++ does not run"),
    ("cache", "no place to build the dcmdt plugin"),
])
def test_without_compiler_or_cache_the_stock_style_is_used_and_why(fresh_choice, tmp_path,
                                                                   setting, reason):
    if setting == "compiler":
        fresh_choice.setenv("CXX", "/nonexistent/c++")
    else:                           # the cache root is a file: nothing can be made under it
        (tmp_path / "file").write_text("")
        fresh_choice.setenv("XDG_CACHE_HOME", str(tmp_path / "file"))
    lib, why = lammps_plugin.library()
    assert lib is None and reason in why, why
    chosen = lammps_plugin.choice()
    assert chosen["wall_drag"] == f"dpd/ext/tstat (stock: {why})"
    assert chosen["density_summation"] == f"sph/rhosum (stock: {why})"
    assert chosen["segment_drive"] == f"addforce (stock: {why})"
    p = resolve(load_config("test", NO_SUBTRACTION))
    style = pair_section(p)[0]
    assert " dpd/ext/tstat 0.0 0.0 " in style and " sph/rhosum 1 " in style, style
    # Wendland's kernel and the hydrostatic subtraction (the default) have no stock style: the
    # run stops before anything is written, and says what runs without the plugin
    lammps_plugin.require("lucy")
    with pytest.raises(ValueError, match="needs the compiled dcmdt plugin"):
        lammps_plugin.require("wendland")
    for sets in (("--set", "numerics.consistent.kernel=wendland"), ()):
        out = tmp_path / "run"
        proc = run_cli("simulate", "--profile", "test", *sets, "--out", str(out), check=False)
        assert proc.returncode == 2 and "needs the compiled dcmdt plugin" in proc.stderr, proc.stderr
        assert "without the hydrostatic subtraction" in proc.stderr, proc.stderr
        assert not out.exists()


@pytest.mark.parametrize("value", ["0", "drag,paddle", "rhosum,"])
def test_a_bad_switch_stops_the_run_before_anything_is_written(fresh_choice, tmp_path, value):
    """Only `none` and the styles' names mean something: any other value would otherwise pick
    a set of styles silently."""
    fresh_choice.setenv(lammps_plugin.SWITCH, value)
    with pytest.raises(ValueError, match=f"{lammps_plugin.SWITCH}={value!r}: allowed are unset"):
        lammps_plugin.wanted()
    out = tmp_path / "run"
    proc = run_cli("simulate", "--profile", "test", "--out", str(out), check=False)
    assert proc.returncode == 2 and f"{lammps_plugin.SWITCH}={value!r}" in proc.stderr, proc.stderr
    assert not out.exists()


def _same_outputs(a, b) -> None:
    """Two run directories' thermo, wall displacement and fluid frames, byte for byte."""
    for name in ("thermo.csv", "wall_displacement.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    frames = sorted(p.name for p in (b / "frames").glob("*.gz"))
    assert frames and frames == sorted(p.name for p in (a / "frames").glob("*.gz"))
    for f in frames:
        with gzip.open(a / "frames" / f) as fa, gzip.open(b / "frames" / f) as fb:
            assert fa.read() == fb.read(), f


@pytest.mark.lammps
def test_compiled_drag_and_drive_runs_are_bit_identical_to_the_stock_styles(tmp_path):
    """Three test-profile runs side by side, one rank each: settling and 0.5 s of fast wave,
    all with the compiled density style. The default (compiled drag and drive) against the
    stock drive (fix addforce with atom-style variables), and that against the stock drag
    (dpd/ext/tstat at zero temperature): each pair differs in one style only."""
    args = ("--profile", "test", "--speed", "fast", "--duration", "0.5", "--ranks", "1")
    runs = {"plugin": tmp_path / "plugin", "addforce": tmp_path / "addforce",
            "stock": tmp_path / "stock"}
    switch = {"addforce": "drag,rhosum", "stock": "rhosum"}
    procs = [start_simulation(d, *args, env={**os.environ, lammps_plugin.SWITCH: switch[k]}
                              if k in switch else None) for k, d in runs.items()]
    assert [pr.wait() for pr in procs] == [0, 0, 0]
    meta = {k: json.loads((d / "run.json").read_text()) for k, d in runs.items()}
    leaves_out = f"(stock: {lammps_plugin.SWITCH} leaves it out)"
    assert meta["plugin"]["wall_drag"].startswith("dcmdt/drag (compiled plugin")
    assert meta["addforce"]["wall_drag"].startswith("dcmdt/drag (compiled plugin")
    assert meta["stock"]["wall_drag"] == f"dpd/ext/tstat {leaves_out}"
    assert meta["plugin"]["segment_drive"].startswith("dcmdt/drive (compiled plugin")
    assert meta["addforce"]["segment_drive"] == meta["stock"]["segment_drive"] == f"addforce {leaves_out}"
    assert {m["density_summation"].split()[0] for m in meta.values()} == {"dcmdt/rhosum"}
    assert "fix drive driven dcmdt/drive drive_state" in (runs["plugin"] / "in.lmp").read_text()
    assert "fix drive driven addforce 0.0 v_fy_now v_fz_now" in (runs["addforce"] / "in.lmp").read_text()
    _same_outputs(runs["plugin"], runs["addforce"])
    _same_outputs(runs["addforce"], runs["stock"])


@pytest.fixture(scope="module")
def wave_run(tmp_path_factory):
    """A test-profile run 0.3 s into the fast wave (the wall moving, fluid against it), one
    rank, without the hydrostatic subtraction (the stock momentum style is the reference of
    the momentum's comparison): its last checkpoint is the configuration the force comparisons
    evaluate."""
    run = tmp_path_factory.mktemp("plugin") / "run"
    run_cli("simulate", "--quiet", "--profile", "test", "--speed", "fast", "--duration", "0.3",
            "--ranks", "1", "--set", "numerics.consistent.hydrostatic_subtraction=false",
            "--out", str(run))
    return run


@pytest.mark.lammps
def test_half_list_density_equals_the_stock_summation_to_rounding(wave_run):
    """On a configuration 0.3 s into the fast wave (the wall moving, fluid against it), one
    force evaluation with each style on 1 and 2 ranks (2: the ghosts' shares go back to their
    owners by reverse communication). Tolerances: the two sum the same terms in another order,
    so each density may differ by a few roundings of a sum of ~60 terms (measured: 9e-16
    relative at quick and paper resolution, benchmarks/engine.py --cases halflist); 1e-13
    would catch a missed or doubled pair (a share is >= 1e-4 of a density), a ghost's share
    left out or any reverse-communication error. Forces follow from the densities through
    the Tait pressure; 1e-9 of the largest force on one rank (measured 2e-14); on two ranks
    the stock style's own difference from one rank (the decomposition rounds coordinates;
    1.6e-7 to 3.9e-7 measured) bounds them, so 1e-5 there."""
    run = wave_run
    setup = checkpoint_input(run)
    assert " dcmdt/rhosum 1 " in setup
    for ranks, force_tol in ((1, 1e-9), (2, 1e-5)):
        half = one_force_evaluation(setup, run, f"half_{ranks}", ranks)
        stock = one_force_evaluation(setup.replace("dcmdt/rhosum", "sph/rhosum"), run,
                                     f"stock_{ranks}", ranks)
        assert np.array_equal(half[:, :2], stock[:, :2])
        fluid = stock[:, 1] == 1
        assert fluid.sum() > 1000
        rel = np.abs(half[fluid, 2] / stock[fluid, 2] - 1)
        assert rel.max() < 1e-13, (ranks, rel.max())
        # (the walls are outside compute rho's group, 0 in both dumps: their rho enters no force)
        df = np.abs(half[:, 3:] - stock[:, 3:]).max() / np.abs(stock[:, 3:]).max()
        assert df < force_tol, (ranks, df)


@pytest.mark.lammps
def test_compiled_lucy_momentum_gives_the_stock_forces_to_the_last_bit(wave_run):
    """`dcmdt/sph lucy` writes sph/taitwater/morris's arithmetic in its order (the code its
    Wendland kernel shares): on the wave's configuration, one force evaluation with each on 1
    and 2 ranks, every density and force identical."""
    setup = checkpoint_input(wave_run)
    assert " sph/taitwater/morris " in setup
    compiled = "\n".join(
        l.replace(" sph/taitwater/morris", " dcmdt/sph lucy") if l.startswith("pair_style")
        else l.replace(" sph/taitwater/morris ", " dcmdt/sph ") for l in setup.splitlines())
    for ranks in (1, 2):
        ours = one_force_evaluation(compiled, wave_run, f"sph_{ranks}", ranks)
        stock = one_force_evaluation(setup, wave_run, f"sph_stock_{ranks}", ranks)
        assert (stock[:, 1] == 1).sum() > 1000
        assert np.array_equal(ours, stock), (ranks, np.abs(ours - stock).max())


def _one_evaluation_at_rest(tmp_path, name: str, boundary: str, box: list[str],
                            pair_style: str, s: float, m: float, rho0: float, c0: float,
                            H: float, before: tuple[str, ...] = ()):
    """One force evaluation of the plugin's `dcmdt/rhosum 1 ...` + `dcmdt/sph ...` on a simple
    cubic lattice of spacing s (made by the `box` lines) jittered by 0.1 s (seed 2026), at
    rest (after the input lines `before`): the positions, the densities and the forces LAMMPS
    used, in id order."""
    lib, why = lammps_plugin.library()
    assert lib is not None, why
    dump = tmp_path / f"{name}.txt"
    (tmp_path / f"{name}.lmp").write_text("\n".join([
        "units si", "atom_style sph", f"boundary {boundary}", f"plugin load {lib}",
        f"lattice sc {s}", *box, f"mass 1 {m:.17g}", f"set group all sph/rho {rho0}",
        f"displace_atoms all random {0.1 * s} {0.1 * s} {0.1 * s} 2026 units box",
        "comm_modify vel yes", f"neighbor {0.1 * H} bin", pair_style,
        f"pair_coeff 1 1 dcmdt/rhosum {H:.17g}",
        f"pair_coeff 1 1 dcmdt/sph {rho0} {c0} 0.026 {H:.17g}",
        "compute rho all sph/rho/atom", *before, "run 0",
        f"write_dump all custom {dump.name} id x y z c_rho fx fy fz modify sort id "
        "format float %.17g", ""]))
    proc = subprocess.run(lammps_env.command(f"{name}.lmp", f"{name}.log", 1), cwd=tmp_path,
                          env=lammps_env.environment(), capture_output=True, text=True)
    assert proc.returncode == 0 and dump.exists(), proc.stdout[-2000:]
    d = np.loadtxt(dump, skiprows=9)
    return d[:, 1:4], d[:, 4], d[:, 5:8]


def _tait(rho, rho0: float, c0: float):
    """Tait's pressure with exponent 7, the stock sph/taitwater's."""
    return c0 ** 2 * rho0 / 7 * ((rho / rho0) ** 7 - 1)


def _pressure_pair_forces(x, P, rho, m: float, H: float, periods, kernel=kernels.lucy):
    """The SPH pressure pair sum F_i = -sum_j m^2 (P_i/rho_i^2 + P_j/rho_j^2) W'(r_ij) e_ij,
    evaluated here in numpy, independently of the plugin: the minimum image along each axis
    whose period is given (None: not periodic; H < period / 2), W = N kernel(r / H) / H^3 with
    N the numerical normalisation (kernels.normalisation_3d), W' by central differences (step
    1e-6 H, error ~1e-9). P is each particle's pair pressure: the Tait pressure less any
    hydrostatic state."""
    sep = x[:, None, :] - x[None, :, :]
    for k, period in enumerate(periods):
        if period is not None:
            sep[:, :, k] -= period * np.round(sep[:, :, k] / period)
    r = np.linalg.norm(sep, axis=2)
    norm = kernels.normalisation_3d(kernel)
    W = lambda rr: norm * kernel(rr / H) / H ** 3
    inside = ~np.eye(len(x), dtype=bool) & (r < H)
    step = 1e-6 * H
    dW = (W(r + step) - W(r - step)) / (2 * step)
    unit = np.divide(sep, r[:, :, None], out=np.zeros_like(sep), where=inside[:, :, None])
    coef = -m * m * (P[:, None] / rho[:, None] ** 2 + P[None, :] / rho[None, :] ** 2)
    return (np.where(inside, coef * dW, 0.0)[:, :, None] * unit).sum(axis=1)


@pytest.mark.lammps
def test_wendland_density_and_pressure_force_match_their_formulas(tmp_path):
    """The Wendland kernel of `dcmdt/rhosum ... wendland` and `dcmdt/sph wendland` against the
    formulas evaluated here independently: a jittered lattice of 216 fluid particles in a
    periodic box (6 spacings, support 2.4), at rest, one force evaluation.
    rho_i = m W(0) + sum_j m W(r_ij), W = C (1 - q)^4 (1 + 4q) / H^3 with C the numerical
    normalisation (kernels.normalisation_3d); F_i = -sum_j m^2 (p_i/rho_i^2 + p_j/rho_j^2)
    W'(r_ij) e_ij with W' by central differences and p the Tait pressure. Tolerances: rho 1e-9
    relative (C's quadrature is exact to 1e-15); forces 1e-6 of the largest (W' by
    differences, 1e-9; the pressure amplifies rho's error 7x over its deviation of a few %). A wrong
    constant, power of H or sign is off by orders of magnitude."""
    s, n, rho0, c0 = 0.004, 6, 1017.0, 5.0
    H, m = 2.4 * s, rho0 * s ** 3
    x, rho, force = _one_evaluation_at_rest(
        tmp_path, "w", "p p p",
        [f"region box block 0 {n} 0 {n} 0 {n}", "create_box 1 box", "create_atoms 1 box"],
        "pair_style hybrid/overlay dcmdt/rhosum 1 wendland dcmdt/sph wendland",
        s, m, rho0, c0, H)
    L = n * s
    sep = x[:, None, :] - x[None, :, :]
    sep -= L * np.round(sep / L)                        # minimum image (H < L / 2)
    r = np.linalg.norm(sep, axis=2)
    C = kernels.normalisation_3d(kernels.wendland_c2)
    W = lambda rr: C * kernels.wendland_c2(rr / H) / H ** 3
    off = ~np.eye(len(x), dtype=bool)
    rho_ref = m * (W(0.0) + np.where(off, W(r), 0.0).sum(axis=1))
    assert np.abs(rho / rho_ref - 1).max() < 1e-9
    assert 0.003 < np.abs(rho_ref / rho0 - 1).max() < 0.3      # the jitter moved the densities
    f_ref = _pressure_pair_forces(x, _tait(rho_ref, rho0, c0), rho_ref, m, H, (L, L, L),
                                  kernels.wendland_c2)
    assert np.abs(force - f_ref).max() < 1e-6 * np.abs(f_ref).max()


@pytest.mark.lammps
@pytest.mark.parametrize("uniform", [False, True], ids=["hydrostatic", "uniform"])
def test_hydrostatic_subtraction_forces_match_their_formula(tmp_path, uniform):
    """`dcmdt/sph lucy hydro GX GY GZ C [uniform]` against its formula evaluated here: the
    jittered lattice of the Wendland test (216 particles at rest), periodic in x and y but not
    along gravity (-z; a hydrostatic field has no periodic image), Lucy's kernel, the level
    mid-box. F_i = -sum_j m^2 ((p_i - h_i)/rho_i^2 + (p_j - h_j)/rho_j^2)
    W'(r_ij) e_ij - [h_i > 0] m rho0 g / rho_i, with h = rho0 max(g . x + C, 0) at each
    particle's own position (its x, y images have the same) and rho the densities LAMMPS used
    (dumped): below the level the hydrostatic state is subtracted, above it the forces are the
    plain ones (a particle lifted above the level has its weight). With `uniform` (the density
    carries only the pressure beyond the hydrostatic state) the pair forces take p itself, h = 0
    in them, and the body term is the same. Tolerance 1e-6 of the largest force (W' by central
    differences); the hydrostatic part moves the forces by far more (checked), and so do the
    clamp at the level (checked: the unclamped state of the style before 2026-12-22 fails) and
    the other form of the pair pressure (checked), so a wrong sign, level, clamp, body term or
    form fails."""
    s, n, rho0, c0, grav = 0.004, 6, 1017.0, 5.0, 9.81
    H, m = 2.4 * s, rho0 * s ** 3
    L = n * s
    C = grav * 0.5 * L                                   # the level mid-box
    x, rho, force = _one_evaluation_at_rest(
        tmp_path, "h", "p p f",
        [f"region box block 0 {n} 0 {n} -1 {n + 1}", "create_box 1 box",
         f"region fill block 0 {n} 0 {n} 0 {n - 0.5}", "create_atoms 1 region fill"],
        f"pair_style hybrid/overlay dcmdt/rhosum 1 dcmdt/sph lucy hydro 0 0 {-grav} {C:.17g}"
        + (" uniform" if uniform else ""), s, m, rho0, c0, H)
    p = _tait(rho, rho0, c0)
    h_lin = rho0 * (-grav * x[:, 2] + C)                # the hydrostatic state, unclamped
    h_own = np.maximum(h_lin, 0.0)                      # (z has no images: each its own)
    assert 50 < (h_lin < 0).sum() < 166                 # particles on both sides of the level

    def reference(h, body):
        f = _pressure_pair_forces(x, p - h, rho, m, H, (L, L, None))
        f[:, 2] += body * m * rho0 * grav / rho
        return f
    below = (h_own > 0).astype(float)
    f_sub, f_uni = reference(h_own, below), reference(np.zeros_like(h_own), below)
    f_ref, f_other = (f_uni, f_sub) if uniform else (f_sub, f_uni)
    scale = np.abs(f_ref).max()
    assert np.abs(force - f_ref).max() < 1e-6 * scale
    assert np.abs(f_other - f_ref).max() > 1e-2 * scale
    f_plain = reference(np.zeros_like(h_own), 0.0)
    assert np.abs(f_plain - f_ref).max() > 1e-2 * scale
    f_unclamped = reference(0.0 if uniform else h_lin, 1.0)
    assert np.abs(f_unclamped - f_ref).max() > 1e-2 * scale


@pytest.mark.lammps
def test_fluid_lifted_above_the_subtraction_level_keeps_its_weight(tmp_path):
    """A detached blob of fluid above the hydrostatic subtraction's level (a splash, a film
    left on the roof of the lumen): its pair forces are internal and cancel, so with fix
    gravity it falls at g only if the style adds no force of its own there. One force
    evaluation of an isolated, jittered 3 x 3 x 3 cube, 2 spacings above the level: the summed
    force must vanish (conservation: the pair term is antisymmetric; 1e-9 of the cube's
    weight, round-off). Before 2026-12-22 the style gave every particle the hydrostatic body
    force -m rho0 g / rho, which lifted this cube at 1-2 g (its summation density is below rho0
    at the blob's edges): that fails by 9 orders."""
    s, rho0, c0, grav = 0.004, 1017.0, 5.0, 9.81
    H, m = 2.4 * s, rho0 * s ** 3
    C = grav * 3.0 * s                                   # the level 3 spacings above z = 0
    x, rho, force = _one_evaluation_at_rest(
        tmp_path, "lifted", "f f f",
        ["region box block -4 12 -4 12 -4 12", "create_box 1 box",
         "region blob block 0 2.5 0 2.5 5 7.5", "create_atoms 1 region blob"],
        f"pair_style hybrid/overlay dcmdt/rhosum 1 dcmdt/sph lucy hydro 0 0 {-grav} {C:.17g}",
        s, m, rho0, c0, H)
    assert len(x) == 27 and x[:, 2].min() > 4.5 * s      # all above the level
    weight = 27 * m * grav
    assert np.abs(force.sum(axis=0)).max() < 1e-9 * weight
    assert np.abs(force).max() > 1e-3 * weight           # the pair forces are there


@pytest.mark.lammps
def test_surface_level_follows_each_side_of_its_break(tmp_path):
    """`hydro ... surface BIN LAYER OFFSET break X` against its formula evaluated here: two
    jittered blocks of fluid side by side at rest, 6 layers deep left of X and 3 right of it
    (the lumen and the drain tank beside the flexure's weir), x not periodic, one force
    evaluation. Each particle's hydrostatic state h = rho0 max(level - g z, 0) takes its own
    side's level (bins laid from the break; `lammps_input.surface_level`, the mode's
    statement in Python, with the twin's BIN, LAYER and OFFSET), and the body force
    below the level is -m rho0 (g + slope e_x) / rho; the pair sum as in the test above.
    Tolerance 1e-6 of the largest force. The same formula with the bins laid from the box's
    edge (the style before the break, one bin straddling X takes the deep side's top) differs
    from the forces by over 1 %, and a level that ignores the slope (only the jitter's here) by
    over 10x the tolerance: so a bin laid wrong, an interpolation across X or a missing slope
    term fails."""
    s, rho0, c0, grav = 0.004, 1017.0, 5.0, 9.81
    H, m = 2.4 * s, rho0 * s ** 3
    X = 5.5 * s
    x, rho, force = _one_evaluation_at_rest(
        tmp_path, "brk", "f p f",
        ["region box block -1 13 0 6 -1 9", "create_box 1 box",
         "region deep block -0.5 5.2 0 5.5 -0.5 5.2", "create_atoms 1 region deep",
         "region shallow block 5.8 11.5 0 5.5 -0.5 2.2", "create_atoms 1 region shallow"],
        f"pair_style hybrid/overlay dcmdt/rhosum 1 dcmdt/sph lucy hydro 0 0 {-grav} 0 "
        f"surface {lammps_input.SURFACE_BIN_OVER_SPACING * s:.17g} "
        f"{lammps_input.SURFACE_LAYER_OVER_SPACING * s:.17g} "
        f"{lammps_input.SURFACE_OFFSET_OVER_SPACING * s:.17g} break {X:.17g}",
        s, m, rho0, c0, H)
    assert len(x) == 216 + 108
    Ly = 6 * s
    p = _tait(rho, rho0, c0)

    def reference(level, slope):
        h = rho0 * np.maximum(level - grav * x[:, 2], 0.0)
        f = _pressure_pair_forces(x, p - h, rho, m, H, (None, Ly, None))
        below = h > 0
        f[below, 0] -= m * rho0 * slope[below] / rho[below]
        f[below, 2] += m * rho0 * grav / rho[below]
        return f, h
    b_len = lammps_input.SURFACE_BIN_OVER_SPACING * s
    xlo_break = X - np.ceil((X + s) / b_len) * b_len     # whole bins from X down past the box

    def table(origin, kbreak):
        lv, sl = lammps_input.surface_level(x[:, 0], x[:, 2], rho, rho0, s, origin, 4, kbreak)
        assert np.isfinite(lv).all()                    # every bin here holds fluid
        return grav * lv, grav * sl
    level, slope = table(xlo_break, 2)
    f_ref, h = reference(level, slope)
    deep = x[:, 0] < X
    assert (level[deep] > 3.5 * s * grav).all() and (level[~deep] < 2.0 * s * grav).all()
    assert (h > 0).sum() > 200 and (h == 0).sum() > 50  # below and above each side's level
    scale = np.abs(f_ref).max()
    assert np.abs(force - f_ref).max() < 1e-6 * scale
    f_edge, _ = reference(*table(-s, -1))
    assert np.abs(f_edge - f_ref).max() > 1e-2 * scale
    f_flat, _ = reference(level, np.zeros_like(slope))   # the jitter's slope: small, seen
    assert np.abs(f_flat - f_ref).max() > 1e-5 * scale


@pytest.mark.lammps
def test_surface_traction_is_the_gradient_of_its_potential(tmp_path):
    """`hydro ... surface BIN LAYER OFFSET traction STEP SOFT CELL FILE` against its statement
    evaluated here. A jittered block of fluid, 5 layers, periodic in x (two bins of 4 spacings)
    and y; a first evaluation at step 0 freezes the rest state (STEP = 0) and writes it; the
    fluid of one bin is then lifted by a quarter spacing (a crest) and the forces evaluated
    again. The rest state in FILE must be the statement's at the first positions: per bin the
    soft maximum L_b = Z + SOFT ln sum_i phi_b(x_i) exp((z_i - Z) / SOFT) (phi_b the hat
    functions of the bin centres), the stiffness K_b = rho0 g x the bin's columns of CELL x
    CELL holding fluid. The forces must then be the pair sum with h = rho0 (C - g z)
    unclipped, the weight cancelled for every particle up to LIFT above the level
    (-m rho0 g / rho; the top layer, above it, keeps its weight), and -grad U of
    U = 1/2 sum_b K_b (eta_b - L_b)^2 taken here by central differences of U itself (not of
    the plugin's analytic gradient): 1e-6 of the largest force. The traction moves the forces
    by more than 100x that tolerance (checked), and sums to the weight of the fluid lifted above
    the rest level, -sum_b K_b (eta_b - L_b)."""
    s, rho0, c0, grav = 0.004, 1017.0, 5.0, 9.81
    H, m = 2.4 * s, rho0 * s ** 3
    b_len, layer, offset = 4 * s, 0.5 * s, 0.5 * s
    C = grav * 2.5 * s                                    # the fixed level mid-block
    soft, cell, lift = 3 * s, s, s
    Lx, Ly = 8 * s, 6 * s
    rest = tmp_path / "rest.txt"
    first = tmp_path / "first.txt"
    x, rho, force = _one_evaluation_at_rest(
        tmp_path, "trac", "p p f",
        ["region box block 0 8 0 6 -1 9", "create_box 1 box",
         "region fill block 0 8 0 6 -0.5 4.5", "create_atoms 1 region fill"],
        f"pair_style hybrid/overlay dcmdt/rhosum 1 dcmdt/sph lucy hydro 0 0 {-grav} {C:.17g} "
        f"surface {b_len:.17g} {layer:.17g} {offset:.17g} traction 0 {soft:.17g} {cell:.17g} "
        f"{lift:.17g} "
        f"{rest.name}", s, m, rho0, c0, H,
        before=("run 0", f"write_dump all custom {first.name} id x y z c_rho modify sort id "
                "format float %.17g", f"region crest block 0 {b_len / s} 0 6 -1 9",
                "group crest region crest", f"displace_atoms crest move 0 0 {0.25 * s} units box"))
    x0 = np.loadtxt(first, skiprows=9)[:, 1:4]
    rho_0 = np.loadtxt(first, skiprows=9)[:, 4]
    assert len(x) == 240 and (np.abs(x - x0).max() > 0.2 * s)

    def phi(xx):                                # hat weights of the two periodic bins
        u = xx / b_len - 0.5
        b0 = np.floor(u)
        f = u - b0
        w = np.zeros((len(xx), 2))
        for b, wb in ((b0, 1 - f), (b0 + 1, f)):
            np.add.at(w, (np.arange(len(xx)), (b % 2).astype(int)), wb)
        return w

    def eta(pos, like):                         # only the fluid-like particles count
        w = phi(pos[like, 0])
        Z = pos[like, 2].max()
        return Z + soft * np.log((w * np.exp((pos[like, 2] - Z) / soft)[:, None]).sum(axis=0))

    head = rest.read_text().split("\n")
    assert int(head[0]) == 2
    LK = np.array([[float(v) for v in line.split()] for line in head[1:3]])
    like0 = rho_0 >= 0.7 * rho0
    assert like0.all()                           # every particle counts (a full block)
    assert np.allclose(LK[:, 0], eta(x0, like0), rtol=0, atol=1e-12)
    assert np.allclose(LK[:, 1], rho0 * grav * 24 * cell ** 2, rtol=1e-12)

    # a particle whose summation density is below 0.7 rho0 is not fluid: no level, no
    # traction, no body force, no h (a few at the step the lift makes between the bins)
    like = rho >= 0.7 * rho0
    assert (~like).sum() < 12

    def U(pos):
        return 0.5 * (LK[:, 1] * (eta(pos, like) - LK[:, 0]) ** 2).sum()
    step = 1e-7 * s
    trac = np.zeros_like(x)
    for i in range(len(x)):
        for k in (0, 2):
            up, dn = x.copy(), x.copy()
            up[i, k] += step; dn[i, k] -= step
            trac[i, k] = -(U(up) - U(dn)) / (2 * step)
    h = np.where(like, rho0 * (C - grav * x[:, 2]), 0.0)      # unclipped: negative above
    f_ref = _pressure_pair_forces(x, _tait(rho, rho0, c0) - h, rho, m, H, (Lx, Ly, None))
    light = like & (x[:, 2] < C / grav + lift)  # up to LIFT above the level: weightless
    f_ref[light, 2] += m * rho0 * grav / rho[light]
    scale = np.abs(f_ref + trac).max()
    assert np.abs(force - (f_ref + trac)).max() < 1e-6 * scale
    assert np.abs(trac).max() > 1e-4 * scale
    assert (h < 0).sum() > 40                   # p_h unclipped above the level
    assert 20 < (like & ~light).sum() < 60      # the top layer, above LIFT: its weight kept
    # each bin's share sums to its weight above the rest level, pushed down
    lift = eta(x, like) - LK[:, 0]
    assert lift[0] > 0.1 * s and 0 <= lift[1] < lift[0]
    assert trac[:, 2].sum() == pytest.approx(-(LK[:, 1] * lift).sum(), rel=1e-5)


@pytest.mark.lammps
@pytest.mark.parametrize("ranks", [1, 2])
def test_continuity_density_takes_the_drift_velocity(tmp_path, ranks):
    """`dcmdt/rhosum 1 continuity` with `dcmdt/sph lucy nodrho` under fix sph: one step of a
    jittered periodic lattice (216 particles, support 2.0 spacings) with random velocities
    (seeded, up to 2 cm/s), against the update evaluated here: rho(1) = rho(0) + dt sum_j m
    (v_i - v_j) . (x_i - x_j) W'(r_ij) / r_ij, at the positions x(1) LAMMPS drifted to and the
    velocities v(1/2) = v(0) + dt/2 f(0) / m it drifted with (f(0) the set-up's forces, dumped),
    Lucy's W' by central differences. Tolerance 1e-6 of the largest change (W' by differences).
    A density still kicked by fix sph (nodrho not honoured) moves by about twice as much, one
    updated at a run's set-up as well moves at `run 0` (checked: rho(0) = rho0 exactly), and
    vest instead of v(1/2), or x(0) instead of x(1), differ by more than the tolerance
    (checked against both)."""
    lib, why = lammps_plugin.library()
    assert lib is not None, why
    s, n, rho0, c0, dt = 0.004, 6, 1017.0, 5.0, 4.0e-4
    H, m, L = 2.0 * s, rho0 * s ** 3, n * s
    names = ("d0", "d1")
    (tmp_path / "c.lmp").write_text("\n".join([
        "units si", "atom_style sph", "boundary p p p", f"plugin load {lib}",
        f"lattice sc {s}", f"region box block 0 {n} 0 {n} 0 {n}", "create_box 1 box",
        "create_atoms 1 box", f"mass 1 {m:.17g}", f"set group all sph/rho {rho0}",
        f"displace_atoms all random {0.1 * s} {0.1 * s} {0.1 * s} 2026 units box",
        *(f"variable v{c} atom 0.02*random(-1,1,{seed})" for c, seed in zip("xyz", (11, 12, 13))),
        "velocity all set v_vx v_vy v_vz", "comm_modify vel yes", f"neighbor {0.1 * H} bin",
        "pair_style hybrid/overlay dcmdt/rhosum 1 continuity dcmdt/sph lucy nodrho",
        f"pair_coeff 1 1 dcmdt/rhosum {H:.17g}",
        f"pair_coeff 1 1 dcmdt/sph {rho0} {c0} 0.026 {H:.17g}",
        "compute rho all sph/rho/atom", "fix integrate all sph", f"timestep {dt}",
        # the first set-up gives the ghosts vest only after their forces (fix sph sets it in
        # setup_pre_force, after the set-up's communication): f(0) from a second one
        "run 0", "run 0", f"write_dump all custom {names[0]}.txt id x y z vx vy vz c_rho fx fy fz "
        "modify sort id format float %.17g",
        "run 1", f"write_dump all custom {names[1]}.txt id x y z vx vy vz c_rho fx fy fz "
        "modify sort id format float %.17g", ""]))
    proc = subprocess.run(lammps_env.command("c.lmp", "c.log", ranks), cwd=tmp_path,
                          env=lammps_env.environment(), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:]
    d0, d1 = (np.loadtxt(tmp_path / f"{k}.txt", skiprows=9) for k in names)
    x0, v0, rho_0, f0 = d0[:, 1:4], d0[:, 4:7], d0[:, 7], d0[:, 8:11]
    x1, rho_1 = d1[:, 1:4], d1[:, 7]
    assert np.all(rho_0 == rho0)                         # no update at a set-up
    v_half = v0 + 0.5 * dt * f0 / m
    assert np.abs(x1 - (x0 + dt * v_half)).max() < 1e-12  # fix sph's drift, as read here
    K = kernels.normalisation_3d(kernels.lucy)
    W = lambda rr: K * kernels.lucy(rr / H) / H ** 3
    step = 1e-6 * H

    def change(x, v):
        sep = x[:, None, :] - x[None, :, :]
        sep -= L * np.round(sep / L)                     # minimum image (H < L / 2)
        r = np.linalg.norm(sep, axis=2)
        inside = ~np.eye(len(x), dtype=bool) & (r < H)
        dW = (W(r + step) - W(r - step)) / (2 * step)
        dv = v[:, None, :] - v[None, :, :]
        rate = np.where(inside, m * (dv * sep).sum(axis=2) * dW
                        / np.where(inside, r, 1.0), 0.0).sum(axis=1)
        return dt * rate
    want = change(x1, v_half)
    got = rho_1 - rho0
    assert np.abs(want).max() > 1e-4 * rho0               # the velocities move the density
    tol = 1e-6 * np.abs(want).max()
    assert np.abs(got - want).max() < tol
    vest = v0 + dt * f0 / m
    for wrong in (change(x1, vest), change(x0, v_half)):
        assert np.abs(got - wrong).max() > tol


def test_continuity_numerics_write_the_drift_update_and_its_coefficients():
    """`numerics.consistent.density: continuity`: the density style is the plugin's update with
    the drift, at the momentum's support, fix sph's kicks emptied (`nodrho`), and the Morris
    coefficient is the profile's continuity entry (config/profiles/test.yaml), not the
    summation's: the continuity fluid with the summation's HIVIS coefficient acts as about
    1.5 x HIVIS (docs/engine.md 2)."""
    p = resolve(load_config("test", {"run": {"fluid": "HIVIS"},
                                     "numerics": {"consistent": {"density": "continuity"}}}))
    lines = pair_section(p, 0.0)
    style = lines[0].split()
    assert style[style.index("dcmdt/rhosum") + 1:][:2] == ["1", "continuity"]
    assert "nodrho" in style and style.index("nodrho") > style.index("dcmdt/sph")
    rho = [l for l in lines[1:] if " dcmdt/rhosum " in l]
    assert len(rho) == 4 and all(float(l.split()[-1]) == float(f"{p.numerics.h_m:.6e}")
                                 for l in rho)
    sph = [l for l in lines if " dcmdt/sph " in l and l.startswith("pair_coeff")]
    assert [float(v) for v in sph[0].split()[-2:]] == [float(f"{0.04485:.6e}"),
                                                       float(f"{p.numerics.h_m:.6e}")]
    summed = resolve(load_config("test", {"run": {"fluid": "HIVIS"}}))
    assert summed.numerics.morris_viscosity_pa_s == 0.07338
