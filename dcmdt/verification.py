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

from . import lammps_env, lammps_input
from .config import SimulationParams


def kolmogorov_viscosity(p: SimulationParams, cells: int = 12, amplitude_m_s: float = 0.01,
                         spin_up_decay_times: float = 3.0, average_decay_times: float = 2.0,
                         workdir: Path | None = None) -> dict:
    """Effective viscosity of the fluid model of `p` from a steady Kolmogorov flow.

    A periodic box driven by the body force f_x = F sin(k z) reaches u_x = F / (nu k^2) sin(k z)
    (Navier-Stokes, exact). We spin up for `spin_up_decay_times` viscous times 1 / (nu k^2),
    average the amplitude 2 <u_x sin(k z)> over `average_decay_times` more, and return
    nu_eff = F / (k^2 u_amplitude). F is chosen for an amplitude of ~1 cm/s, the DCM's flow.
    """
    s = p.numerics.fluid_spacing_m
    L = cells * s
    k = 2 * math.pi / L
    nu = p.fluid.kinematic_viscosity_m2_s
    force = amplitude_m_s * nu * k * k          # per unit mass
    t_visc = 1.0 / (nu * k * k)
    spin = int(math.ceil(spin_up_decay_times * t_visc / p.numerics.dt_s))
    avg = int(math.ceil(average_decay_times * t_visc / p.numerics.dt_s))
    every = max(1, avg // 200)
    mass = p.fluid.rho0_kg_m3 * s ** 3
    lines = ["units si", "atom_style sph", "boundary p p p", f"lattice sc {s:.8g}",
             f"region box block 0 {cells} 0 {cells} 0 {cells}", "create_box 4 box",
             "create_atoms 1 box", f"mass * {mass:.8g}",
             f"set group all sph/rho {p.fluid.rho0_kg_m3}", "comm_modify vel yes"]
    lines += lammps_input.pair_section(p)
    lines += [f"neighbor {0.25 * p.numerics.h_m:.6e} bin",
              f"variable k equal {k:.10g}",
              f"variable fx atom mass*{force:.10g}*sin(v_k*z)",
              "fix drive all addforce v_fx 0.0 0.0",
              f"timestep {p.numerics.dt_s:.10g}", "fix integrate all sph",
              "variable proj atom 2.0*vx*sin(v_k*z)", "compute amp all reduce ave v_proj",
              "thermo_style custom step c_amp", f"thermo {every}",
              f"run {spin}", f"run {avg}"]
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        (Path(tmp) / "in.shear").write_text("\n".join(lines) + "\n")
        out = subprocess.run(lammps_env.command("in.shear", "none", 1), cwd=tmp,
                             capture_output=True, text=True, env=lammps_env.environment(),
                             timeout=3600)
    rows = []
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) == 2:
            try:
                rows.append((int(parts[0]), float(parts[1])))
            except ValueError:
                pass
    step, amp = np.array(rows).T if rows else (np.zeros(0), np.zeros(0))
    steady = step > spin
    if steady.sum() < 20:
        raise RuntimeError("Kolmogorov-flow run produced no steady data:\n" + out.stdout[-2000:])
    u_amp = float(amp[steady].mean())
    nu_eff = force / (k * k * u_amp)
    return {"fluid": p.fluid.name, "numerics": p.numerics.name, "flow": "Kolmogorov",
            "nu_target_m2_s": nu, "nu_effective_m2_s": nu_eff,
            "viscosity_target_pa_s": p.fluid.viscosity_pa_s,
            "viscosity_effective_pa_s": nu_eff * p.fluid.rho0_kg_m3,
            "relative_error": nu_eff / nu - 1.0, "wavelength_m": L,
            "amplitude_m_s": u_amp, "amplitude_expected_m_s": amplitude_m_s,
            "amplitude_std_m_s": float(amp[steady].std()),
            "simulated_s": float(step[-1] * p.numerics.dt_s)}
