"""LAMMPS input of the channel (Alexiadis, appendix A5): 2D SPH fluid (summation density,
Tait, Morris viscosity), the three-layer membrane with the paper's non-linear bond
(`bond_style nonlinear`: E = eps (r - r0)^2 / (lambda^2 - (r - r0)^2), the paper's k_b and
r_max) and harmonic angles (`angle_style harmonic`: E = K (theta - theta0)^2, the paper's k_a),
the paper's fluid-membrane repulsion f(r) = K [(r*/r)^4 - (r*/r)^2] r / r^2 (`pair_style
lepton`, its energy K [(r*/r)^4 / 4 - (r*/r)^2 / 2 + 1/4], zero at the cutoff r*), the wave as
per-pocket forces from the table, gravity, and the overflow: fluid past the last fold is
deleted (`fix evaporate`) and counted.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .geometry import DRIVEN, PASSIVE, RIGID, ChannelGeometry, ChannelParticles
from .wave import ChannelWave

COMPRESSED = 0.05     # a particle counts as compressed beyond this (thermo `compressed`)


@dataclass(frozen=True)
class ChannelPhysics:
    """Fluid, membrane and numerics of one channel run (SI units; 2D: per metre of depth)."""
    nu_m2_s: float = 1.0e-4
    rho0_kg_m3: float = 1000.0
    c0_m_s: float = 5.0
    h_over_spacing: float = 2.4
    cfl: float = 0.25
    gravity_m_s2: float = 9.81
    # paper k_b = 1e-4 J; at 1 mm spacing its stiffness near r0, 2 k_b / r_max^2 = 62 N/m, lets the
    # lifted pockets stretch their bonds to 2.8 mm gaps and the fluid leaks through (measured:
    # 25 % of it in one wave); 3e-3 J holds it (no leak)
    bond_eps_j: float = 3.0e-3
    bond_rmax_over_r0: float = 1.8      # paper r_max / r0 = 4.5e-4 / 2.5e-4
    angle_k_j: float = 8.0e-5           # paper k_a
    # paper K = 1e-10 J: at its r* = 0.25 mm its peak force, 24 K / r*, is 1e-5 N per pair,
    # a tenth of a fluid particle's weight there; null = sized to hold the fluid column
    # (peak force = repulsion_safety x rho g (L + h) x membrane spacing, per metre of depth)
    repulsion_k_j: float | None = None
    repulsion_safety: float = 4.0
    wall_sph_mass_fraction: float = 0.35  # wall particles' share in the summation density
    repulsion_range_over_spacing: float = 1.5   # paper r* = spacing; 1.5 blocks the membrane gaps
    push_force_n: float = 5.0           # at a pocket's centre, state +-1 (4 N lifted 7.9 mm)
    membrane_damping_kg_s: float = 1.3  # the tether's critical damping, 2 sqrt(k m)
    # ours (as the 3D twin's tether, SPEC 1.2): each mobile membrane particle is held to its
    # relaxed position by a spring, so that the pockets keep their shape under the fluid;
    # with the paper's bonds alone a pocket sags by centimetres under its 1 N (per m depth) of fluid
    tether_n_m: float = 400.0
    settle_s: float = 0.3               # damped settling before the first wave
    settle_damping_per_s: float = 200.0
    tracer_nu_m2_s: float | None = None  # tracers with their own viscosity

    def repulsion_k(self, g: ChannelGeometry) -> float:
        if self.repulsion_k_j is not None:
            return self.repulsion_k_j
        column = g.level_m + 0.012                     # the level plus an uplift
        peak = self.repulsion_safety * self.rho0_kg_m3 * self.gravity_m_s2 * column \
            * g.membrane_spacing_m
        return peak * self.repulsion_range_over_spacing * g.fluid_spacing_m / 24.0

    def h_m(self, g: ChannelGeometry) -> float:
        return self.h_over_spacing * g.fluid_spacing_m

    def dt_s(self, g: ChannelGeometry) -> float:
        h = self.h_m(g)
        nus = [self.nu_m2_s] + ([self.tracer_nu_m2_s] if self.tracer_nu_m2_s else [])
        return min(self.cfl * h / self.c0_m_s, min(0.125 * h * h / nu for nu in nus))


@dataclass(frozen=True)
class ChannelClock:
    """The run's steps at the stable time step: the settling, the waves and the steps of an
    output interval, each rounded to whole steps. Frames are written every `output_every` steps
    and, besides, on the wave's start and on the end of every wave (`wave_ends`), where the
    analyses read the tracer counts: before 2026-12-17 only every 417 steps, and a wave was
    16,667 steps of 1.2e-4 s, so the last frame fell short of the last wave's end and the
    analyses used one wave fewer than had run. The extra frames leave the dynamics as they were
    (the dumps' schedule does not act on the integration)."""
    dt_s: float
    output_every: int              # steps per output interval
    settle: int                    # settling steps
    total: int                     # all steps
    wave_ends: tuple[int, ...]     # the settling's end and the end of every whole wave


def clock(g: ChannelGeometry, phys: "ChannelPhysics", wave: ChannelWave, waves: float,
          output_every_s: float) -> ChannelClock:
    dt = phys.dt_s(g)
    settle = int(round(phys.settle_s / dt))
    ends = tuple(settle + int(round(j * wave.period_s / dt)) for j in range(int(waves) + 1))
    return ChannelClock(dt, max(1, int(round(output_every_s / dt))), settle,
                        settle + int(round(waves * wave.period_s / dt)), ends)


def _frame_schedule(c: ChannelClock) -> str:
    """An equal-style expression of the next step to dump after `step`: the next multiple of
    the output interval, or the first wave end before it."""
    nxt = f"(floor(step/{c.output_every})+1)*{c.output_every}"
    expr = nxt
    for e in reversed(c.wave_ends):
        expr = f"ternary((step<{e})*({e}<{nxt}),{e},{expr})"
    return expr


def write_data(path: Path, g: ChannelGeometry, p: ChannelParticles, phys: ChannelPhysics) -> None:
    """atom_style hybrid sph angle: id type x y z rho esph cv molecule. Molecule = pocket + 1
    for membrane particles, 100 + tracer group for tracers (0 for the rest of the fluid)."""
    pos = p.position_m
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    b = g.pocket_length_m
    xlo, xhi = lo[0] - 0.01, (g.n_last + 0.5) * b + 0.03
    # fixed walls: a particle leaving the box is lost and stops the run (the bookkeeping), which
    # is how a leak through the membrane shows (it falls out of the bottom); splashes of the fast
    # waves rise some centimetres, so the top is 10 cm above the highest particle
    ylo, yhi = min(lo[1], -g.pocket_depth_m) - 0.04, hi[1] + 0.10
    mass = phys.rho0_kg_m3 * g.fluid_spacing_m ** 2
    types = 5 if phys.tracer_nu_m2_s else 4
    mol = np.where(p.pocket >= 0, p.pocket + 1, 0)
    mol = np.where(p.tracer > 0, 100 + p.tracer, mol)
    atype = p.atom_type.copy()
    if phys.tracer_nu_m2_s:
        atype[p.tracer > 0] = 5
    lines = ["dcmdt channel (SI units, 2D)", "", f"{len(pos)} atoms", f"{types} atom types",
             f"{len(p.bonds)} bonds", f"{len(p.bond_length_m)} bond types",
             f"{len(p.angles)} angles", f"{len(p.angle_rad)} angle types", "",
             f"{xlo:.6f} {xhi:.6f} xlo xhi", f"{ylo:.6f} {yhi:.6f} ylo yhi",
             "-0.0005 0.0005 zlo zhi", "", "Masses", ""]
    # per-type masses are SPH masses (the walls' share of the density summation); inertia is
    # the per-atom mass of the input script, the same for every particle (the paper's m)
    sph = {t: mass * (phys.wall_sph_mass_fraction if t in (DRIVEN, PASSIVE, RIGID) else 1.0)
           for t in range(1, types + 1)}
    lines += [f"{t} {sph[t]:.6e}" for t in range(1, types + 1)]
    lines += ["", "Atoms # hybrid", ""]
    lines += [f"{i + 1} {t} {x:.7f} {y:.7f} 0.0 {phys.rho0_kg_m3} 0.0 1.0 {m}"
              for i, (t, (x, y), m) in enumerate(zip(atype, pos, mol))]
    lines += ["", "Bonds", ""]
    lines += [f"{k + 1} {t} {i + 1} {j + 1}" for k, (t, i, j) in enumerate(p.bonds)]
    lines += ["", "Angles", ""]
    lines += [f"{k + 1} {t} {i + 1} {j + 1} {m + 1}" for k, (t, i, j, m) in enumerate(p.angles)]
    path.write_text("\n".join(lines) + "\n")


def _state_expression(column: np.ndarray, row: str = "v_row") -> str:
    """The pocket's force state as an equal-style expression of the sub-period row."""
    terms = [f"({int(v)})*({row}=={r})" for r, v in enumerate(column) if v != 0]
    return "+".join(terms) if terms else "0"


def input_script(g: ChannelGeometry, p: ChannelParticles, phys: ChannelPhysics,
                 wave: ChannelWave, c: ChannelClock, seed: int) -> str:
    fs = g.fluid_spacing_m
    h = phys.h_m(g)
    dt, out_every, settle = c.dt_s, c.output_every, c.settle
    rstar = phys.repulsion_range_over_spacing * fs
    K = phys.repulsion_k(g)
    table = wave.table()
    fluid_types = "1 5" if phys.tracer_nu_m2_s else "1"
    x_out = (g.n_last + 0.5) * g.pocket_length_m + fs
    L = ["# generated by dcmdt.channel: do not edit", "units si", "dimension 2",
         "boundary f f p", "atom_style hybrid sph angle", "atom_modify map array",
         "read_data system.data", "fix inertia all property/atom rmass ghost yes",
         f"set type 1*{5 if phys.tracer_nu_m2_s else 4} mass {phys.rho0_kg_m3 * fs ** 2:.6e}",
         f"comm_modify vel yes cutoff {1.25 * max(h, 3 * fs):.6e}", f"timestep {dt:.8g}",
         "bond_style nonlinear"]
    for t, r0 in enumerate(p.bond_length_m, start=1):
        L.append(f"bond_coeff {t} {phys.bond_eps_j:.6e} {r0:.7g} "
                 f"{phys.bond_rmax_over_r0 * g.membrane_spacing_m:.7g}")
    L.append("angle_style harmonic")
    for t, th in enumerate(p.angle_rad, start=1):
        L.append(f"angle_coeff {t} {phys.angle_k_j:.6e} {np.degrees(th):.4f}")
    L += ["special_bonds lj/coul 0.0 1.0 1.0",
          f"pair_style hybrid/overlay sph/rhosum 1 sph/taitwater/morris lepton {rstar:.6e}"]
    mu = phys.rho0_kg_m3 * phys.nu_m2_s
    walls = f"{DRIVEN}*{RIGID}"
    L += [f"pair_coeff 1 1 sph/rhosum {h:.6e}",
          f"pair_coeff 1 {walls} sph/rhosum {h:.6e}",
          f"pair_coeff 1 1 sph/taitwater/morris {phys.rho0_kg_m3} {phys.c0_m_s} {mu:.6e} {h:.6e}",
          f"pair_coeff 1 {walls} lepton \"{K:.6e}*((({rstar:.6e}/r)^4)/4"
          f"-(({rstar:.6e}/r)^2)/2+0.25)\"",
          f"pair_coeff {walls} {walls} none"]
    if phys.tracer_nu_m2_s:
        mu_t = phys.rho0_kg_m3 * phys.tracer_nu_m2_s
        mu_mix = 2 * mu * mu_t / (mu + mu_t)
        L += [f"pair_coeff 1 5 sph/rhosum {h:.6e}", f"pair_coeff 5 5 sph/rhosum {h:.6e}",
              f"pair_coeff {walls} 5 sph/rhosum {h:.6e}",
              f"pair_coeff 1 5 sph/taitwater/morris {phys.rho0_kg_m3} {phys.c0_m_s} "
              f"{mu_mix:.6e} {h:.6e}",
              f"pair_coeff 5 5 sph/taitwater/morris {phys.rho0_kg_m3} {phys.c0_m_s} "
              f"{mu_t:.6e} {h:.6e}",
              f"pair_coeff {walls} 5 lepton \"{K:.6e}*((({rstar:.6e}/r)^4)/4"
              f"-(({rstar:.6e}/r)^2)/2+0.25)\""]
    L += [f"neighbor {0.3 * h:.6e} bin", "neigh_modify every 1 delay 0 check yes",
          f"group fluid type {fluid_types}", f"group mobile type {DRIVEN} {PASSIVE}",
          "group tracer molecule 101 102", "group tracer0 molecule 101",
          "group tracer5 molecule 102",
          f"variable tw equal (step*dt>{phys.settle_s:.10g})*(step*dt-{phys.settle_s:.10g})",
          f"variable row equal (step*dt>{phys.settle_s:.10g})*(floor(v_tw/{wave.subperiod_s:.10g})-"
          f"{table.shape[0]}*floor(v_tw/{wave.subperiod_s * table.shape[0]:.10g}))"]
    L += [f"group pocket{k} molecule {k + 1}" for k in range(g.n_last + 1)]
    # the wave pushes each pocket's membrane with the weight cos^2(pi (x0 - x_k) / b) of the
    # particle's relaxed position: full at the pocket's centre, zero at its folds, so that
    # neighbours move together and no bond is torn
    L += ["fix x0 mobile store/state 0 x"]
    # the force state changes at sub-period boundaries; it is blended over each sub-period by a
    # smoothstep from the previous row's state, so that the wall moves at about h / t_w instead
    # of being kicked (measured: a step of the full force drove the 1 g membrane particles at
    # ~3 m/s, 0.6 c0, and tore the membrane within a millisecond)
    # the first sub-period of the first wave blends from rest (before it, during the settling,
    # no force acts), not from the table's last row: the new wave's last row still holds
    # pockets up and down, which pushed the settling membrane 1.5 cm down and leaked (measured)
    L += [f"variable rowp equal v_row-1+{table.shape[0]}*(v_row==0)",
          f"variable started equal v_tw>={wave.subperiod_s:.10g}",
          f"variable frac equal v_tw/{wave.subperiod_s:.10g}-floor(v_tw/{wave.subperiod_s:.10g})",
          "variable blend equal (step*dt>" f"{phys.settle_s:.10g})*v_frac*v_frac*(3-2*v_frac)"]
    for k in range(g.n_last + 1):
        cur, prev = _state_expression(table[:, k]), _state_expression(table[:, k], "v_rowp")
        prev = f"v_started*({prev})"
        L.append(f"variable state{k} equal ({prev})+(({cur})-({prev}))*v_blend")
    state = "+".join(f"(mol=={k + 1})*v_state{k}" for k in range(g.n_last + 1))
    b = g.pocket_length_m
    L += [f"variable pocket_state atom {state}",
          f"variable fy_wave atom {phys.push_force_n:.6e}*v_pocket_state*"
          f"cos(PI*(f_x0-(mol-1)*{b:.6g})/{b:.6g})^2",
          "fix wave mobile addforce 0.0 v_fy_wave 0.0"]
    L += [f"fix tether mobile spring/self {phys.tether_n_m:.6g}",
          f"fix gravity fluid gravity {phys.gravity_m_s2} vector 0 -1 0",
          "fix integrate_fluid fluid sph", "fix integrate_membrane mobile nve"]
    if phys.membrane_damping_kg_s > 0:
        L.append(f"fix membrane_damping mobile viscous {phys.membrane_damping_kg_s:.6g}")
    L += ["fix plane all enforce2d",
          f"region overflow block {x_out:.6f} INF INF INF INF INF",
          f"fix overflow fluid evaporate 20 100000 overflow {seed}",
          "compute rho fluid sph/rho/atom",
          "compute rhomin fluid reduce min c_rho", "compute rhomax fluid reduce max c_rho",
          f"variable compressed atom c_rho>{(1 + COMPRESSED) * phys.rho0_kg_m3:.6g}",
          "compute ncompressed fluid reduce sum v_compressed",
          "variable speed atom sqrt(vx*vx+vy*vy)", "compute vmax fluid reduce max v_speed",
          "variable nfluid equal count(fluid)", "variable ntracer0 equal count(tracer0)",
          "variable ntracer5 equal count(tracer5)",
          "variable t equal step*dt"]
    # uplift of each pocket: mean height of its central membrane particles (|x0 - x_k| < b/4)
    L += [f"variable centre{k} atom (mol=={k + 1})*(abs(f_x0-{k * b:.6g})<{b / 4:.6g})"
          for k in range(g.n_last + 1)]
    L += [f"group centre{k} variable centre{k}" for k in range(g.n_last + 1)]
    L += [f"compute lift{k} centre{k} reduce ave y" for k in range(g.n_last + 1)]
    lifts = " ".join(f"c_lift{k}" for k in range(g.n_last + 1))
    L += [f"thermo_style custom step v_t atoms v_nfluid f_overflow c_rhomin c_rhomax "
          "c_ncompressed c_vmax "
          f"v_ntracer0 v_ntracer5 {lifts}",
          "thermo_modify lost warn norm no flush yes", f"thermo {max(1, out_every // 5)}",
          f"variable next_frame equal \"{_frame_schedule(c)}\"",
          f"dump fluid fluid custom {out_every} frames/fluid.*.txt id mol x y vx vy",
          f"dump membrane mobile custom {out_every} frames/membrane.*.txt id mol x y",
          "dump_modify fluid every v_next_frame", "dump_modify membrane every v_next_frame",
          ]
    # damped settling (waves start after it: the row variable counts from the settled state)
    gamma = phys.settle_damping_per_s * phys.rho0_kg_m3 * fs ** 2
    L += [f"fix settle all viscous {gamma:.6e}", f"run {settle // 2}", "unfix settle",
          f"fix settle all viscous {0.1 * gamma:.6e}", f"run {settle - settle // 2}", "unfix settle",
          f"run {c.total - settle}", 'print "DCMDT_DONE"']
    return "\n".join(L) + "\n"
