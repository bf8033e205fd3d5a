"""LAMMPS input generation from typed parameters (no physics decided here that config.py did not).

Model in LAMMPS terms:
- fluid (type 1): SPH, `fix sph`, gravity; Tait EOS; Morris (physical, calibrated) or Monaghan
  viscosity; summation density every step in both numerics sets, by the plugin style
  `dcmdt/rhosum` (`sph/rhosum`'s sums on a half list; dcmdt.lammps_plugin), or where it cannot
  be built the stock `sph/rhosum`.
- membrane (types 2 driven, 3 passive): harmonic bonds (K = k/2), a stiff 3D tether
  `spring/self` (K = k) to the neutral position, damping `fix viscous`, and on driven particles
  the radial force -K occ(t) R r_hat that moves the tether's equilibrium to R_p - occ(t) R:
  the segment's force controller (SPEC 1.3).
- rigid wall (type 4): fixed rows, caps, weir, drain tank; never integrated (with
  `adaptive_tone` the fixed rows are moved, by `set`, with the tone controller's lumen).
- wall-fluid: `soft` repulsion (SPEC 1.5) plus a pairwise drag on the relative velocity along
  and across the pair axis: the no-slip coupling. The drag is the plugin style `dcmdt/drag`
  (dcmdt.lammps_plugin), or where it cannot be built the stock `dpd/ext/tstat` at T = 0, whose
  forces it equals bit for bit.

The run is split into chunks; after each, a restart file is written and announced on stdout
("DCMDT_CHECKPOINT step file"), so that an interrupted run resumes from the last chunk.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import geometry as geo
from . import lammps_plugin
from . import rheology
from .kernels import wall_fill_scale
from .config import SimulationParams
from .motility import Schedule, lammps_variables

MOBILE_TYPES = (geo.DRIVEN, geo.PASSIVE)
SETTLE_STAGES = 3
# adaptive_tone's controller (settling stages 1 and 2): runs per stage, fraction of the gap
# closed per run, largest contraction per run (spacings), largest tone (fraction of R)
TONE_ITERATIONS, TONE_GAIN, TONE_STEP_OVER_SPACING, TONE_MAX = 20, 0.3, 0.05, 0.5


@dataclass(frozen=True)
class Plan:
    """Step bookkeeping of a run: every interval is a whole number of time steps."""
    dt_s: float
    settle_steps: int
    total_steps: int
    output_every: int
    ovito_every: int
    thermo_every: int
    drive_every: int                   # steps between refreshes of the segment drive
    chunk_ends: tuple[int, ...]        # last step of each chunk (checkpoint steps)


def make_plan(p: SimulationParams) -> Plan:
    dt = p.numerics.dt_s
    steps = lambda seconds: max(1, int(round(seconds / dt)))
    settle = int(round(p.numerics.settle_s / dt))
    total = settle + steps(p.run.duration_s)
    drive = p.numerics.drive_refresh_steps
    # Checkpoints fall on drive refresh steps (a resume re-samples the drive: bit-identical
    # only there; config._time_step makes the settling phase a whole number of refreshes).
    aligned = lambda step: max(drive, drive * round(step / drive))
    every_ckpt = aligned(steps(p.run.checkpoint_interval_s))
    ends = list(range(settle + every_ckpt, total, every_ckpt)) + [total]
    if settle:
        # settling in SETTLE_STAGES chunks whose damping falls by 10x each (a gentle release)
        ends = [aligned(settle * (i + 1) / SETTLE_STAGES) for i in range(SETTLE_STAGES - 1)] \
            + [settle] + ends
    return Plan(dt, settle, total, steps(p.run.output_interval_s), steps(p.run.ovito_interval_s),
                steps(p.run.thermo_interval_s), drive, tuple(sorted(set(ends))))


def write_data(path: Path, particles: geo.Particles, p: SimulationParams) -> None:
    """LAMMPS data file, atom_style hybrid sph bond: id type x y z rho esph cv molecule."""
    pos = particles.position_m
    n = pos.shape[0]
    lo = pos.min(axis=0) - 0.03
    hi = pos.max(axis=0) + 0.03
    rho = np.full(n, p.fluid.rho0_kg_m3)
    fluid = particles.atom_type == geo.FLUID
    # the continuity density is the fluid's own state (no summation resets it): it starts in
    # the hydrostatic balance its Tait pressure needs (at rho0 where the density carries only
    # the pressure beyond the hydrostatic state, `rest_density: uniform`)
    if p.numerics.hydrostatic_initial_density or (p.numerics.density == "continuity"
                                                  and p.numerics.rest_density != "uniform"):
        height = geo.fluid_height(pos[fluid], p.fluid.gravity_direction)
        rho[fluid] = geo.hydrostatic_density(height, particles.fluid_level_z_m,
                                             p.fluid.rho0_kg_m3, p.numerics.c0_m_s,
                                             p.fluid.gravity_m_s2)
    fluid_mass = p.numerics.fluid_particle_mass_kg(p.fluid.rho0_kg_m3)
    classes = rheology.classes_for(p)
    extra = classes.types[1:] if classes else ()
    lines = ["dcmdt system (SI units)", "",
             f"{n} atoms", f"{4 + len(extra)} atom types", f"{particles.bonds.shape[0]} bonds",
             "2 bond types", "",
             f"{lo[0]:.6f} {hi[0]:.6f} xlo xhi", f"{lo[1]:.6f} {hi[1]:.6f} ylo yhi",
             f"{lo[2]:.6f} {hi[2]:.6f} zlo zhi", "", "Masses", "",
             f"1 {fluid_mass:.6e}"]
    # Wall types carry an SPH mass (their share of the density summation, filling the soft
    # wall's exclusion layer); their inertia is the per-atom mass set in the input script.
    lines += [f"{t} {wall_sph_mass(particles, p):.6e}" for t in (2, 3, 4)]
    lines += [f"{t} {fluid_mass:.6e}" for t in extra]      # viscosity classes: fluid
    lines += ["", "Atoms # hybrid", ""]
    lines += [f"{i + 1} {t} {x:.7f} {y:.7f} {z:.7f} {r:.6f} 0.0 1.0 {s}"
              for i, (t, (x, y, z), r, s) in enumerate(zip(particles.atom_type, pos, rho,
                                                           particles.segment))]
    lines += ["", "Bonds", ""]
    lines += [f"{k + 1} {bt} {i + 1} {j + 1}" for k, (bt, i, j) in enumerate(particles.bonds)]
    path.write_text("\n".join(lines) + "\n")


def wall_sph_mass(particles: geo.Particles, p: SimulationParams) -> float:
    """SPH mass of a wall particle: the fluid mass of the exclusion layer it stands for,
    rho0 x (area per ring particle) x (distance from wall particles to the fluid's boundary
    + half a fluid spacing), so the summation density near the wall sees a full kernel."""
    g = p.geometry
    area = 2 * math.pi * particles.membrane_radius_m / g.particles_per_ring * g.ring_spacing_m
    return p.fluid.rho0_kg_m3 * area * p.numerics.wall_cutoff_m


def wall_fill(p: SimulationParams, wall_radius_m: float,
              wall_mass_kg: float) -> tuple[float, float] | None:
    """The fluid-wall pairs' support and the wall mass's factor where the walls fill the fluid's
    summation kernel at its first layer (numerics wall_fill_reach_over_spacing > 0), else None.
    The support is the soft wall's cutoff + the reach in fluid spacings; the factor makes the
    walls' share of a first-layer particle's density (a cylinder of wall particles of radius
    `wall_radius_m`, the lumen's rings, each of SPH mass `wall_mass_kg`) what the fluid beyond
    the boundary would give it (kernels.wall_fill_scale)."""
    n, g = p.numerics, p.geometry
    if n.wall_fill_reach_over_spacing <= 0:
        return None
    support = n.wall_cutoff_m + n.wall_fill_reach_over_spacing * n.fluid_spacing_m
    ratio = wall_mass_kg / n.fluid_particle_mass_kg(p.fluid.rho0_kg_m3)
    scale = wall_fill_scale(n.kernel, n.fluid_spacing_m, n.h_density_m, support, n.wall_cutoff_m,
                            wall_radius_m, g.particles_per_ring, g.ring_spacing_m, ratio)
    return support, scale


def neighbor_line(n) -> str:
    """The neighbour lists' skin (`numerics.neighbor_skin_over_h` of the support). The lists are
    checked every step and rebuilt once a particle has moved half the skin, so the skin only
    trades the pairs each pair style visits (all within support + skin: 1.95x those within the
    support at 0.25 h, 1.33x at 0.1 h) against more frequent rebuilds (docs/engine.md, 6)."""
    return f"neighbor {n.neighbor_skin_m:.6e} bin"


SURFACE_BIN_OVER_SPACING = 4.0
SURFACE_LAYER_OVER_SPACING = 0.5
SURFACE_OFFSET_OVER_SPACING = -0.5
# `hydrostatic_level: traction`: the surface area of a bin is counted in columns of one
# spacing; the rest state is written here (relative to the run's working directory)
TRACTION_CELL_OVER_SPACING = 1.0
# fluid more than this above the fixed level keeps its weight after the rest step (a splash, a
# film left on the roof: the potential barely moves for a few particles)
TRACTION_LIFT_OVER_SPACING = 1.0
TRACTION_REST_FILE = "traction_rest.txt"


def surface_level(x_m: np.ndarray, height_m: np.ndarray, rho: np.ndarray, rho0: float,
                  spacing_m: float, origin_m: float, nbins: int, kbreak: int = -1
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The level of `hydrostatic_level: surface` at each particle, as the plugin's `surface`
    mode finds it (its comment in dcmdt/plugin/pair_dcmdt_sph.cpp): axial bins of
    SURFACE_BIN_OVER_SPACING spacings from origin_m; in each, the mean height of the fluid
    (summation density >= 0.7 rho0) within SURFACE_LAYER_OVER_SPACING of the bin's highest
    particle, plus SURFACE_OFFSET_OVER_SPACING; linear between bin centres, with its slope;
    the particle's own bin's level without slope beyond the outer centres, next to a bin
    without fluid or across the break (kbreak: the first bin past it, -1 for none). Returns
    the level (m; NaN in a bin without fluid) and its slope along x."""
    b_len = SURFACE_BIN_OVER_SPACING * spacing_m
    own_bin = np.clip(np.floor((x_m - origin_m) / b_len).astype(int), 0, nbins - 1)
    table = np.full(nbins, np.nan)
    counted = rho >= 0.7 * rho0
    for b in range(nbins):
        hb = height_m[(own_bin == b) & counted]
        if hb.size:
            table[b] = (hb[hb >= hb.max() - SURFACE_LAYER_OVER_SPACING * spacing_m].mean()
                        + SURFACE_OFFSET_OVER_SPACING * spacing_m)
    u = (x_m - origin_m) / b_len - 0.5
    b = np.floor(u).astype(int)
    c = b + 1
    bb, cc = np.clip(b, 0, nbins - 1), np.clip(c, 0, nbins - 1)
    own = ((b < 0) | (c >= nbins) | (c == kbreak) | np.isnan(table[bb]) | np.isnan(table[cc]))
    with np.errstate(invalid="ignore"):
        level = np.where(own, table[own_bin], table[bb] + (u - b) * (table[cc] - table[bb]))
        slope = np.where(own, 0.0, (table[cc] - table[bb]) / b_len)
    return level, slope


def pair_section(p: SimulationParams, level_m: float | None = None,
                 surface_break_m: float | None = None, rest_step: int = 0,
                 rest_file: str = TRACTION_REST_FILE,
                 fill: tuple[float, float] | None = None) -> list[str]:
    """pair_style and pair_coeff lines of the fluid model (shared with dcmdt.verification).
    With the level following the surface, `surface_break_m` is an axial position the level is
    never interpolated across (the DCM's flexure weir: the lumen's and the tank's surfaces).
    With the traction, `rest_step` is the step its rest state is frozen at (the end of
    settling) and `rest_file` where it is kept for a resumed run.
    With shear-thinning rheology every viscosity class is a fluid type; a pair of classes
    interacts with the harmonic mean of their coefficients, and the wall's no-slip drag
    follows the class's viscosity."""
    n = p.numerics
    fluid = p.fluid
    rc = n.wall_cutoff_m
    classes = rheology.classes_for(p)
    ftypes = classes.types if classes else (1,)
    styles = []
    # the summation density: the plugin's half-list style, or the stock one (the same sums in
    # another order; dcmdt.lammps_plugin)
    # the fluid momentum: the stock style, or the plugin's (Lucy's kernel: the stock forces to
    # the last bit, when DCMDT_COMPILED_STYLES asks for it; another kernel: only the plugin's)
    rhosum = lammps_plugin.DENSITY if lammps_plugin.compiled("rhosum") else "sph/rhosum"
    sph_style = "sph/taitwater/morris" if n.viscosity == "morris" else "sph/taitwater"
    # the hydrostatic subtraction (the plugin's momentum style): p_h = rho0 (g . x + |g| level)
    hydro = ""
    if n.hydrostatic_subtraction and level_m is not None and fluid.gravity_m_s2 > 0:
        gv = " ".join(f"{fluid.gravity_m_s2 * c:.9g}" for c in fluid.gravity_direction)
        hydro = f" hydro {gv} {fluid.gravity_m_s2 * level_m:.9g}"
        if n.hydrostatic_level in ("surface", "traction"):
            # the level found from the fluid itself: bins of SURFACE_BIN_OVER_SPACING spacings
            # along the axis, the mean height of each bin's top layer (within half a spacing
            # of its highest particle), the level half a spacing below those centres
            # (`traction`: these bins for its potential, the level the fixed one; its rest
            # state frozen at `rest_step`)
            s = n.fluid_spacing_m
            traction = n.hydrostatic_level == "traction"
            hydro += (f" surface {SURFACE_BIN_OVER_SPACING * s:.9g} {SURFACE_LAYER_OVER_SPACING * s:.9g}"
                      f" {SURFACE_OFFSET_OVER_SPACING * s:.9g}")
            if surface_break_m is not None:
                hydro += f" break {surface_break_m:.9g}"
            if traction:
                hydro += (f" traction {int(rest_step)} {n.traction_softness_over_spacing * s:.9g}"
                          f" {TRACTION_CELL_OVER_SPACING * s:.9g}"
                          f" {TRACTION_LIFT_OVER_SPACING * s:.9g} {rest_file}")
        if n.rest_density == "uniform":  # the density carries the pressure beyond p_h
            hydro += " uniform"
    continuity = n.density == "continuity"
    if n.kernel != "lucy" or n.hydrostatic_subtraction or continuity:  # config.resolve: Morris
        lammps_plugin.require(n.kernel, n.hydrostatic_subtraction, continuity)
        rhosum, sph_style = lammps_plugin.DENSITY, lammps_plugin.MOMENTUM
        # the continuity density: the plugin's update with the drift, fix sph's kicks emptied
        # (dcmdt/plugin/pair_dcmdt_rhosum.cpp: the kicks alone grow acoustic modes)
        dens = " continuity" if continuity else (f" {n.kernel}" if n.kernel != "lucy" else "")
        styles += [f"{rhosum} 1{dens}",
                   f"{sph_style} {n.kernel}{hydro}" + (" nodrho" if continuity else "")]
    else:
        if n.viscosity == "morris" and lammps_plugin.compiled("sph"):
            sph_style = lammps_plugin.MOMENTUM
        styles.append(f"{rhosum} 1")
        styles.append(f"{sph_style} lucy" if sph_style == lammps_plugin.MOMENTUM else sph_style)
    # The no-slip drag reaches a quarter fluid spacing beyond the soft wall
    # (numerics.wall.friction_reach_over_spacing), with a flat weight (w = 1): the first fluid
    # layer sits at the soft wall's cutoff, where a DPD weight (1 - r/rc)^ws vanishes
    # (measured: a pipe with ws = 1 and the soft cutoff slid like a plug; docs/engine.md).
    rd = n.wall_friction_cutoff_m
    compiled = lammps_plugin.compiled("drag")
    # the stock style's temperature 0 and weight exponents 0 (flat weight, no noise), or the
    # plugin style that computes the same force without the noise it would scale by 0
    drag = (f"{lammps_plugin.DRAG} {rd:.6e}" if compiled
            else f"dpd/ext/tstat 0.0 0.0 {rd:.6e} {p.run.seed}")
    styles += [f"soft {rc:.6e}", drag]
    if n.core_range_m > 0:
        styles.append("harmonic/cut")
    out = [f"pair_style hybrid/overlay {' '.join(styles)}"]
    wall_types = (2, 3, 4)
    # the density's support: the summation kernel's, or the momentum's gradient (continuity)
    h_rho = n.h_m if continuity else n.h_density_m
    for a_, ta in enumerate(ftypes):
        for tb in ftypes[a_:] + wall_types:
            if tb in wall_types and fill is not None:   # the walls fill the kernel (wall_fill)
                out.append(f"pair_coeff {min(ta, tb)} {max(ta, tb)} {rhosum} "
                           f"{fill[0]:.6e} {fill[1]:.6e}")
                continue
            out.append(f"pair_coeff {min(ta, tb)} {max(ta, tb)} {rhosum} {h_rho:.6e}")
    for a_, ta in enumerate(ftypes):
        for b_ in range(a_, len(ftypes)):
            tb = ftypes[b_]
            if classes:
                visc = classes.pair_morris(a_, b_)
            else:
                visc = n.morris_viscosity_pa_s if n.viscosity == "morris" else n.monaghan_alpha
            out.append(f"pair_coeff {min(ta, tb)} {max(ta, tb)} {sph_style} {fluid.rho0_kg_m3} "
                       f"{n.c0_m_s} {visc:.6e} {n.h_m:.6e}")
    if fill is not None:
        # ... and push back with the fluid particle's own pressure term (a wall pair of
        # dcmdt/sph: no viscosity, the wall's mass times the fill's factor, rho0 and c0 kept)
        for ta in ftypes:
            for t in wall_types:
                out.append(f"pair_coeff {min(ta, t)} {max(ta, t)} {sph_style} "
                           f"{fluid.rho0_kg_m3} {n.c0_m_s} 0.0 {fill[0]:.6e} {fill[1]:.6e}")
    for a_, ta in enumerate(ftypes):
        # the no-slip drag scales with the viscous coupling it continues into the wall: the
        # Morris coefficient of the class (Monaghan: the fluid's viscosity, as in the paper)
        if n.viscosity == "morris":
            coeff = classes.morris_pa_s[a_] if classes else n.morris_viscosity_pa_s
            g = n.wall_friction_gamma_kg_s * coeff / fluid.viscosity_pa_s
        else:
            g = n.wall_friction_gamma_kg_s
        for t in wall_types:
            out.append(f"pair_coeff {min(ta, t)} {max(ta, t)} soft {n.wall_soft_A_J:.6e} {rc:.6e}")
            coeffs = (f"{lammps_plugin.DRAG} {g:.6e} {g:.6e}" if compiled
                      else f"dpd/ext/tstat {g:.6e} {g:.6e} 0.0 0.0")
            out.append(f"pair_coeff {min(ta, t)} {max(ta, t)} {coeffs} {rd:.6e}")
    if n.core_range_m > 0:     # anti-clumping core between fluid particles (config.py)
        for a_, ta in enumerate(ftypes):
            for tb in ftypes[a_:]:
                out.append(f"pair_coeff {min(ta, tb)} {max(ta, tb)} harmonic/cut "
                           f"{n.core_k_n_m:.6e} {n.core_range_m:.6e}")
    out.append("pair_coeff 2*4 2*4 none")
    return out


def adaptive_tone_on(p: SimulationParams) -> bool:
    return p.effects is not None and p.effects.adaptive_tone


def _id_ranges(ids: np.ndarray) -> str:
    """LAMMPS atom-ID ranges ("1:3 7 9:12") of sorted 1-based IDs."""
    out, lo = [], None
    for a, b in zip(ids, list(ids[1:]) + [None]):
        lo = a if lo is None else lo
        if b != a + 1:
            out.append(f"{lo}" if lo == a else f"{lo}:{a}")
            lo = None
    return " ".join(out)


def _tone_lines(p: SimulationParams, particles: geo.Particles, R: float, R_p: float) -> list[str]:
    """`adaptive_tone` set-up: the fixed rows as a group (they are rigid: moved by `set`), one
    region per segment (the content's top is taken per segment), the tone's uniform inward
    force on the tethered membrane, -K tone R r_hat, which moves the neutral lumen to R (1 - tone)
    as the segment drive moves it to R (1 - occ), and the controller's formulas (evaluated
    where `_tone_adaptation` refers to them). After each run the tone moves by TONE_GAIN x the
    gap between the lumen's top (R (1 - tone) - s/2 for the top fluid centre, the soft wall's
    force-free distance) and the content's top in the segment where it is lowest: contracting
    while there is a gap, relaxing where the content is pressed above it; at most
    TONE_STEP_OVER_SPACING spacings per run, tone in [0, TONE_MAX]."""
    g, K, s = p.geometry, p.membrane.drive_stiffness_n_m, p.numerics.fluid_spacing_m
    rows = np.flatnonzero(particles.membrane_mask & (particles.atom_type == geo.RIGID)) + 1
    L = [f"group tone_rows id {_id_ranges(rows)}"]
    for k in range(1, g.segments + 1):
        x = g.segment_centre_x_m(k)
        L.append(f"region tone_seg{k} block {x - g.segment_length_m / 2:.7g} "
                 f"{x + g.segment_length_m / 2:.7g} INF INF INF INF units box")
    # the lowest of the segments' tops (LAMMPS formulas have no two-argument min)
    L += [f"variable tone_top{k} equal bound(fluid,zmax,tone_seg{k})"
          for k in range(1, g.segments + 1)]
    for k in range(g.segments - 1, 0, -1):
        a, b = f"v_tone_top{k}", f"v_tone_low{k + 1}" if k + 1 < g.segments else f"v_tone_top{k + 1}"
        L.append(f"variable tone_low{k} equal ternary({a}<{b},{a},{b})")
    step_max = TONE_STEP_OVER_SPACING * s / R
    L += ["variable tone_top equal v_tone_low1",
          f"variable ftone atom -{K * R:.6g}*v_tone/v_rad",
          "variable fy_tone atom v_ftone*y", "variable fz_tone atom v_ftone*z",
          "fix tone mobile addforce 0.0 v_fy_tone v_fz_tone",
          f"variable tone_gap equal {R:.7g}*(1-v_tone)-{s / 2:.7g}-v_tone_top",
          f"variable tone_d equal {TONE_GAIN}*v_tone_gap/{R:.7g}",
          f"variable tone_d2 equal ternary(abs(v_tone_d)>{step_max:.6g},"
          f"{step_max:.6g}*(2*(v_tone_d>0)-1),v_tone_d)",
          "variable tone_n equal v_tone+v_tone_d2",
          # the rigid rows follow the lumen: scaled from the last tone's radius to the new one
          f"variable tone_f equal ({R_p:.7g}-v_tone*{R:.7g})/({R_p:.7g}-v_tone_old*{R:.7g})",
          "variable tone_y atom y*v_tone_f", "variable tone_z atom z*v_tone_f"]
    return L


def _tone_adaptation(steps: int) -> list[str]:
    """One settling chunk of `adaptive_tone`: the chunk's steps in TONE_ITERATIONS runs, each
    followed by the controller's update (`_tone_lines`) and the rows' move. Unrolled (no LAMMPS
    loop): the rheology driver feeds the input line by line."""
    n = TONE_ITERATIONS
    L = []
    for k in [steps // n + (1 if i < steps % n else 0) for i in range(n)]:
        L += [f"run {k} post no",
              "variable tone_old equal $(v_tone)",
              f"variable tone equal $(ternary(v_tone_n>{TONE_MAX},{TONE_MAX},"
              "ternary(v_tone_n<0,0,v_tone_n)))",
              "set group tone_rows y v_tone_y z v_tone_z"]
    return L


def input_script(p: SimulationParams, particles: geo.Particles, schedule: Schedule,
                 plan: Plan, start: str, first_chunk: int, ranks: int = 1,
                 tone: float = 0.0) -> str:
    """The LAMMPS input for `ranks` MPI ranks: set-up from `start` (data or restart file),
    then chunks from `first_chunk` on, each ending with a checkpoint. `tone`: the
    `adaptive_tone` contraction reached before `first_chunk` (recorded by the runner)."""
    g, n, m = p.geometry, p.numerics, p.membrane
    adaptive = adaptive_tone_on(p)
    R, R_p, rc = g.lumen_radius_m, particles.membrane_radius_m, n.wall_cutoff_m
    x_end = g.model_length_m
    L = []
    L += ["# generated by dcmdt: do not edit; regenerate from the config", "units si"]
    L += lammps_plugin.load_lines()     # before read_restart, which names the pair styles
    if start.endswith(".data"):   # a restart file carries dimension, boundary and atom style
        L += ["dimension 3", "boundary f f f", "atom_style hybrid sph bond"]
    L += ["atom_modify map array", "processors * 1 1"]
    L.append(f"read_data {start}" if start.endswith(".data") else f"read_restart {start}")
    # per-atom (inertial) masses; the per-type masses of the data file are SPH masses
    fluid_mass = p.numerics.fluid_particle_mass_kg(p.fluid.rho0_kg_m3)
    L += ["fix inertia all property/atom rmass ghost yes"]
    # Fixes with per-atom restart data (the tether's neutral positions) are defined right
    # after read_restart, before `balance` migrates atoms: defined later, with 2 ranks, the
    # neutral positions were lost and reset to the deflected ones (measured: sag doubled).
    L += ["group mobile type 2 3", f"fix tether mobile spring/self {m.drive_stiffness_n_m:.6g}"]
    classes = rheology.classes_for(p)
    fluid_types = classes.types if classes else (geo.FLUID,)
    if classes:   # the smoothed strain rate of each particle (dcmdt.rheology_driver)
        L += ["fix rheo_strain all property/atom d_Dxx d_Dyy d_Dzz d_Dxy d_Dxz d_Dyz"]
    if start.endswith(".data"):
        L += [f"set type 1 mass {fluid_mass:.6e}",
              f"set type 2*4 mass {m.particle_mass_kg:.6e}"]
    # the communication cutoff must cover the longest (stretched) bond: 2.5 ring spacings
    comm_cut = max(1.25 * n.h_m, 2.5 * g.ring_spacing_m)
    L += [f"comm_modify vel yes cutoff {comm_cut:.6e}", f"timestep {n.dt_s:.10g}",
          "bond_style harmonic",
          f"bond_coeff {geo.BOND_RING} {m.k_bond_n_m / 2:.6g} "
          f"{particles.bond_length_m[geo.BOND_RING]:.7g}",
          f"bond_coeff {geo.BOND_AXIAL} {m.k_bond_n_m / 2:.6g} "
          f"{particles.bond_length_m[geo.BOND_AXIAL]:.7g}",
          "special_bonds lj/coul 1.0 1.0 1.0"]
    L += pair_section(p, particles.fluid_level_z_m, p.geometry.weir_x_m,
                      rest_step=plan.settle_steps,
                      rest_file=f"checkpoints/{TRACTION_REST_FILE}",
                      fill=wall_fill(p, particles.membrane_radius_m,
                                     wall_sph_mass(particles, p)))
    L += [neighbor_line(n),
          "neigh_modify every 1 delay 0 check yes exclude type 2 2 exclude type 2 3 "
          "exclude type 2 4 exclude type 3 3 exclude type 3 4 exclude type 4 4",
          "group fluid type " + " ".join(str(t) for t in fluid_types), "group passive type 3",
          "group rigid type 4"]
    L += [f"group seg{k} molecule {k}" for k in range(1, g.segments + 1)]
    if ranks > 1:
        # MPI: split along the axis; the fluid fills only the compartment, so balance by cost
        # (fluid pairs dominate; rigid wall particles are nearly free). Not on one rank: there
        # `balance` moves coordinates by a rounding error (measured), so a resumed run, which
        # balances again at its restart step, would leave the uninterrupted one.
        L += ["balance 1.0 shift x 20 1.02 weight group 2 fluid 1.0 rigid 0.05",
              "fix rebalance all balance 2000 1.05 shift x 20 1.02 weight group 2 fluid 1.0 "
              "rigid 0.05"]
    L += ["variable t equal step*dt", "variable rad atom sqrt(y*y+z*z)+1.0e-12"]
    if adaptive:   # occlusion against the adapted neutral lumen R (1 - tone)
        L += [f"variable tone equal {tone!r}",
              f"variable inward atom ({R_p:.7g}-v_tone*{R:.7g}-v_rad)/({R:.7g}*(1-v_tone))"]
    else:
        L.append(f"variable inward atom ({R_p:.7g}-v_rad)/{R:.7g}")
    L.append("variable speed atom sqrt(vx*vx+vy*vy+vz*vz)")
    occ_lines, occ_refs = lammps_variables(schedule, plan.drive_every)
    L += occ_lines
    # Segment force controller (SPEC 1.3). Every membrane particle is tethered to its neutral
    # position by a stiff 3D spring K (the paper's tether, stiffened so the lumen carries the
    # fluid: SPEC 1.2). The segment's radial force -K occ(t) R r_hat moves the spring's
    # equilibrium to the target radius; the tether is the controller's proportional feedback.
    K, C = m.drive_stiffness_n_m, m.drive_damping_kg_s + m.damping_kg_s
    # one per-atom variable for all segments (atom-style variables cost per atom, per term):
    # the segment of a driven particle is its molecule ID
    target = "+".join(f"(mol=={k})*{occ_refs[k]}" for k in range(1, g.segments + 1))
    L += [f"variable occ_atom atom {target}",
          f"variable fdrive atom -{K * R:.6g}*v_occ_atom/v_rad" if not adaptive else
          f"variable fdrive atom -{K * R:.6g}*(1-v_tone)*v_occ_atom/v_rad",
          "variable fy_drive atom v_fdrive*y", "variable fz_drive atom v_fdrive*z",
          "group driven type 2",
          # the schedule changes over seconds: refresh the per-atom drive every ~10 ms
          # (evaluating the formula every step cost 40 % of the run)
          f"fix drive_state driven store/state {plan.drive_every} v_fy_drive v_fz_drive"]
    # the stored force added at every step: the plugin's fix makes addforce's additions to the
    # bit without the energy and virial addforce's atom-style variables ask of every pair
    # style at every step (a quick step x 0.88 on one rank, docs/engine.md 6)
    if lammps_plugin.compiled("drive"):
        L.append(f"fix drive driven {lammps_plugin.DRIVE} drive_state")
    else:
        L += ["variable fy_now atom f_drive_state[1]", "variable fz_now atom f_drive_state[2]",
              "fix drive driven addforce 0.0 v_fy_now v_fz_now"]
    L += [f"fix membrane_damping mobile viscous {C:.6g}",
          "fix integrate_fluid fluid sph", "fix integrate_membrane mobile nve",
          f"fix gravity fluid gravity {p.fluid.gravity_m_s2} vector "
          + " ".join(f"{c:.9g}" for c in p.fluid.gravity_direction)]
    if adaptive:
        L += _tone_lines(p, particles, R, R_p)
    # Health: density extremes, fastest particle, fluid outside lumen and tank, occlusions.
    leak_r_compartment = R_p + abs(p.motility.relaxation_occlusion) * R + rc
    L += ["compute rho fluid sph/rho/atom",
          "compute rhomin fluid reduce min c_rho", "compute rhomax fluid reduce max c_rho",
          "compute vmax fluid reduce max v_speed",
          f"variable leaked atom (x<{g.weir_x_m:.6g})*(v_rad>{leak_r_compartment:.6g})"
          f"+(x>={g.weir_x_m:.6g})*(v_rad>{R_p + rc:.6g})+(x<{-rc:.6g})+(x>{x_end + rc:.6g})",
          "compute leak fluid reduce sum v_leaked"]
    L += [f"compute occ{k} seg{k} reduce ave v_inward" for k in range(1, g.segments + 1)]
    occ_cols = " ".join(f"c_occ{k}" for k in range(1, g.segments + 1))
    L += [f"thermo_style custom step v_t atoms c_rhomin c_rhomax c_vmax c_leak {occ_cols} cpuremain",
          "thermo_modify lost warn norm no flush yes", f"thermo {plan.thermo_every}"]
    ends = plan.chunk_ends
    prev = 0 if first_chunk == 0 else ends[first_chunk - 1]
    if first_chunk == 0:
        L.append("run 0 post no")     # set-up: neighbour lists, initial thermo line
    for c in range(first_chunk, len(ends)):
        end = ends[c]
        settling = end <= plan.settle_steps
        if settling:
            stage = c  # settling chunks come first: damping 1, 0.1, 0.01 x settle_damping
            gamma = (n.settle_damping_per_s * 10.0 ** (-stage)
                     * n.fluid_particle_mass_kg(p.fluid.rho0_kg_m3))
            L.append(f"fix settle fluid viscous {gamma:.6e}")
        L += [f"dump fluid fluid custom/gz {plan.output_every} frames/fluid_c{c:04d}.lammpstrj.gz "
              "id x y z vx vy vz c_rho",
              f"dump_modify fluid delay {prev + 1} sort id",
              f"dump ovito all custom/gz {plan.ovito_every} ovito/all_c{c:04d}.lammpstrj.gz "
              "id type x y z vx vy vz c_rho",
              f"dump_modify ovito delay {prev + 1} sort id"]
        if adaptive and settling and c < SETTLE_STAGES - 1:
            L += _tone_adaptation(end - prev)
        else:
            L.append(f"run {end - prev} post no")
        L += ["undump fluid", "undump ovito"]
        if adaptive:
            L.append('print "DCMDT_TONE $(v_tone:%.17g)"')
        if settling:
            L.append("unfix settle")
        L += [f"write_restart checkpoints/ckpt_{end:09d}.restart",
              f'print "DCMDT_CHECKPOINT {c} {end} checkpoints/ckpt_{end:09d}.restart"']
        prev = end
    L.append('print "DCMDT_DONE"')
    return "\n".join(L) + "\n"
