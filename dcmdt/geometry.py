"""Geometry of the DCM twin (SPEC 1.1): membrane rings, fixed rows, flexure weir, drain tank, fluid.

Coordinates: x along the axis from the caecum cap (x = 0) to the far end of the drain tank;
gravity along -z; the axis at y = z = 0.

Wall particles sit one *exclusion length* outside the physical wall. The soft wall keeps a
fluid particle's centre about one cutoff rc away from the wall particles, and a fluid particle
stands for a cube of side s around its centre, so the fluid's hydrodynamic boundary lies
rc - s/2 inside the wall particles. Placing the wall particles at R + (rc - s/2) puts that
boundary at the lumen radius R (docs/engine.md, "Wall placement").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import GeometryParams, NumericsParams

FLUID, DRIVEN, PASSIVE, RIGID = 1, 2, 3, 4
TYPE_NAMES = {FLUID: "fluid", DRIVEN: "driven membrane", PASSIVE: "passive membrane",
              RIGID: "rigid wall"}
BOND_RING, BOND_AXIAL = 1, 2


@dataclass(frozen=True)
class Particles:
    position_m: np.ndarray        # (N, 3)
    atom_type: np.ndarray         # (N,) FLUID, DRIVEN, PASSIVE, RIGID
    segment: np.ndarray           # (N,) 1..segments for driven membrane particles, else 0
    bonds: np.ndarray             # (M, 3): bond type, atom index i, atom index j (0-based)
    bond_length_m: dict[int, float]
    wall_offset_m: float          # wall particles stand this far outside the physical wall
    membrane_radius_m: float      # ring radius of the wall particles
    fluid_level_z_m: float        # initial free-surface height of the fluid
    fluid_spacing_m: float
    membrane_mask: np.ndarray     # (N,) particles of the compartment's membrane lattice

    def count(self, *types: int) -> int:
        return int(np.isin(self.atom_type, types).sum())

    @property
    def membrane_particles(self) -> int:
        """Particles of the DCM compartment's membrane (driven, passive and its fixed rows)."""
        return int(self.membrane_mask.sum())

    @property
    def fluid_particles(self) -> int:
        return self.count(FLUID)

    @property
    def fluid_volume_ml(self) -> float:
        return self.fluid_particles * self.fluid_spacing_m ** 3 * 1e6

    def summary(self, geometry: GeometryParams) -> dict:
        # Once settled, the fluid spans the compartment between caecum cap and weir: its
        # cross-section fraction is volume / (pi R^2 L).
        length = geometry.weir_x_m - 2 * self.wall_offset_m
        area_fraction = self.fluid_volume_ml * 1e-6 / (math.pi * geometry.lumen_radius_m ** 2 * length)
        return {
            "membrane_particles": self.membrane_particles,
            "fluid_particles": self.fluid_particles,
            "fluid_volume_ml": round(self.fluid_volume_ml, 2),
            "fill_cross_section_fraction": round(area_fraction, 4),
            "settled_level_z_m": round(_level_for_area_fraction(geometry.lumen_radius_m, area_fraction), 5),
            "driven_particles": self.count(DRIVEN),
            "passive_particles": self.count(PASSIVE),
            "rigid_particles": self.count(RIGID),
            "total_particles": int(self.atom_type.size),
            "bonds": int(self.bonds.shape[0]),
            "wall_offset_m": round(self.wall_offset_m, 6),
            "membrane_radius_m": round(self.membrane_radius_m, 6),
            "fluid_spacing_m": self.fluid_spacing_m,
        }


def _fluid_area_fraction(R: float, z_level: float) -> float:
    """Fraction of the circle of radius R below the height z_level."""
    z = min(max(z_level, -R), R)
    half_angle = math.acos(-z / R)
    area = R * R * (half_angle - math.sin(half_angle) * math.cos(half_angle))
    return area / (math.pi * R * R)


def _level_for_area_fraction(R: float, fraction: float) -> float:
    lo, hi = -R, R
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _fluid_area_fraction(R, mid) < fraction else (lo, mid)
    return 0.5 * (lo + hi)


def hydrostatic_pressures(R: float, fill_fraction: float, rho: float, g: float) -> dict:
    """Hydrostatic pressure of a lumen of radius R filled to `fill_fraction` of its cross-section
    (the settled level of the continuum): at the bottom, rho g (level + R), and averaged over the
    wetted cross-section, rho g (level - centroid height)."""
    level = _level_for_area_fraction(R, fill_fraction)
    z = np.linspace(-R, level, 2001)
    width = 2.0 * np.sqrt(np.clip(R * R - z * z, 0.0, None))
    depth_mean = float(np.sum(width * (level - z)) / np.sum(width))
    return {"level_m": level, "bottom_pa": rho * g * (level + R), "mean_pa": rho * g * depth_mean}


