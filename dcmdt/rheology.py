"""Shear-thinning rheology in the baseline's own SPH scheme: viscosity classes.

LAMMPS' SPH pair styles carry one viscosity per pair of atom types. A generalised-Newtonian
fluid is represented by `n` viscosity classes (atom types), log-spaced over the viscosities the
flow can visit; every `update_every` steps each fluid particle's shear rate is estimated from
its neighbours (a kernel-corrected SPH velocity gradient, the same Lucy kernel as the pair
style), smoothed in time, mapped to eta(gd) and the particle moved to the nearest class. A
pair of classes interacts with the harmonic mean of their Morris coefficients. With the
rheology off none of this exists and the input is the baseline's.

The Morris coefficient of a class is its viscosity times the fluid's calibrated coefficient
over the fluid's Newtonian viscosity (`dcmdt.calibration`), so a single class is exactly the
baseline and the shape of eta(gd) is kept. The update runs inside the LAMMPS process through its Python module
(`dcmdt.rheology_driver`), on every MPI rank for its own atoms.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .effects import RheologyParams

FIRST_EXTRA_TYPE = 5     # types 1-4 are fluid, driven, passive, rigid; classes 1.. are 5, 6, ...


@dataclass(frozen=True)
class ViscosityClasses:
    eta_pa_s: tuple[float, ...]       # effective viscosity each class stands for
    morris_pa_s: tuple[float, ...]    # Morris coefficient that gives it
    update_every: int                 # steps between re-classifications
    smoothing_s: float                # time constant of the shear-rate smoothing

    @property
    def n(self) -> int:
        return len(self.eta_pa_s)

    @property
    def types(self) -> tuple[int, ...]:
        """LAMMPS atom type of each class: class 0 is the fluid's type 1."""
        return (1,) + tuple(range(FIRST_EXTRA_TYPE, FIRST_EXTRA_TYPE + self.n - 1))

    def pair_morris(self, a: int, b: int) -> float:
        ma, mb = self.morris_pa_s[a], self.morris_pa_s[b]
        return 2 * ma * mb / (ma + mb)

    def classify(self, eta: np.ndarray) -> np.ndarray:
        """Nearest class in log(eta)."""
        grid = np.log(np.asarray(self.eta_pa_s))
        idx = np.searchsorted(0.5 * (grid[1:] + grid[:-1]), np.log(np.maximum(eta, 1e-30)))
        return idx


def make_classes(rheo: RheologyParams, n_classes: int, shear_rate_range_s: tuple[float, float],
                 coefficient_per_viscosity: float, update_every: int,
                 smoothing_s: float) -> ViscosityClasses:
    """Classes log-spaced over eta(gd) for gd in `shear_rate_range_s`; the Morris coefficient of
    a class is its viscosity x `coefficient_per_viscosity` (the fluid's calibrated coefficient
    over its Newtonian viscosity), so that the classes inherit the baseline's calibration and
    the shape eta(gd) (the power-law exponent) is kept exactly."""
    lo_gd, hi_gd = shear_rate_range_s
    etas = rheo.viscosity(np.array([hi_gd, lo_gd]))
    e_lo, e_hi = float(min(etas)), float(max(etas))
    if e_hi / e_lo < 1.0 + 1e-9:
        grid = np.array([e_lo])
    else:
        grid = np.exp(np.linspace(math.log(e_lo), math.log(e_hi), n_classes))
    morris = grid * coefficient_per_viscosity
    return ViscosityClasses(tuple(float(x) for x in grid), tuple(float(x) for x in morris),
                            update_every, smoothing_s)


def classes_for(p) -> ViscosityClasses | None:
    """The viscosity classes of a run (None: Newtonian, the baseline's single fluid type)."""
    eff = p.effects
    if eff is None or not eff.rheology.shear_thinning:
        return None
    n = p.numerics
    if n.viscosity != "morris":
        raise ValueError("effects.rheology needs numerics with Morris viscosity (the "
                         "'consistent' set); the paper's Monaghan viscosity has no physical "
                         "coefficient to vary")
    r = eff.rheology
    every = max(1, int(round(r.update_every_s / n.dt_s)))
    return make_classes(r, r.classes, r.shear_rate_range_s,
                        n.morris_viscosity_pa_s / p.fluid.viscosity_pa_s,
                        update_every=every, smoothing_s=r.smoothing_s)


def driver_spec(p, classes: ViscosityClasses, dt_s: float) -> dict:
    """What `dcmdt.rheology_driver` reads (written as rheology.json beside the input)."""
    import dataclasses
    return {"rheology": dataclasses.asdict(p.effects.rheology),
            "classes": dataclasses.asdict(classes), "h_m": p.numerics.h_m, "dt_s": dt_s}


def lucy_gradient_factor(r: np.ndarray, h: float) -> np.ndarray:
    """dW/dr / r of the 3D Lucy kernel with support h (LAMMPS SPH)."""
    q = r / h
    return np.where(q < 1.0, 105.0 / (16.0 * math.pi * h ** 4) * (-12.0 * q * (1.0 - q) ** 2)
                    / np.maximum(r, 1e-30), 0.0)


def velocity_gradient(x: np.ndarray, v: np.ndarray, volume: np.ndarray, n_local: int,
                      h: float) -> np.ndarray:
    """Velocity gradient G_ab = dv_a/dx_b (n_local, 3, 3) of the first `n_local` particles from
    all (local + ghost) neighbours within h: G = A L^-1 with A = sum V_j (v_j - v_i) (x) grad W_ij
    and the kernel-correction matrix L = sum V_j (x_j - x_i) (x) grad W_ij (exact for linear
    fields, also at free surfaces and walls where the kernel is truncated)."""
    if n_local == 0:
        return np.zeros((0, 3, 3))
    tree = cKDTree(x)
    pairs = tree.query_ball_point(x[:n_local], h)
    counts = np.fromiter((len(p) for p in pairs), dtype=int, count=n_local)
    i = np.repeat(np.arange(n_local), counts)
    j = np.fromiter((k for p in pairs for k in p), dtype=int, count=int(counts.sum()))
    keep = i != j
    i, j = i[keep], j[keep]
    dx = x[j] - x[i]                                          # x_j - x_i
    r = np.linalg.norm(dx, axis=1)
    grad = (-dx) * lucy_gradient_factor(r, h)[:, None]       # grad_i W_ij
    wv = volume[j][:, None, None]
    A = np.zeros((n_local, 3, 3))
    L = np.zeros((n_local, 3, 3))
    np.add.at(A, i, wv * (v[j] - v[i])[:, :, None] * grad[:, None, :])
    np.add.at(L, i, wv * dx[:, :, None] * grad[:, None, :])
    # nearly singular corrections (isolated particles): blend towards the identity
    weak = np.abs(np.linalg.det(L)) < 0.05
    L[weak] = L[weak] + np.eye(3) * 0.5
    # G L = A  <=>  L^T G^T = A^T
    Gt = np.linalg.solve(np.transpose(L, (0, 2, 1)), np.transpose(A, (0, 2, 1)))
    return np.transpose(Gt, (0, 2, 1))


def shear_rate_of(G: np.ndarray) -> np.ndarray:
    """sqrt(2 D:D), D the symmetric part of G (simple shear du/dz = s gives s)."""
    D = 0.5 * (G + np.transpose(G, (0, 2, 1)))
    return np.sqrt(2.0 * np.einsum("nij,nij->n", D, D))
