"""Verification flows with known answers, run with the engine's own pair settings.

`kolmogorov_viscosity`: a periodic box driven by f_x = F sin(k z) (Kolmogorov flow). Its steady
amplitude F / (nu k^2) gives the scheme's *effective* kinematic viscosity, whatever mixes into
it (Morris term, Monaghan's alpha, the dissipation of particle noise). A decaying wave was
tried first and rejected: its fitted rate is dominated by noise at low c0.
"""
from __future__ import annotations

import math
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from . import geometry as geo, lammps_env, lammps_input, lammps_plugin
from .config import SimulationParams
from .trajectory import read_dump


def kolmogorov_input(p: SimulationParams, cells: int = 12, amplitude_m_s: float = 0.01,
                     spin_up_decay_times: float = 3.0, average_decay_times: float = 6.0,
                     compression: float = 0.0) -> tuple[list[str], dict]:
    """The LAMMPS input of kolmogorov_viscosity's flow for `p`, with its Newtonian scheme (the
    rheology classes off), and the flow's figures (spacing, wavelength, wavenumber, viscosity,
    force, spin-up steps)."""
    import dataclasses
    p = dataclasses.replace(p, effects=None)
    s = p.numerics.fluid_spacing_m
    L = cells * s
    k = 2 * math.pi / L
    nu = p.fluid.kinematic_viscosity_m2_s
    force = amplitude_m_s * nu * k * k          # per unit mass
    t_visc = 1.0 / (nu * k * k)
    spin = int(math.ceil(spin_up_decay_times * t_visc / p.numerics.dt_s))
    avg = int(math.ceil(average_decay_times * t_visc / p.numerics.dt_s))
    every = max(1, avg // 200)
    mass = p.numerics.fluid_particle_mass_kg(p.fluid.rho0_kg_m3) * (1.0 + compression)
    lines = ["units si", "atom_style sph", "boundary p p p", f"lattice sc {s:.8g}",
             f"region box block 0 {cells} 0 {cells} 0 {cells}", "create_box 4 box",
             "create_atoms 1 box", f"mass * {mass:.8g}",
             f"set group all sph/rho {p.fluid.rho0_kg_m3}", "comm_modify vel yes"]
    lines += lammps_plugin.load_lines() + lammps_input.pair_section(p)
    lines += [lammps_input.neighbor_line(p.numerics),
              f"variable k equal {k:.10g}",
              f"variable fx atom mass*{force:.10g}*sin(v_k*z)",
              "fix drive all addforce v_fx 0.0 0.0",
              f"timestep {p.numerics.dt_s:.10g}", "fix integrate all sph",
              "variable proj atom 2.0*vx*sin(v_k*z)", "compute amp all reduce ave v_proj",
              "compute rho all sph/rho/atom", "compute rhoavg all reduce ave c_rho",
              "thermo_style custom step c_amp c_rhoavg", f"thermo {every}",
              f"run {spin}", f"run {avg}"]
    return lines, {"spacing_m": s, "L_m": L, "k": k, "nu": nu, "force": force,
                   "spin_steps": spin}


def kolmogorov_viscosity(p: SimulationParams, cells: int = 12, amplitude_m_s: float = 0.01,
                         spin_up_decay_times: float = 3.0, average_decay_times: float = 6.0,
                         compression: float = 0.0, workdir: Path | None = None,
                         ranks: int = 1) -> dict:
    """Effective viscosity of the fluid model of `p` from a steady Kolmogorov flow, on `ranks`
    MPI ranks (their split changes only the round-off).

    A periodic box driven by the body force f_x = F sin(k z) reaches u_x = F / (nu k^2) sin(k z)
    (Navier-Stokes, exact). We spin up for `spin_up_decay_times` viscous times 1 / (nu k^2),
    average the amplitude 2 <u_x sin(k z)> over `average_decay_times` more, and return
    nu_eff = F / (k^2 u_amplitude). F is chosen for an amplitude of ~1 cm/s, the DCM's flow.

    `compression` runs the same flow with the particle mass raised by that fraction (number
    density above rho0 / m), as the twin's fluid is compressed under its own weight: on the
    starting lattice the Tait pressure is B [(1 + compression)^7 - 1], B = c0^2 rho0 / 7.
    Measured: the particles then cluster until the summation density reads ~rho0 again (the
    steady pressure returns to ~0), and the effective viscosity rises (docs/engine.md 4, 7).
    The amplitude fluctuates by 12-18 % (particle noise): averaged over 2 decay times the
    estimate scattered by +-6 % between runs that differ only in round-off (HIVIS 89 vs
    94 mPa s); over 6 it is within 1 % of the longer average.
    """
    lines, flow = kolmogorov_input(p, cells, amplitude_m_s, spin_up_decay_times,
                                   average_decay_times, compression)
    L, k, nu, force, spin = (flow[n] for n in ("L_m", "k", "nu", "force", "spin_steps"))
    tait_b = p.numerics.c0_m_s ** 2 * p.fluid.rho0_kg_m3 / 7.0
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        (Path(tmp) / "in.shear").write_text("\n".join(lines) + "\n")
        out = subprocess.run(lammps_env.command("in.shear", "none", ranks), cwd=tmp,
                             capture_output=True, text=True, env=lammps_env.environment(),
                             timeout=3600)
    rows = []
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3:
            try:
                rows.append((int(parts[0]), float(parts[1]), float(parts[2])))
            except ValueError:
                pass
    step, amp, rho = np.array(rows).T if rows else (np.zeros(0), np.zeros(0), np.zeros(0))
    steady = step > spin
    if steady.sum() < 20:
        raise RuntimeError("Kolmogorov-flow run produced no steady data:\n" + out.stdout[-2000:])
    u_amp = float(amp[steady].mean())
    nu_eff = force / (k * k * u_amp)
    tait = lambda r: tait_b * ((r / p.fluid.rho0_kg_m3) ** 7 - 1.0)
    return {"fluid": p.fluid.name, "numerics": p.numerics.name, "flow": "Kolmogorov",
            "nu_target_m2_s": nu, "nu_effective_m2_s": nu_eff,
            "viscosity_target_pa_s": p.fluid.viscosity_pa_s,
            "viscosity_effective_pa_s": nu_eff * p.fluid.rho0_kg_m3,
            "relative_error": nu_eff / nu - 1.0, "wavelength_m": L,
            "amplitude_m_s": u_amp, "amplitude_expected_m_s": amplitude_m_s,
            "amplitude_std_m_s": float(amp[steady].std()),
            "compression": compression,
            "start_pressure_pa": tait(float(rho[0])),
            "steady_pressure_pa": tait(float(rho[steady].mean())),
            "simulated_s": float(step[-1] * p.numerics.dt_s)}


def power_law_pipe_ratio(n: float) -> float:
    """Mean over centreline velocity of a power-law fluid's steady pipe flow, (n+1)/(3n+1)."""
    return (n + 1.0) / (3.0 * n + 1.0)


def pipe_flow(p: SimulationParams, wall_shear_rate_s: float = 5.0, length_rings: int = 8,
              relax_times: float = 4.0, average_s: float = 1.0, ranks: int = 1,
              workdir: Path | None = None, gravity: bool = False) -> dict:
    """Steady body-force-driven flow in a straight pipe built like the twin's lumen: rings of
    `particles_per_ring` wall particles at R + (rc - s/2), ring spacing r0, periodic along x,
    the twin's fluid model (including shear-thinning classes when p.effects.rheology is on).

    The body force f is set from the power law (or the Newtonian viscosity) so that the wall
    shear rate is `wall_shear_rate_s` (tau_w = f R / 2). After `relax_times` slowest viscous
    decay times (R^2 / (5.78 nu) at the wall's viscosity) the profile u_x(r) is averaged over
    `average_s`. Returns the profile, the mean and centreline velocities and their ratio
    (Newtonian 1/2; power law (n+1)/(3n+1)), and the apparent viscosity vs shear rate
    eta(r) = tau(r) / |du/dr| with tau(r) = f r / 2 (an independent rheometer reading).

    `gravity`: the fluid also carries its weight across the pipe (g along -z), as the twin's
    does: it starts compressed by g R / c0^2, so that its Tait pressure runs from ~0 at the
    top to ~2 rho g R at the bottom (the twin's bottom pressure at fill 0.8 is 295 Pa at quick),
    and the hydrostatic subtraction, where the numerics ask for it, takes the top (z = R) as
    the level of zero pressure.
    """
    import dataclasses

    from . import rheology
    if gravity:      # across the pipe, whatever the twin's tilt: the subtraction's g is this one
        p = dataclasses.replace(p, fluid=dataclasses.replace(p.fluid,
                                                             gravity_direction=(0.0, 0.0, -1.0)))
    g, nm, fl = p.geometry, p.numerics, p.fluid
    R, r0, ppr, s = g.lumen_radius_m, g.ring_spacing_m, g.particles_per_ring, nm.fluid_spacing_m
    rc = nm.wall_cutoff_m
    Rp = R + max(rc - 0.5 * s, 0.0)
    Lx = length_rings * r0
    nx = max(1, round(Lx / s))
    sx = Lx / nx
    rheo = p.effects.rheology if p.effects is not None else None
    if rheo is not None and rheo.shear_thinning:
        eta_w = float(rheo.viscosity(wall_shear_rate_s))
    else:
        eta_w = fl.viscosity_pa_s
    tau_w = eta_w * wall_shear_rate_s
    f_vol = 2.0 * tau_w / R                      # body force per volume, N/m^3
    accel = f_vol / fl.rho0_kg_m3
    nu_w = eta_w / fl.rho0_kg_m3
    t_relax = R * R / (5.78 * nu_w)
    # fluid lattice inside R - 0.3 s; wall rings
    m = int(math.ceil(R / s))
    cs = (np.arange(-m, m + 1) + 0.5) * s
    yy, zz = np.meshgrid(cs, cs, indexing="ij")
    inside = np.hypot(yy, zz) <= R - 0.3 * s
    yz = np.column_stack([yy[inside], zz[inside]])
    fluid = np.column_stack([np.repeat((np.arange(nx) + 0.5) * sx, len(yz)),
                             np.tile(yz[:, 0], nx), np.tile(yz[:, 1], nx)])
    th = 2 * math.pi * np.arange(ppr) / ppr
    wall = np.array([(i * r0, Rp * math.cos(a), Rp * math.sin(a))
                     for i in range(length_rings) for a in th])
    # loaded by its weight, the summation fluid starts compressed by g R / c0^2 in its mass;
    # the continuity fluid at its hydrostatic density below the top (_start_density)
    rho_fluid = _start_density(p, fluid[:, 2], R if gravity else None)
    squeeze = 1.0 + (fl.gravity_m_s2 * R / nm.c0_m_s ** 2
                     if gravity and nm.density != "continuity" else 0.0)
    fluid_mass = fl.rho0_kg_m3 * s * s * sx * p.numerics.fluid_mass_factor * squeeze
    wall_mass = fl.rho0_kg_m3 * (2 * math.pi * Rp / ppr * r0) * rc   # = lammps_input.wall_sph_mass
    classes = rheology.classes_for(p)
    n_types = 4 + (classes.n - 1 if classes else 0)
    half = Rp + rc + 0.01
    data = ["pipe (SI units)", "", f"{len(fluid) + len(wall)} atoms", f"{n_types} atom types", "",
            f"0 {Lx:.8g} xlo xhi", f"{-half:.6f} {half:.6f} ylo yhi",
            f"{-half:.6f} {half:.6f} zlo zhi", "", "Masses", "", f"1 {fluid_mass:.8e}"]
    data += [f"{t} {wall_mass:.8e}" for t in (2, 3, 4)]
    data += [f"{t} {fluid_mass:.8e}" for t in (classes.types[1:] if classes else ())]
    data += ["", "Atoms # sph", ""]
    atoms = ([(1, q, r) for q, r in zip(fluid, rho_fluid)]
             + [(4, q, fl.rho0_kg_m3) for q in wall])
    data += [f"{i + 1} {t} {r:.8g} 0.0 1.0 {q[0]:.8f} {q[1]:.8f} {q[2]:.8f}"
             for i, (t, q, r) in enumerate(atoms)]
    steps_relax = int(math.ceil(relax_times * t_relax / nm.dt_s))
    out_every = max(1, int(round(0.05 / nm.dt_s)))
    steps_avg = int(math.ceil(average_s / nm.dt_s / out_every)) * out_every
    fluid_types = " ".join(str(t) for t in (classes.types if classes else (1,)))
    lines = ["units si", "atom_style sph", "boundary p f f", "atom_modify map array",
             "read_data pipe.data", "comm_modify vel yes"]
    if classes:
        lines.append("fix rheo_strain all property/atom d_Dxx d_Dyy d_Dzz d_Dxy d_Dxz d_Dyz")
    lines += lammps_plugin.load_lines() + lammps_input.pair_section(
        p, R if gravity else None, fill=lammps_input.wall_fill(p, Rp, wall_mass))
    lines += [lammps_input.neighbor_line(nm), "neigh_modify exclude type 4 4",
              f"group fluid type {fluid_types}", f"timestep {nm.dt_s:.10g}",
              "fix integrate fluid sph", "fix push fluid addforce v_fx 0.0 0.0",
              *([f"fix weight fluid gravity {fl.gravity_m_s2} vector "
                 + " ".join(f"{c:g}" for c in fl.gravity_direction)] if gravity else []),
              "thermo_style custom step", f"thermo {out_every * 20}"]
    lines.insert(lines.index("fix integrate fluid sph"), f"variable fx atom mass*{accel:.10g}")
    # start from the Poiseuille profile of the wall's viscosity: the transient that remains is
    # the (small) difference to the scheme's own steady profile, which decays within
    # `relax_times` slowest decay times
    u_c0 = f_vol * R * R / (4.0 * eta_w)
    lines.insert(lines.index("fix integrate fluid sph"),
                 f"variable u0 atom {u_c0:.8g}*(1.0-(y*y+z*z)/{R * R:.8g})")
    lines.insert(lines.index("fix integrate fluid sph"), "velocity fluid set v_u0 0.0 0.0")
    lines += [f"run {steps_relax}",
              f"dump prof fluid custom {out_every} profile.dump id type x y z vx",
              "dump_modify prof sort id", f"run {steps_avg}"]
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        (Path(tmp) / "pipe.data").write_text("\n".join(data) + "\n")
        (Path(tmp) / "in.pipe").write_text("\n".join(lines) + "\n")
        spec = None
        if classes:
            import json
            spec = "rheology.json"
            (Path(tmp) / spec).write_text(json.dumps(rheology.driver_spec(p, classes, nm.dt_s)))
        proc = subprocess.run(lammps_env.command("in.pipe", "none", ranks, spec), cwd=tmp,
                              capture_output=True, text=True, env=lammps_env.environment(),
                              timeout=3600)
        dump = Path(tmp) / "profile.dump"
        if proc.returncode != 0 or not dump.exists():
            raise RuntimeError("pipe-flow run failed:\n" + proc.stdout[-2000:] + proc.stderr[-2000:])
        r_all, u_all, t_all = [], [], []
        for _, cols, d in read_dump(dump):
            c = {k: i for i, k in enumerate(cols)}
            r_all.append(np.hypot(d[:, c["y"]], d[:, c["z"]]))
            u_all.append(d[:, c["vx"]])
            t_all.append(d[:, c["type"]].astype(int))
    r = np.concatenate(r_all)
    u = np.concatenate(u_all)
    # the viscosity the particles were given (their class), per radial bin
    eta_of_type = ({t: e for t, e in zip(classes.types, classes.eta_pa_s)} if classes
                   else {1: fl.viscosity_pa_s})
    eta_given = np.vectorize(eta_of_type.get)(np.concatenate(t_all))
    u_mean = float(u.mean())
    # centreline velocity: the profile u_max (1 - (r/R)^q), q = (n+1)/n, fitted on r < R/2
    n_ = rheo.n if (rheo is not None and rheo.model == "power_law") else 1.0
    q = (n_ + 1.0) / n_
    core = r < 0.5 * R
    A = np.column_stack([np.ones(core.sum()), r[core] ** q])
    coef, *_ = np.linalg.lstsq(A, u[core], rcond=None)
    u_max = float(coef[0])
    edges = np.linspace(0.0, R, 11)
    mid = 0.5 * (edges[1:] + edges[:-1])
    prof = np.array([u[(r >= a) & (r < b)].mean() if ((r >= a) & (r < b)).any() else np.nan
                     for a, b in zip(edges[:-1], edges[1:])])
    dudr = np.gradient(prof, mid)
    tau = f_vol * mid / 2.0
    with np.errstate(divide="ignore", invalid="ignore"):
        eta_app = tau / np.abs(dudr)
    eta_bins = [float(np.exp(np.log(eta_given[(r >= a) & (r < b)]).mean()))
                if ((r >= a) & (r < b)).any() else float("nan")
                for a, b in zip(edges[:-1], edges[1:])]
    return {"flow": "pipe", "fluid": fl.name,
            "rheology": rheo.model if rheo is not None else "newtonian",
            "n": n_, "wall_shear_rate_target_s": wall_shear_rate_s,
            "body_force_n_m3": f_vol, "relax_s": steps_relax * nm.dt_s, "average_s": average_s,
            "u_mean_m_s": u_mean, "u_centre_m_s": u_max, "ratio": u_mean / u_max,
            # Poiseuille's mean velocity f R^2 / (8 eta), solved for eta (the wall's slip in it)
            "viscosity_from_mean_pa_s": f_vol * R * R / (8.0 * u_mean) if u_mean > 0 else None,
            "ratio_expected": power_law_pipe_ratio(n_),
            "profile_r_m": mid.tolist(), "profile_u_m_s": prof.tolist(),
            "shear_rate_s": np.abs(dudr).tolist(), "apparent_viscosity_pa_s": eta_app.tolist(),
            "assigned_viscosity_pa_s": eta_bins}


def damped_cosine_fit(t: np.ndarray, y: np.ndarray, omega_guess: float) -> dict:
    """Least-squares fit of y = e^(-g t) (a cos(w t) + b sin(w t)) + c: the angular frequency w,
    the decay rate g (negative: growing) and the fraction of y's variance the fit explains.
    For each (w, g) on a grid (w from 0.1 to 4 x omega_guess, g from -5 to 50 1/s) a, b, c are
    linear; the best pair is refined on a finer grid around it."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)

    def best(ws, gs):
        out = (np.inf, 0.0, 0.0)
        for g in gs:
            env = np.exp(-g * t)
            for w in ws:
                A = np.column_stack([env * np.cos(w * t), env * np.sin(w * t), np.ones_like(t)])
                res = y - A @ np.linalg.lstsq(A, y, rcond=None)[0]
                r = float(res @ res)
                if r < out[0]:
                    out = (r, w, g)
        return out

    _, w, g = best(np.linspace(0.1, 4.0, 156) * omega_guess, np.linspace(-5.0, 50.0, 56))
    dw, dg = 0.025 * omega_guess, 1.0
    r, w, g = best(np.linspace(w - dw, w + dw, 21), np.linspace(g - dg, g + dg, 21))
    return {"omega_rad_s": float(w), "decay_per_s": float(g),
            "explained": float(1.0 - r / float(((y - y.mean()) ** 2).sum()))}


def _start_density(p: SimulationParams, z: np.ndarray, level_m: float | None) -> np.ndarray:
    """The fluid's starting density in a verification flow: rho0, or, for the continuity
    density (the fluid's own state, which no summation resets) loaded by its weight (a level
    given, gravity along -z), the Tait density of the hydrostatic pressure below the level."""
    fl, nm = p.fluid, p.numerics
    if nm.density != "continuity" or level_m is None:
        return np.full(len(z), fl.rho0_kg_m3)
    return geo.hydrostatic_density(z, level_m, fl.rho0_kg_m3, nm.c0_m_s, fl.gravity_m_s2)


def standing_wave(p: SimulationParams, wavelength_cells: int = 40, depth_cells: int = 14,
                  width_cells: int = 5, amplitude_m_s: float = 0.1, duration_s: float = 1.2,
                  ranks: int = 1, workdir: Path | None = None) -> dict:
    """A standing gravity wave on the twin's free surface: the fluid model of `p` (its pair
    section, the hydrostatic subtraction included where the numerics ask for it, its fixed
    level at the initial free surface, the lattice's top plus half a spacing, as the twin's)
    in a box periodic in x (one wavelength, `wavelength_cells` spacings) and y, `depth_cells`
    spacings deep on a floor of wall particles at the fluid's spacing built by the twin's
    rules (soft wall and no-slip drag, the hydrodynamic boundary at z = 0, each with the SPH
    mass of the layer it excludes), its weight along -z.

    The fluid settles (three damped stages of 0.3 s and 0.3 s free, as the twin does), is given
    the velocity of the linear wave's first mode, u = U (sin kx cosh kz, -cos kx sinh kz) /
    cosh kH, and runs free. The surface mode <z cos kx> over the fluid oscillates at
    omega = sqrt(g k tanh kH) (linear theory; the viscous shift (nu k^2 / omega)^2 is 1e-5
    here) and decays at about 2 nu k^2 from the bulk plus the floor's boundary layer, which at
    kH > 2 is small; `damped_cosine_fit` reads omega and the decay from the run."""
    nm, fl = p.numerics, p.fluid
    s, rc, dt, grav = nm.fluid_spacing_m, nm.wall_cutoff_m, nm.dt_s, fl.gravity_m_s2
    if nm.wall_fill_reach_over_spacing > 0:
        raise ValueError(
            f"numerics.{nm.name}.wall_fill_reach_over_spacing = "
            f"{nm.wall_fill_reach_over_spacing:g}: the standing wave's flat floor has no fill "
            "factor (lammps_input.wall_fill is the lumen's cylinder of rings); allowed here: 0")
    L, Ly, H = wavelength_cells * s, width_cells * s, depth_cells * s
    k = 2 * math.pi / L
    omega_th = math.sqrt(grav * k * math.tanh(k * H))
    ix, iy, iz = np.meshgrid(np.arange(wavelength_cells), np.arange(width_cells),
                             np.arange(depth_cells), indexing="ij")
    fluid = (np.column_stack([ix.ravel(), iy.ravel(), iz.ravel()]) + 0.5) * s
    wx, wy = np.meshgrid(np.arange(wavelength_cells), np.arange(width_cells), indexing="ij")
    z_wall = -(rc - 0.5 * s)               # the soft wall keeps fluid centres ~rc above it
    wall = np.column_stack([(wx.ravel() + 0.5) * s, (wy.ravel() + 0.5) * s,
                            np.full(wx.size, z_wall)])
    # the summation fluid starts compressed by its mean hydrostatic load, g (H / 2) / c0^2, in
    # its mass; the continuity fluid at its hydrostatic density (_start_density)
    rho_fluid = _start_density(p, fluid[:, 2], H)
    fluid_mass = p.numerics.fluid_particle_mass_kg(fl.rho0_kg_m3) * (
        1.0 if nm.density == "continuity" else 1.0 + 0.5 * grav * H / nm.c0_m_s ** 2)
    wall_mass = fl.rho0_kg_m3 * s * s * rc        # as lammps_input.wall_sph_mass: area x rc
    data = ["standing wave (SI units)", "", f"{len(fluid) + len(wall)} atoms", "4 atom types", "",
            f"0 {L:.8g} xlo xhi", f"0 {Ly:.8g} ylo yhi",
            f"{z_wall - rc:.8g} {H + 0.04:.8g} zlo zhi", "", "Masses", "",
            f"1 {fluid_mass:.8e}"] + [f"{t} {wall_mass:.8e}" for t in (2, 3, 4)]
    data += ["", "Atoms # sph", ""]
    atoms = ([(1, q, r) for q, r in zip(fluid, rho_fluid)]
             + [(4, q, fl.rho0_kg_m3) for q in wall])
    data += [f"{i + 1} {t} {r:.8g} 0.0 1.0 {q[0]:.8f} {q[1]:.8f} {q[2]:.8f}"
             for i, (t, q, r) in enumerate(atoms)]
    stage = int(round(0.3 / dt))
    every = max(1, int(round(0.005 / dt)))
    cosh_kH = math.cosh(k * H)
    lines = ["units si", "atom_style sph", "boundary p p f", "atom_modify map array",
             "read_data wave.data", "comm_modify vel yes"]
    # the traction's rest state frozen at the end of the settling, before the wave is started
    lines += lammps_plugin.load_lines() + lammps_input.pair_section(p, H, rest_step=4 * stage)
    lines += [lammps_input.neighbor_line(nm), "neigh_modify exclude type 4 4",
              "group fluid type 1", f"timestep {dt:.10g}", "fix integrate fluid sph",
              f"fix weight fluid gravity {grav} vector 0 0 -1"]
    for damping in (200.0, 20.0, 2.0):   # per second, as the twin's settling stages
        lines += [f"fix settle fluid viscous {damping * fluid_mass:.6e}", f"run {stage}",
                  "unfix settle"]
    lines += [f"run {stage}", f"variable k equal {k:.10g}",
              f"variable ux atom {amplitude_m_s}*sin(v_k*x)*(exp(v_k*z)+exp(-v_k*z))"
              f"/{2 * cosh_kH:.10g}",
              f"variable uz atom -{amplitude_m_s}*cos(v_k*x)*(exp(v_k*z)-exp(-v_k*z))"
              f"/{2 * cosh_kH:.10g}",
              "velocity fluid set v_ux v_uz NULL", "variable zc atom z*cos(v_k*x)",
              "compute zc fluid reduce ave v_zc", "compute rho fluid sph/rho/atom",
              "compute rhomax fluid reduce max c_rho", "compute zmean fluid reduce ave z",
              "thermo_style custom step c_zc c_rhomax c_zmean", "thermo_modify format float %.10e",
              f"thermo {every}", "reset_timestep 0", f"run {int(round(duration_s / dt))}"]
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        (Path(tmp) / "wave.data").write_text("\n".join(data) + "\n")
        (Path(tmp) / "in.wave").write_text("\n".join(lines) + "\n")
        proc = subprocess.run(lammps_env.command("in.wave", "none", ranks), cwd=tmp,
                              capture_output=True, text=True, env=lammps_env.environment(),
                              timeout=3600)
    rows, free = [], False
    for line in proc.stdout.splitlines():
        parts = line.split()
        if parts[:1] == ["Step"]:
            free = "c_zc" in parts
        elif free and len(parts) == 4:
            try:
                rows.append([float(v) for v in parts])
            except ValueError:
                pass
    if proc.returncode != 0 or len(rows) < 20:
        raise RuntimeError("standing-wave run failed:\n" + proc.stdout[-2000:] + proc.stderr[-2000:])
    a = np.array(rows)
    t, mode = a[:, 0] * dt, a[:, 1]
    fit = damped_cosine_fit(t, mode, omega_th)
    return {"flow": "standing wave", "fluid": fl.name, "c0_m_s": nm.c0_m_s, "dt_s": dt,
            "spacing_m": s, "hydrostatic_subtraction": nm.hydrostatic_subtraction,
            "wavelength_m": L, "depth_m": H, "kH": k * H,
            "surface_amplitude_m": amplitude_m_s / omega_th * math.tanh(k * H),
            "omega_theory_rad_s": omega_th, **fit, "omega_ratio": fit["omega_rad_s"] / omega_th,
            "decay_viscous_per_s": 2.0 * fl.kinematic_viscosity_m2_s * k * k,
            "mode_largest_m": float(mode[np.argmax(np.abs(mode))]),
            "density_max_deviation": float(a[:, 2].max() / fl.rho0_kg_m3 - 1.0),
            # the settled column's mean height (a lattice column's: depth_cells / 2)
            "settled_mean_height_over_spacing": float(a[0, 3] / s),
            "simulated_s": float(t[-1]), "time_s": t.tolist(), "mode_m": mode.tolist()}


# Morris coefficients at 2 mm spacing and a kernel support of 2.4 spacings (the default until
# 2026-12-22, where the pipe was verified), measured once by `dcmdt.calibration` (Kolmogorov
# flow): LOVIS 14.8 -> 26.0 mPa s, HIVIS 50.2 -> 80.6 mPa s. Pinned like the profiles' tables:
# the calibration at 2 mm scatters (a second one gave HIVIS 65.9 -> 88.2), docs/extensions.md.
PIPE_MORRIS_2MM = {"LOVIS": 0.01483, "HIVIS": 0.05019}
PIPE_EFFECTIVE_2MM = {"LOVIS": 0.02597, "HIVIS": 0.08062}
PIPE_MORRIS_SUPPORT = 2.4


def pipe_params(fluid: str, spacing_m: float = 0.002, overrides: dict | None = None):
    """Parameters of the pipe verification at a fluid spacing finer than the twin's: the wall
    built by the twin's rules (rings spaced like the fluid, rc = 1.5 ring spacings, particles
    per ring keeping the wall spacing); the Morris coefficient pinned at 2 mm and a support of
    2.4 spacings (PIPE_MORRIS_2MM), calibrated (Kolmogorov flow, cached) at any other spacing
    or support."""
    from .calibration import calibrate
    from .config import load_config, merge_overrides, resolve
    R = 0.020
    rc = 1.5 * spacing_m
    ppr = int(round(2 * math.pi * (R + rc - 0.5 * spacing_m) / spacing_m))
    base = {"run": {"fluid": fluid},
            "resolution": {"fluid_spacing_m": spacing_m},
            "geometry": {"ring_spacing_m": spacing_m, "particles_per_ring": ppr,
                         "fixed_row_indices": [0]},
            # no drive in a pipe: the CFL-largest dt, as when the pipe was verified (with the
            # drive-aligned dt, 0.8 % shorter, LOVIS power law gave 0.546, not 0.522: open)
            "numerics": {"drive_aligned_time_step": False, "consistent": {
                "morris_viscosity_pa_s": None, "morris_effective_pa_s": None}}}
    cfg = load_config("quick", merge_overrides(base, overrides or {}))
    if (math.isclose(spacing_m, 0.002)
            and math.isclose(cfg["numerics"]["consistent"]["h_over_spacing"], PIPE_MORRIS_SUPPORT)):
        pinned = {"morris_viscosity_pa_s": PIPE_MORRIS_2MM, "morris_effective_pa_s": PIPE_EFFECTIVE_2MM}
        cfg = load_config("quick", merge_overrides(
            merge_overrides(base, {"numerics": {"consistent": pinned}}), overrides or {}))
    return calibrate(resolve(cfg))


def checkpoint_input(run_dir: Path) -> str:
    """A twin run's generated input up to its first `run`, started from its last checkpoint:
    the set-up of a diagnostic evaluation on that configuration (benchmarks/engine.py,
    tests/test_plugin.py)."""
    ckpt = sorted((run_dir / "checkpoints").glob("ckpt_*.restart"))[-1]
    setup = (run_dir / "in.lmp").read_text().split("\nrun ", 1)[0]
    if "read_data system.data" not in setup:
        raise ValueError(f"{run_dir / 'in.lmp'}: no 'read_data system.data' to start from "
                         "the checkpoint instead")
    return setup.replace("read_data system.data", f"read_restart {ckpt}")


def one_force_evaluation(setup: str, workdir: Path, name: str, ranks: int) -> np.ndarray:
    """id, type, rho (fluid; 0 elsewhere), force of every atom after one force evaluation of
    the input `setup` (as `name`.lmp in `workdir`) on `ranks`, sorted by atom id."""
    dump = workdir / f"{name}.txt"
    (workdir / f"{name}.lmp").write_text(
        setup + f"\nrun 0\nwrite_dump all custom {dump.name} id type c_rho fx fy fz "
        "modify sort id format float %.17g\n")
    proc = subprocess.run(lammps_env.command(f"{name}.lmp", f"{name}.log", ranks), cwd=workdir,
                          env=lammps_env.environment(), capture_output=True, text=True)
    if proc.returncode or not dump.exists():
        raise RuntimeError(f"the force evaluation {name} failed: {proc.stdout[-2000:]}")
    return np.loadtxt(dump, skiprows=9)