def _disk(radius: float, spacing: float, x: float, z_max: float = math.inf) -> np.ndarray:
    """Square grid of points in the disk r <= radius of the plane at x, below z_max."""
    n = int(math.floor(radius / spacing))
    coords = np.arange(-n, n + 1) * spacing
    yy, zz = np.meshgrid(coords, coords, indexing="ij")
    keep = (yy ** 2 + zz ** 2 <= radius ** 2 + 1e-12) & (zz <= z_max + 1e-12)
    pts = np.column_stack([np.full(keep.sum(), x), yy[keep], zz[keep]])
    return pts


def _fluid_lattice(R: float, spacing: float, x0: float, x1: float) -> np.ndarray:
    """Simple-cubic lattice points inside the lumen, x0..x1."""
    nx = int(math.floor((x1 - x0) / spacing)) + 1
    xs = x0 + np.arange(nx) * spacing
    n = int(math.ceil(R / spacing))
    cs = (np.arange(-n, n + 1) + 0.5) * spacing
    yy, zz = np.meshgrid(cs, cs, indexing="ij")
    # 0.3 s (not 0.5 s) from the wall: at coarse spacing the cubes inside R - s/2 cannot hold
    # the paper's 80 % volume; the settling phase relaxes the small initial wall overlap.
    inside = np.sqrt(yy ** 2 + zz ** 2) <= R - 0.3 * spacing + 1e-12
    yz = np.column_stack([yy[inside], zz[inside]])
    return np.column_stack([np.repeat(xs, yz.shape[0]), np.tile(yz[:, 0], nx),
                            np.tile(yz[:, 1], nx)])


