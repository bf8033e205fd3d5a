"""SPH kernel shapes and their 3D Fourier transforms: why the engine's fluid clusters.

A kernel W acts, through the SPH pressure force at pressure p > 0, like the pair potential
2 m^2 p / rho^2 W(r). A bounded pair potential whose Fourier transform is negative somewhere has
a clustered ground state (a cluster crystal); a positive-definite one does not (Dehnen & Aly
2012, MNRAS 425, 1068, for SPH). Lucy's kernel, the SPH package's only one, is positive definite
in 1D but not in 3D; Wendland's C2 function is positive definite in 3D. docs/engine.md section 7.
"""
from __future__ import annotations

import numpy as np


def lucy(q: np.ndarray) -> np.ndarray:
    """Lucy's kernel shape (1 + 3q)(1 - q)^3 for q = r / support < 1 (unnormalised)."""
    q = np.asarray(q, dtype=float)
    return np.where(q < 1, (1 + 3 * q) * (1 - q) ** 3, 0.0)


def wendland_c2(q: np.ndarray) -> np.ndarray:
    """Wendland's C2 shape (1 - q)^4 (1 + 4q) (unnormalised)."""
    q = np.asarray(q, dtype=float)
    return np.where(q < 1, (1 + 4 * q) * (1 - q) ** 4, 0.0)


def quartic(q: np.ndarray) -> np.ndarray:
    """sph/rhosum's density kernel shape (1 - q^2)^4 (unnormalised); Lucy's scheme pairs it with
    Lucy's gradient in the momentum equation."""
    q = np.asarray(q, dtype=float)
    return np.where(q < 1, (1 - q * q) ** 4, 0.0)


# the density kernel of each `numerics.<set>.kernel` choice
DENSITY_SHAPE = {"lucy": quartic, "wendland": wendland_c2}


def normalisation_3d(shape, samples: int = 20001) -> float:
    """C such that C shape(r / H) / H^3 integrates to 1 over space."""
    q = np.linspace(0.0, 1.0, samples)
    return 1.0 / (4 * np.pi * np.trapezoid(shape(q) * q * q, q))


def lattice_density(kernel: str, support_over_spacing: float) -> float:
    """The summation density, over rho0, of a particle of mass rho0 s^3 on the simple cubic lattice
    of spacing s (the fluid's start, dcmdt.geometry) with the density kernel of `kernel` of
    support H = support_over_spacing s: sum over lattice points within H of C shape(r/H) (s/H)^3.
    Lucy's scheme: 1.0064 at 2.4 spacings; Wendland's: 1.0175."""
    shape = DENSITY_SHAPE[kernel]
    n = int(np.ceil(support_over_spacing))
    g = np.arange(-n, n + 1)
    r = np.sqrt((g[:, None, None] ** 2 + g[None, :, None] ** 2 + g[None, None, :] ** 2)
                .ravel()) / support_over_spacing
    return float(normalisation_3d(shape) * shape(r).sum() / support_over_spacing ** 3)


def wall_fill_scale(kernel: str, spacing: float, support: float, wall_support: float,
                    standoff: float, wall_radius: float, per_ring: int, ring_spacing: float,
                    wall_mass_over_fluid_mass: float, samples: int = 8) -> float:
    """The factor on a wall particle's SPH mass that makes the walls fill the fluid's density
    kernel at the fluid's first layer (docs/engine.md 7, "A wall that fills the kernel").

    The fluid's first layer lies `standoff` (the soft wall's cutoff) inside a cylinder of wall
    particles of radius `wall_radius` (`per_ring` per ring, rings `ring_spacing` apart), half a
    spacing inside the fluid's boundary. Of its summation kernel (support `support`) the part
    beyond the boundary holds no fluid: on the simple cubic lattice of `spacing`, the sites one
    or more spacings outward. The walls' sum at support `wall_support`, averaged over the
    particle's position relative to the wall lattice (`samples` x `samples` offsets), is set
    equal to it; the factor returned multiplies the wall particle's mass (given as a multiple
    of a fluid particle's) in that sum."""
    shape = DENSITY_SHAPE[kernel]
    c = normalisation_3d(shape)
    n = int(np.ceil(support / spacing))
    g = np.arange(-n, n + 1) * spacing
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    out = Z > 0.5 * spacing                      # the sites beyond the boundary (outward +z)
    r = np.sqrt(X ** 2 + Y ** 2 + Z ** 2)[out] / support
    missing = c * shape(r).sum() / support ** 3  # per unit fluid mass
    # the wall cylinder around a particle at radius wall_radius - standoff, at angle 0
    rp = wall_radius - standoff
    nr = int(np.ceil(wall_support / ring_spacing)) + 1
    th = 2 * np.pi * np.arange(per_ring) / per_ring
    total = 0.0
    for a in range(samples):
        for b in range(samples):
            xw = (np.arange(-nr, nr + 1)[:, None] + a / samples) * ring_spacing
            tw = th[None, :] + 2 * np.pi / per_ring * b / samples
            d2 = xw ** 2 + (wall_radius * np.cos(tw) - rp) ** 2 + (wall_radius * np.sin(tw)) ** 2
            q = np.sqrt(d2) / wall_support
            total += c * shape(q).sum() / wall_support ** 3
    walls = total / samples ** 2 * wall_mass_over_fluid_mass
    return float(missing / walls)


def fourier_3d(shape, kh: np.ndarray, samples: int = 4001) -> np.ndarray:
    """3D Fourier transform of the radial function shape(r / H) at wavenumbers kh = k H, over its
    value at k = 0 (so 1 at kh -> 0): 4 pi int r^2 W sin(kr)/(kr) dr / 4 pi int r^2 W dr."""
    q = np.linspace(0.0, 1.0, samples)
    w = shape(q) * q * q
    kh = np.atleast_1d(np.asarray(kh, dtype=float))
    sinc = np.sinc(np.outer(kh, q) / np.pi)          # sin(x)/x
    return np.trapezoid(w * sinc, q, axis=1) / np.trapezoid(w, q)


def cluster_prediction(support_over_spacing: float, kh_max: float = 40.0) -> dict:
    """Where Lucy's transform is most negative, kH*, and what it predicts for the fluid: a density
    modulation of wavelength 2 pi H / kH* and (wavelength / spacing)^3 particles per cluster."""
    kh = np.linspace(0.05, kh_max, 4000)
    f = fourier_3d(lucy, kh)
    i = int(np.argmin(f))
    wavelength = 2 * np.pi / kh[i] * support_over_spacing
    return {"kh_min": float(kh[i]), "transform_min": float(f[i]),
            "wavelength_over_spacing": float(wavelength),
            "particles_per_cluster": float(wavelength ** 3)}
