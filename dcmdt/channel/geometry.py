"""The channel's particles (Alexiadis, section 2.2 and Figure 1b), in LAMMPS' 2D plane:
x along the channel from the centre of pocket 0, y up.

Pockets k = 0 ... N are dips of length b (centre x_k = k b) and depth `pocket_depth_m` below
the folds (y = 0) that separate them (a raised-cosine profile: `pocket_floor_y`); the fluid fills them to the level L above the
pocket bottom (y = L - depth). The membrane is three layers of mass-spring particles under the
pocket profile, one membrane spacing apart along its normal, anchored at the folds; pocket 0 is closed by a rigid wall at x = -b/2, and the
floor ends at the fold after pocket N, over which the fluid overflows and is deleted
(the virtual pocket N + 1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FLUID, DRIVEN, PASSIVE, RIGID = 1, 2, 3, 4   # atom types (the wave pushes DRIVEN; PASSIVE unused)


@dataclass(frozen=True)
class ChannelGeometry:
    n_last: int = 9                   # N: pockets 0 ... N
    pocket_length_m: float = 0.02     # b
    pocket_depth_m: float = 0.004     # ours: below the minimum level of the sweep (0.46 cm)
    level_m: float = 0.0081           # L above the pocket bottom
    fluid_spacing_m: float = 1.0e-3
    membrane_spacing_m: float = 1.0e-3
    layers: int = 3
    wall_height_m: float = 0.03       # the closed wall left of pocket 0, above the folds

    def pocket_floor_y(self, x: np.ndarray) -> np.ndarray:
        """Inner membrane surface under every pocket (the relaxed profile): a raised cosine
        between folds, y = -d (1 + cos(pi (x - x_k) / (b/2))) / 2 — the paper's "roughly
        elliptic" pockets with a smooth fold, so that the three layers, offset along the
        normal, never cross (a true half-ellipse meets its neighbour in a vertical cusp)."""
        b, d = self.pocket_length_m, self.pocket_depth_m
        k = np.clip(np.floor(np.asarray(x) / b + 0.5), 0, self.n_last)
        u = (np.asarray(x) - k * b) / (b / 2)
        return -0.5 * d * (1.0 + np.cos(np.pi * np.clip(u, -1.0, 1.0)))


@dataclass
class ChannelParticles:
    position_m: np.ndarray            # (n, 2)
    atom_type: np.ndarray
    pocket: np.ndarray                # pocket of a membrane particle (molecule ID - 1), -1 else
    tracer: np.ndarray                # 0: no, 1: tracer of pocket 0, 2: tracer of pocket 5
    bonds: np.ndarray                 # (nb, 3): type, i, j (0-based)
    bond_length_m: np.ndarray         # equilibrium length per bond type
    angles: np.ndarray                # (na, 4): type, i, j (vertex), k
    angle_rad: np.ndarray             # equilibrium angle per angle type

    @property
    def fluid_particles(self) -> int:
        return int((self.atom_type == FLUID).sum())


def _pocket_points(xc: float, half: float, depth: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points at equal arc length along the pocket profile, fold to fold, and the outward
    (downward) unit normals there."""
    x = np.linspace(xc - half, xc + half, 4001)
    y = -0.5 * depth * (1.0 + np.cos(np.pi * (x - xc) / half))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    n = max(2, int(round(s[-1] / spacing)))
    si = np.linspace(0.0, s[-1], n + 1)
    px, py = np.interp(si, s, x), np.interp(si, s, y)
    slope = -0.5 * depth * np.pi / half * -np.sin(np.pi * (px - xc) / half)
    normal = np.column_stack([slope, -np.ones_like(slope)]) / np.hypot(slope, 1.0)[:, None]
    return np.column_stack([px, py]), normal