def build(geometry: GeometryParams, numerics: NumericsParams, fluid_volume_ml: float,
          jitter_over_spacing: float = 0.0, seed: int = 0,
          gravity_direction: tuple[float, float, float] = (0.0, 0.0, -1.0)) -> Particles:
    """All particles and bonds of the twin for a fluid volume. The fluid fills the lattice from
    the bottom up along -gravity (a tilted twin is filled level, as the DCM would be);
    `jitter_over_spacing` shifts each fluid particle by a seeded uniform draw in
    +-jitter*spacing per axis (perturbed starts for ensembles); the counts do not depend on it."""
    g = geometry
    R, r0, ppr = g.lumen_radius_m, g.ring_spacing_m, g.particles_per_ring
    s = numerics.fluid_spacing_m
    offset = max(numerics.wall_cutoff_m - 0.5 * s, 0.0)
    Rp = R + offset
    theta = math.radians(g.fixed_row_angle_deg) + 2 * math.pi * np.arange(ppr) / ppr
    C = g.compartment_rings

    pos, typ, seg = [], [], []
    ring_index = np.full((g.rings_total, ppr), -1, dtype=int)
    period = g.rings_per_segment + 1
    for i in range(g.rings_total):
        x = (i + 1) * r0
        for j in range(ppr):
            ring_index[i, j] = len(pos)
            pos.append((x, Rp * math.cos(theta[j]), Rp * math.sin(theta[j])))
            if i >= C or j in g.fixed_row_indices:
                typ.append(RIGID)
                seg.append(0)
            elif i % period < g.rings_per_segment:
                typ.append(DRIVEN)
                seg.append(i // period + 1)
            else:
                typ.append(PASSIVE)
                seg.append(0)
    membrane_mask = np.zeros(len(pos), dtype=bool)
    membrane_mask[ring_index[:C].ravel()] = True

    rigid_parts = [
        _disk(Rp, g.rigid_wall_spacing_m, 0.0),                                  # caecum cap
        _disk(Rp, g.rigid_wall_spacing_m, g.weir_x_m,
              z_max=g.flexure_weir_top_over_R * R + offset),                     # flexure weir
        _disk(Rp, g.rigid_wall_spacing_m, g.model_length_m),                     # tank end cap
    ]
    for part in rigid_parts:
        for p in part:
            pos.append(tuple(p))
            typ.append(RIGID)
            seg.append(0)
    membrane_mask = np.concatenate([membrane_mask, np.zeros(len(pos) - membrane_mask.size, bool)])

    bonds = []
    for i in range(C):
        for j in range(ppr):
            bonds.append((BOND_RING, ring_index[i, j], ring_index[i, (j + 1) % ppr]))
            bonds.append((BOND_AXIAL, ring_index[i, j], ring_index[i + 1, j]))
    bond_length = {BOND_RING: 2 * Rp * math.sin(math.pi / ppr), BOND_AXIAL: r0}

    # Fluid: the compartment between cap and weir, inside the lumen, up to the level that holds
    # the requested volume (bisection on the lattice count, which grows with the level).
    x0 = offset + 0.5 * s
    x1 = g.weir_x_m - offset - 0.5 * s
    lattice = _fluid_lattice(R, s, x0, x1)
    target = fluid_volume_ml * 1e-6 / s ** 3
    z_sorted = np.sort(lattice[:, 2])
    n_target = int(round(target))
    if n_target > z_sorted.size:
        raise ValueError(f"fluid volume {fluid_volume_ml:.1f} mL does not fit in the compartment "
                         f"({z_sorted.size * s ** 3 * 1e6:.1f} mL at most)")
    # lattice layers are discrete in z: fill whole layers below, then part of the top layer
    height = fluid_height(lattice, gravity_direction)
    order = np.lexsort((lattice[:, 0], np.abs(lattice[:, 1]), height))
    fluid = lattice[order[:n_target]]
    level = float(height[order[:n_target]].max() + 0.5 * s) if n_target else -R
    if jitter_over_spacing > 0:
        rng = np.random.default_rng(seed)
        fluid = fluid + rng.uniform(-jitter_over_spacing, jitter_over_spacing, fluid.shape) * s

    pos_all = np.vstack([np.asarray(pos, dtype=float), fluid])
    typ_all = np.concatenate([np.asarray(typ, dtype=int), np.full(len(fluid), FLUID)])
    seg_all = np.concatenate([np.asarray(seg, dtype=int), np.zeros(len(fluid), dtype=int)])
    membrane_mask = np.concatenate([membrane_mask, np.zeros(len(fluid), dtype=bool)])
    return Particles(pos_all, typ_all, seg_all, np.asarray(bonds, dtype=int), bond_length,
                     offset, Rp, level, s, membrane_mask)


def fluid_height(position: np.ndarray, gravity_direction: tuple[float, float, float]
                 ) -> np.ndarray:
    """Height against gravity, -g_hat . r (= z when the twin lies horizontal)."""
    gx, gy, gz = gravity_direction
    if (gx, gy, gz) == (0.0, 0.0, -1.0):
        return position[:, 2].copy()
    return -(gx * position[:, 0] + gy * position[:, 1] + gz * position[:, 2])


def lattice_capacity(g: GeometryParams, spacing: float, cutoff_over_ring_spacing: float,
                     radius_m: float | None = None) -> int:
    """Fluid lattice sites of the compartment (the most particles `build` can place)."""
    offset = max(cutoff_over_ring_spacing * g.ring_spacing_m - 0.5 * spacing, 0.0)
    x0, x1 = offset + 0.5 * spacing, g.weir_x_m - offset - 0.5 * spacing
    return _fluid_lattice(radius_m or g.lumen_radius_m, spacing, x0, x1).shape[0]


def adaptive_lumen_radius(g: GeometryParams, spacing: float, fluid_volume_ml: float,
                          cutoff_over_ring_spacing: float) -> GeometryParams:
    """`adaptive_tone`'s starting lumen: the smallest radius (0.1 mm steps) whose fluid lattice
    holds the content. The settled SPH fluid compacts and leaves a gap in it; the tone
    controller of the settling phase (dcmdt.lammps_input) then contracts the lumen onto the
    content (docs/extensions.md). The weir keeps its absolute height (capped just below this
    lumen's top)."""
    import dataclasses
    target = int(round(fluid_volume_ml * 1e-6 / spacing ** 3))
    offset = max(cutoff_over_ring_spacing * g.ring_spacing_m - 0.5 * spacing, 0.0)
    R = math.sqrt(fluid_volume_ml * 1e-6 / (math.pi * (g.weir_x_m - 2 * offset)))
    while lattice_capacity(g, spacing, cutoff_over_ring_spacing, R) < target:
        R += 1e-4
        if R >= g.lumen_radius_m:
            return g
    weir = min(g.flexure_weir_top_over_R * g.lumen_radius_m / R, 0.999)
    return dataclasses.replace(g, lumen_radius_m=round(R, 6), flexure_weir_top_over_R=weir)


def hydrostatic_density(height: np.ndarray, level: float, rho0: float, c0: float,
                        g: float) -> np.ndarray:
    """Tait density that balances the hydrostatic pressure rho0 g (level - height) (SPEC 1.5)."""
    pressure = rho0 * g * np.clip(level - height, 0.0, None)
    return rho0 * (1.0 + 7.0 * pressure / (rho0 * c0 * c0)) ** (1.0 / 7.0)
