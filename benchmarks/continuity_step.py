"""Why the continuity density of fix sph grows acoustic modes, and the update that does not
(docs/engine.md 2, finding 1; dcmdt/plugin/pair_dcmdt_rhosum.cpp, `continuity`).

One acoustic mode of wavenumber k, linearised: density perturbation r, velocity u,
dr/dt = -w u, du/dt = w r - nu u (w = c0 k in units where the two couple symmetrically; nu
the viscous damping rate nu k^2 of the velocity), stepped as each scheme steps it:

- `fix_sph_kicks`: LAMMPS' fix sph. r += dt/2 dr (the last force's rate); vest = u + dt a;
  u += dt/2 a; drift; force with r(n+1/2) and vest: a = w r - nu vest, dr = -w vest;
  u += dt/2 a; r += dt/2 dr.
- `drift`: the same velocity Verlet, the density updated with the drift's velocity before the
  force, r(n+1) = r(n) - dt w u(n+1/2) (the plugin's continuity update).

Prints the energy's growth rate (1/s per unit w) for each w dt and damping: fix sph's kicks
grow at about w^2 dt / 4 less the damping, so a mode is held only where nu > w^2 dt / 2,
i.e. c0^2 dt below a few times the kinematic viscosity (measured in the box: c0^2 dt <~ 12 nu);
the drift update is neutral without damping and damped with it at every w dt < 2.

    python benchmarks/continuity_step.py
"""
from __future__ import annotations

import json
import math


def growth_rate(scheme: str, w_dt: float, nu_over_w: float, periods: float = 50.0) -> float:
    """The energy's growth rate, in units of w, of one mode stepped `periods` periods."""
    dt, w, nu = w_dt, 1.0, nu_over_w
    r, u = 1.0, 0.0
    a, dr = w * r, 0.0
    steps = int(math.ceil(periods * 2 * math.pi / dt))
    for _ in range(steps):
        if scheme == "fix_sph_kicks":
            r += 0.5 * dt * dr
            vest = u + dt * a
            u += 0.5 * dt * a
            a, dr = w * r - nu * vest, -w * vest
            u += 0.5 * dt * a
            r += 0.5 * dt * dr
        else:
            vest = u + dt * a
            u += 0.5 * dt * a
            r += -w * dt * u
            a = w * r - nu * vest
            u += 0.5 * dt * a
    return math.log(r * r + u * u) / (2 * steps * dt)


def main() -> None:
    rows = []
    for w_dt in (0.05, 0.1, 0.2, 0.4, 0.8):
        for nu in (0.0, 0.01, 0.05):
            rows.append({"omega_dt": w_dt, "damping_over_omega": nu,
                         **{s: round(growth_rate(s, w_dt, nu), 5)
                            for s in ("fix_sph_kicks", "drift")},
                         "omega2_dt_over_4_less_damping_over_2": round(w_dt / 4 - nu / 2, 5)})
    print(json.dumps({"benchmark": "continuity_step", "growth_rate_per_omega": rows}, indent=1))


if __name__ == "__main__":
    main()