def _quantise(values: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Types for values binned to `step`: (type per value, 1-based; value per type)."""
    keys = np.round(values / step).astype(int)
    uniq, inv = np.unique(keys, return_inverse=True)
    return inv + 1, uniq * step


def build(g: ChannelGeometry, tracer_pockets: tuple[int, ...] = (0,)) -> ChannelParticles:
    b, half, dm = g.pocket_length_m, g.pocket_length_m / 2, g.membrane_spacing_m
    pos, typ, pocket = [], [], []
    layer_index = {}                      # (pocket, layer, i) -> atom index
    points_in = {}                        # pocket -> points per layer
    for k in range(g.n_last + 1):
        inner, normal = _pocket_points(k * b, half, g.pocket_depth_m, dm)
        n = points_in[k] = inner.shape[0]
        for j in range(g.layers):
            pts = inner + j * dm * normal
            for i in range(n):
                at_fold = i == 0 or i == n - 1
                if at_fold and k > 0 and i == 0:       # shared fold: pocket k-1's last point
                    layer_index[(k, j, i)] = layer_index[(k - 1, j, points_in[k - 1] - 1)]
                    continue
                layer_index[(k, j, i)] = len(pos)
                pos.append(pts[i])
                typ.append(RIGID if at_fold else DRIVEN)
                pocket.append(k)
    # bonds along each layer and across layers; angles (along, vertex, across) and along-chain
    bonds, angles = [], []
    for k in range(g.n_last + 1):
        n = points_in[k]
        for j in range(g.layers):
            for i in range(n - 1):
                bonds.append((layer_index[(k, j, i)], layer_index[(k, j, i + 1)]))
        for j in range(g.layers - 1):
            for i in range(1, n - 1):
                bonds.append((layer_index[(k, j, i)], layer_index[(k, j + 1, i)]))
        for j in range(g.layers):
            for i in range(1, n - 1):
                v = layer_index[(k, j, i)]
                jn = j + 1 if j + 1 < g.layers else j - 1
                cross = layer_index[(k, jn, i)]
                for nb in (layer_index[(k, j, i - 1)], layer_index[(k, j, i + 1)]):
                    angles.append((nb, v, cross))
    pos = np.array(pos)
    # the closed wall left of pocket 0: `layers` columns of rigid particles
    wall = [(-half - j * dm, y) for j in range(g.layers)
            for y in np.arange(dm if j == 0 else 0.0, g.wall_height_m + 1e-12, dm)]
    # the overflow weir on the last fold: at rest the level stands at its brim, so only what
    # the wave lifts over it leaves the channel
    x_weir = (g.n_last + 0.5) * b
    weir_top = g.level_m - g.pocket_depth_m
    wall += [(x_weir, y) for y in np.arange(dm, weir_top + 1e-12, dm)]
    pos = np.vstack([pos, np.array(wall)])
    typ = np.array(typ + [RIGID] * len(wall))
    pocket = np.array(pocket + [-1] * len(wall))
    # fluid: a square lattice inside the pockets up to the level, clear of the membrane
    fs = g.fluid_spacing_m
    xs = np.arange(-half + fs, (g.n_last + 0.5) * b - 0.5 * fs, fs)
    top = g.level_m - g.pocket_depth_m
    fluid = []
    for x in xs:
        floor = float(g.pocket_floor_y(np.array([x]))[0])
        for y in np.arange(floor + fs, top, fs):
            fluid.append((x, y))
    fluid = np.array(fluid)
    # clear of every wall particle by one spacing (the wall's repulsion range)
    from scipy.spatial import cKDTree
    dist, _ = cKDTree(pos).query(fluid)
    fluid = fluid[dist >= 0.999 * fs]
    k_of = np.clip(np.floor(fluid[:, 0] / b + 0.5), 0, g.n_last).astype(int)
    tracer = np.zeros(len(pos) + len(fluid), dtype=int)
    for m, tk in enumerate(tracer_pockets, start=1):
        tracer[len(pos):][k_of == tk] = m
    pos = np.vstack([pos, fluid])
    typ = np.concatenate([typ, np.full(len(fluid), FLUID)])
    pocket = np.concatenate([pocket, np.full(len(fluid), -1)])
    bonds = np.array(bonds)
    lengths = np.hypot(*(pos[bonds[:, 0]] - pos[bonds[:, 1]]).T)
    btype, blen = _quantise(lengths, 0.005 * dm)
    angles = np.array(angles)
    a, v, c = pos[angles[:, 0]], pos[angles[:, 1]], pos[angles[:, 2]]
    e1, e2 = a - v, c - v
    theta = np.arccos(np.clip((e1 * e2).sum(1) / np.linalg.norm(e1, axis=1)
                              / np.linalg.norm(e2, axis=1), -1, 1))
    atype, aval = _quantise(theta, math.radians(0.5))
    return ChannelParticles(pos, typ, pocket, tracer,
                            np.column_stack([btype, bonds]), blen,
                            np.column_stack([atype, angles[:, 0], angles[:, 1], angles[:, 2]]),
                            aval)
