"""The synthetic PC-MRI scanner (SPEC 2): particles -> what the DCM's protocol records.

Forward model, per slice (perpendicular to x at a segment centre):
1. Partial-volume weighting over the voxel (1.1 x 1.1 mm in-plane) and the slab of the slice
   (ideal rectangular slice profile, 8 mm): a particle's weight in a voxel is the part of its
   volume there (its kernel's share, or the overlap of its cube).
2. Phase averaging. The voxel's complex signal is sum w exp(i pi v / VENC) over the fluid it
   holds; its magnitude over the voxel volume is the fluid fraction. For the twin's particles
   the footprint is their SPH kernel (Lucy, support h, integrated over the slab) and v is the
   SPH interpolant at the voxel (the twin's continuous field, smooth on the scale h); for
   sample particles of an analytic field (`analytic_frames`) the footprint is a cube and v is
   each particle's own velocity.
3. Temporal averaging. Each dynamic integrates the complex signal over its 2 s window
   (trapezoidal rule over the twin's frames; frames on a window edge count half in each).
4. Background phase (optional): a constant offset and in-plane gradients, in cm/s.
5. Noise: Gaussian, per voxel and dynamic, with the protocol's mean and standard deviation at
   rest, added to the phase (in velocity units), seeded per slice.
6. VENC wrap: the velocity is VENC / pi x arg(signal), so |v| > VENC wraps as on the scanner.
7. ROI: voxels whose fluid fraction (magnitude) is at least `roi_threshold`; velocities
   outside it are NaN in the written data set.

`averaging="linear"` replaces 2 and 6 by the weighted mean velocity (no wrap): a check that
isolates the phase average's small non-linearity. Image axes: column j -> y = (j - c) dx,
row i -> z = (c - i) dx (row 0 at the top), c = (matrix - 1) / 2, the tube axis at the centre.
"""
from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Iterable, Iterator

import numpy as np

from .jsonio import write_json


@dataclass(frozen=True)
class Protocol:
    """The DCM's PC-MRI protocol (SPEC 2); every value can be overridden."""
    segments: tuple[int, ...] = (2, 6, 10)
    slice_thickness_m: float = 0.008
    voxel_m: float = 0.0011
    matrix: int = 101
    dynamic_s: float = 2.0
    dynamics: int = 30
    first_dynamic_start_s: float = 0.0          # since the wave started
    venc_cm_s: float = 3.0
    noise_mean_cm_s: float = 4.32e-4
    noise_std_cm_s: float = 6.40e-3
    noise: bool = True
    background_offset_cm_s: float = 0.0
    background_gradient_cm_s_per_m: tuple[float, float] = (0.0, 0.0)   # d/dy, d/dz
    roi_threshold: float = 0.5
    averaging: str = "phase"                    # phase | linear
    seed: int = 20220113

    def __post_init__(self):
        problems = []
        if self.averaging not in ("phase", "linear"):
            problems.append(f"averaging has value {self.averaging!r}; allowed: phase, linear")
        for name in ("slice_thickness_m", "voxel_m", "dynamic_s", "venc_cm_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                problems.append(f"{name} has value {v!r}; allowed: a number > 0")
        if not (isinstance(self.matrix, int) and self.matrix >= 3):
            problems.append(f"matrix has value {self.matrix!r}; allowed: an integer >= 3")
        if not (isinstance(self.dynamics, int) and self.dynamics >= 1):
            problems.append(f"dynamics has value {self.dynamics!r}; allowed: an integer >= 1")
        if not (0.0 < self.roi_threshold <= 1.0):
            problems.append(f"roi_threshold has value {self.roi_threshold!r}; allowed: (0, 1]")
        if self.noise_std_cm_s < 0:
            problems.append(f"noise_std_cm_s has value {self.noise_std_cm_s!r}; allowed: >= 0")
        if problems:
            raise ValueError("protocol: " + "; ".join(problems))

    @property
    def centre_index(self) -> float:
        return (self.matrix - 1) / 2.0

    def voxel_y_m(self) -> np.ndarray:
        return (np.arange(self.matrix) - self.centre_index) * self.voxel_m

    def voxel_z_m(self) -> np.ndarray:
        return (self.centre_index - np.arange(self.matrix)) * self.voxel_m

    def window(self, k: int) -> tuple[float, float]:
        t0 = self.first_dynamic_start_s + k * self.dynamic_s
        return t0, t0 + self.dynamic_s

    def dynamic_times_s(self, n: int | None = None) -> list[float]:
        """Window centres (the time a dynamic is plotted at)."""
        return [round(sum(self.window(k)) / 2, 9) for k in range(self.dynamics if n is None else n)]

    def to_dict(self) -> dict:
        d = asdict(self)
        d["segments"] = list(self.segments)
        d["background_gradient_cm_s_per_m"] = list(self.background_gradient_cm_s_per_m)
        return d


def _axis_overlap(c: np.ndarray, half: float, edges_lo: float, delta: float, n: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Overlap lengths of intervals [c - half, c + half] with the n cells of width delta that
    start at edges_lo: (index (N, K), length (N, K)); cells outside the image get length 0."""
    k = int(math.ceil(2 * half / delta)) + 1
    first = np.floor((c - half - edges_lo) / delta).astype(np.int64)
    idx = first[:, None] + np.arange(k)[None, :]
    lo = edges_lo + idx * delta
    length = np.minimum(c[:, None] + half, lo + delta) - np.maximum(c[:, None] - half, lo)
    length = np.clip(length, 0.0, None)
    outside = (idx < 0) | (idx >= n)
    length[outside] = 0.0
    return np.clip(idx, 0, n - 1), length


def phase_velocity(phase: np.ndarray, venc_cm_s: float) -> np.ndarray:
    """The velocity a phase encodes (cm/s), wrapped into [-VENC, VENC): phase-contrast
    aliasing."""
    return venc_cm_s / np.pi * np.angle(np.exp(1j * phase))


@functools.lru_cache(maxsize=8)
def _slab_kernel_table(h: float, d: float, n: int = 160):
    """F(|xi|, rho) = integral over the slab |x| <= d/2 of the Lucy kernel W(sqrt((x - xi)^2 +
    rho^2), h) dx (1/m^2), tabulated and interpolated bilinearly."""
    from scipy.interpolate import RegularGridInterpolator
    xi = np.linspace(0.0, d / 2 + h, n)
    rho = np.linspace(0.0, h, n)
    x = np.linspace(-d / 2, d / 2, 801)
    F = np.empty((n, n))
    for a, c in enumerate(xi):      # one row at a time: bounded memory
        q = np.clip(np.sqrt((x[None, :] - c) ** 2 + rho[:, None] ** 2) / h, 0.0, 1.0)
        W = 105.0 / (16.0 * math.pi * h ** 3) * (1 + 3 * q) * (1 - q) ** 3
        F[a] = np.trapezoid(W, x, axis=1)
    interp = RegularGridInterpolator((xi, rho), F, bounds_error=False, fill_value=0.0)

    def table(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        a, b = np.broadcast_arrays(a, b)
        return interp(np.column_stack([a.ravel(), b.ravel()])).reshape(a.shape)
    return table


@dataclass
class SliceAccumulator:
    """Running complex signal and fluid volume of one slice, per dynamic."""
    protocol: Protocol
    x_centre_m: float
    dynamics: int
    frame_dt_s: float                          # spacing of the frames (uniform)
    signal: np.ndarray = field(init=False)     # (D, M, M) complex, time-weighted
    linear: np.ndarray = field(init=False)     # (D, M, M) sum w v (linear averaging)
    volume: np.ndarray = field(init=False)     # (D, M, M) sum w
    weight: np.ndarray = field(init=False)     # (D,) time weights received

    def __post_init__(self):
        m = self.protocol.matrix
        self.signal = np.zeros((self.dynamics, m, m), dtype=np.complex128)
        self.linear = np.zeros((self.dynamics, m, m))
        self.volume = np.zeros((self.dynamics, m, m))
        self.weight = np.zeros(self.dynamics)

    def frame_maps(self, position_m: np.ndarray, velocity_x_m_s: np.ndarray, side_m: float,
                   kernel_h_m: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One instant: (complex signal, sum w v, sum w) maps of shape (M, M). Footprint: the
        cube of side `side_m` (exact partial volumes), or, with `kernel_h_m`, the SPH particle's
        own kernel (Lucy, support h) integrated over the slab: the twin's continuous field."""
        if kernel_h_m:
            return self._kernel_maps(position_m, velocity_x_m_s, side_m, kernel_h_m)
        pr = self.protocol
        m = pr.matrix
        d = pr.slice_thickness_m
        half = side_m / 2.0
        x = position_m[:, 0]
        wx = np.clip(np.minimum(x + half, self.x_centre_m + d / 2)
                     - np.maximum(x - half, self.x_centre_m - d / 2), 0.0, None)
        sel = wx > 0
        if not sel.any():
            return self._empty()
        y, zc, v, wx = position_m[sel, 1], position_m[sel, 2], velocity_x_m_s[sel], wx[sel]
        edge = -(pr.centre_index + 0.5) * pr.voxel_m
        jy, ly = _axis_overlap(y, half, edge, pr.voxel_m, m)          # columns (y)
        # rows count downwards in z: row i spans z in [c - i - 1/2, c - i + 1/2] dx; use -z
        iz, lz = _axis_overlap(-zc, half, edge, pr.voxel_m, m)        # rows (-z)
        w = wx[:, None, None] * lz[:, :, None] * ly[:, None, :]
        flat = (iz[:, :, None] * m + jy[:, None, :]).reshape(len(y), -1)
        return self._accumulate(flat, w.reshape(len(y), -1), v)

    def _empty(self):
        z = np.zeros((self.protocol.matrix,) * 2)
        return z.astype(np.complex128), z, z.copy()

    def _accumulate(self, flat: np.ndarray, w: np.ndarray, v_m_s: np.ndarray,
                    signal: bool = True):
        """Sum weights w (N, K) of particles with velocities v into the voxels flat (N, K):
        (the complex signal, or None without `signal`; sum w v; sum w), each (M, M)."""
        pr = self.protocol
        m = pr.matrix
        v_cm = np.broadcast_to((v_m_s * 100.0)[:, None], w.shape).ravel()
        flat, w = flat.ravel(), w.ravel()
        lin = np.bincount(flat, weights=w * v_cm, minlength=m * m).reshape(m, m)
        vol = np.bincount(flat, weights=w, minlength=m * m).reshape(m, m)
        if not signal:
            return None, lin, vol
        phase = np.pi * v_cm / pr.venc_cm_s
        re = np.bincount(flat, weights=w * np.cos(phase), minlength=m * m)
        im = np.bincount(flat, weights=w * np.sin(phase), minlength=m * m)
        return (re + 1j * im).reshape(m, m), lin, vol

    def _kernel_maps(self, position_m, velocity_x_m_s, side_m, h):
        pr = self.protocol
        m, dx, d = pr.matrix, pr.voxel_m, pr.slice_thickness_m
        xi = position_m[:, 0] - self.x_centre_m
        sel = np.abs(xi) < d / 2 + h
        if not sel.any():
            return self._empty()
        table = _slab_kernel_table(h, d)
        xi, y, z = xi[sel], position_m[sel, 1], position_m[sel, 2]
        c = pr.centre_index
        j0 = np.rint(y / dx + c).astype(np.int64)
        i0 = np.rint(c - z / dx).astype(np.int64)
        reach = int(math.ceil(h / dx)) + 1
        off = np.arange(-reach, reach + 1)
        ii = i0[:, None, None] + off[None, :, None]
        jj = j0[:, None, None] + off[None, None, :]
        dy = (jj - c) * dx - y[:, None, None]
        dz = (c - ii) * dx - z[:, None, None]
        rho = np.hypot(dy, dz)
        # particle volume x slab-integrated kernel x voxel area = the particle's share of the voxel
        w = side_m ** 3 * table(np.abs(xi)[:, None, None], rho) * dx * dx
        w[(ii < 0) | (ii >= m) | (jj < 0) | (jj >= m)] = 0.0
        flat = np.clip(ii, 0, m - 1) * m + np.clip(jj, 0, m - 1)
        n = len(y)
        # the particles' own phases are not encoded (below): no per-particle signal
        _, lin, vol = self._accumulate(flat.reshape(n, -1), w.reshape(n, -1), velocity_x_m_s[sel],
                                       signal=False)
        # The SPH field is smooth on the scale h (> a voxel): a voxel's spins all see the
        # interpolant sum V u W / sum V W at this instant, so the phase is encoded from it; the
        # particles' own acoustic jitter (cm/s, single particles beyond VENC) is not a
        # sub-voxel velocity spread and must not alias (measured: docs/observation.md).
        with np.errstate(invalid="ignore", divide="ignore"):
            v_cm = np.where(vol > 0, lin / vol, 0.0)
        return vol * np.exp(1j * np.pi * v_cm / pr.venc_cm_s), lin, vol

    def add(self, t_s: float, position_m: np.ndarray, velocity_x_m_s: np.ndarray,
            side_m: float, kernel_h_m: float | None = None) -> None:
        """Add an instant to every window it lies in (trapezoidal weights)."""
        pr = self.protocol
        tol = 1e-6 * self.frame_dt_s
        hits = []
        for k in range(self.dynamics):
            a, b = pr.window(k)
            if a - tol <= t_s <= b + tol:
                edge = abs(t_s - a) <= tol or abs(t_s - b) <= tol
                hits.append((k, 0.5 if edge else 1.0))
        if not hits:
            return
        sig, lin, vol = self.frame_maps(position_m, velocity_x_m_s, side_m, kernel_h_m)
        for k, wt in hits:
            self.signal[k] += wt * sig
            self.linear[k] += wt * lin
            self.volume[k] += wt * vol
            self.weight[k] += wt

    def images(self, rng: np.random.Generator | None) -> dict[str, np.ndarray]:
        """velocity_cm_s (NaN outside the ROI), roi, magnitude (fluid fraction), per dynamic."""
        pr = self.protocol
        expected = pr.dynamic_s / self.frame_dt_s
        incomplete = [k for k in range(self.dynamics)
                      if abs(self.weight[k] - expected) > 1e-6 * max(expected, 1)]
        if incomplete:
            raise ValueError(f"dynamics {incomplete} did not receive a full window of frames "
                             f"(weights {self.weight[incomplete].tolist()}, expected {expected})")
        voxel_volume = pr.voxel_m ** 2 * pr.slice_thickness_m
        w = self.weight[:, None, None]
        magnitude = self.volume / w / voxel_volume
        roi = magnitude >= pr.roi_threshold - 1e-12
        yy = pr.voxel_y_m()[None, None, :]
        zz = pr.voxel_z_m()[None, :, None]
        background = (pr.background_offset_cm_s + pr.background_gradient_cm_s_per_m[0] * yy
                      + pr.background_gradient_cm_s_per_m[1] * zz)
        shape = magnitude.shape
        noise = (rng.normal(pr.noise_mean_cm_s, pr.noise_std_cm_s, size=shape)
                 if (pr.noise and rng is not None) else np.zeros(shape))
        with np.errstate(invalid="ignore", divide="ignore"):
            if pr.averaging == "phase":
                phase = np.angle(self.signal) + np.pi * (background + noise) / pr.venc_cm_s
                v = phase_velocity(phase, pr.venc_cm_s)
            else:
                v = self.linear / self.volume + background + noise
        v = np.where(roi, v, np.nan)
        return {"velocity_cm_s": v.astype(np.float32), "roi": roi,
                "magnitude": magnitude.astype(np.float32)}


def observe_frames(frames: Iterable, protocol: Protocol, slice_x_m: dict[int, float],
                   side_m: float, frame_dt_s: float, available_s: float | None = None,
                   kernel_h_m: float | None = None) -> dict[int, dict[str, np.ndarray]]:
    """Stream frames (objects with time_s, position_m, velocity_m_s) through the scanner;
    particles of volume side_m^3 with a cube footprint, or their SPH kernel (kernel_h_m).

    Returns, per segment, the images of `images()`. Dynamics are those of the protocol that
    fit wholly in [first_dynamic_start_s, available_s] (all of them if available_s is None).
    """
    n_dyn = protocol.dynamics
    if available_s is not None:
        fit = int(math.floor((available_s - protocol.first_dynamic_start_s) / protocol.dynamic_s
                             + 1e-9))
        n_dyn = max(0, min(n_dyn, fit))
    if n_dyn == 0:
        raise ValueError(f"no dynamic of {protocol.dynamic_s} s fits in the {available_s} s of "
                         "frames after the wave started")
    acc = {seg: SliceAccumulator(protocol, x, n_dyn, frame_dt_s) for seg, x in slice_x_m.items()}
    for f in frames:
        vx = f.velocity_m_s[:, 0]
        for a in acc.values():
            a.add(f.time_s, f.position_m, vx, side_m, kernel_h_m)
    out = {}
    for seg, a in acc.items():
        rng = np.random.default_rng(np.random.SeedSequence([protocol.seed, seg]))
        out[seg] = a.images(rng)
    return out


def _tapped(frames: Iterable, tap) -> Iterator:
    for f in frames:
        tap(f)
        yield f


def without_noise(protocol: Protocol) -> Protocol:
    """The same scanner, noise and background off: the twin degraded to scanner resolution."""
    return replace(protocol, noise=False, background_offset_cm_s=0.0,
                   background_gradient_cm_s_per_m=(0.0, 0.0))


@dataclass(frozen=True)
class SampledFrame:
    """A frame of sample particles (for analytic fields and tests)."""
    time_s: float
    position_m: np.ndarray
    velocity_m_s: np.ndarray


def analytic_frames(field_fn, inside_fn, protocol: Protocol, x_centre_m: float, times_s,
                    sub: int = 4) -> Iterator[SampledFrame]:
    """Sample particles for an analytic field: cubes of side voxel/sub aligned with the voxel
    grid and the slab, filling the region where inside_fn(y, z) holds; velocity
    field_fn(t, y, z) (m/s, along x)."""
    s = protocol.voxel_m / sub
    half_span = (protocol.centre_index + 0.5) * protocol.voxel_m
    c = np.arange(-half_span + s / 2, half_span, s)
    nx = int(round(protocol.slice_thickness_m / s))
    xs = x_centre_m - protocol.slice_thickness_m / 2 + (np.arange(nx) + 0.5) * s
    Y, Z = np.meshgrid(c, c, indexing="xy")
    keep = inside_fn(Y, Z)
    y, z = Y[keep], Z[keep]
    pos = np.column_stack([np.repeat(xs, y.size), np.tile(y, nx), np.tile(z, nx)])
    for t in times_s:
        u = field_fn(t, pos[:, 1], pos[:, 2])
        vel = np.zeros_like(pos)
        vel[:, 0] = u
        yield SampledFrame(float(t), pos, vel)


# --- A run through the scanner, written as a measured data set ------------------------------

def observe_run(run_dir, protocol: Protocol, tap=None) -> dict[int, dict[str, np.ndarray]]:
    """Images of every protocol slice of a complete run (frames streamed, one in memory).
    `tap`: called with every frame on the way (another consumer of the same pass, e.g.
    `metrics.TwinMetrics.add`), so that the frames are read once for both."""
    from . import trajectory
    p = trajectory.run_params(run_dir)
    xs = {seg: p.geometry.segment_centre_x_m(seg) for seg in protocol.segments}
    # a particle's volume at rho0 is its SPH mass over rho0: spacing^3 for Lucy's scheme,
    # that times the lattice-consistent mass factor for another kernel (config.NumericsParams)
    side = p.numerics.fluid_spacing_m * p.numerics.fluid_mass_factor ** (1 / 3)
    frames = trajectory.frames(run_dir)
    if tap is not None:
        frames = _tapped(frames, tap)
    return observe_frames(frames, protocol, xs, side,
                          p.run.output_interval_s, available_s=p.run.duration_s,
                          kernel_h_m=p.numerics.h_m)


def manifest_protocol(protocol: Protocol, n_dynamics: int) -> dict:
    """What a scanner's protocol sheet says (no forward-model internals, no background)."""
    return {"venc_cm_s": protocol.venc_cm_s,
            "voxel_size_mm": [round(protocol.voxel_m * 1e3, 6)] * 2,
            "matrix": [protocol.matrix, protocol.matrix],
            "slice_thickness_mm": round(protocol.slice_thickness_m * 1e3, 6),
            "encoding": "through-plane velocity, positive = antegrade (+x)",
            "dynamic_duration_s": protocol.dynamic_s,
            "dynamic_times_s": protocol.dynamic_times_s(n_dynamics),
            "time_origin": "wave start",
            "noise_at_rest_cm_s": {"mean": protocol.noise_mean_cm_s,
                                   "std": protocol.noise_std_cm_s},
            "roi": f"voxels with fluid signal >= {protocol.roi_threshold} of a full voxel"}


def write_observation(run_dir, out, protocol: Protocol):
    """`dcmdt observe`: a run seen by the scanner, as a measured data set (dcmdt.measured).
    The full forward-model settings (seed, background) go to forward_model.json beside the
    manifest, which the loader never reads: the data set itself reveals no model."""
    import json
    import time
    from pathlib import Path
    from . import measured, trajectory
    from .runner import code_provenance
    run_dir, out = Path(run_dir), Path(out)
    cfg = trajectory.run_config(run_dir)
    p = trajectory.run_params(run_dir)
    images = observe_run(run_dir, protocol)
    n_dyn = next(iter(images.values()))["roi"].shape[0]
    c = protocol.centre_index * protocol.voxel_m
    xs = {seg: p.geometry.segment_centre_x_m(seg) for seg in protocol.segments}
    condition = {"speed": p.motility.speed_name, "speed_cm_s": round(p.motility.speed_m_s * 100, 6),
                 "fluid": p.fluid.name, "fill": cfg["run"]["fill"]}
    run_meta = json.loads((run_dir / "run.json").read_text())
    here = code_provenance()
    # deterministic (no time stamp, no commit): a regenerated data set is bit-identical
    prov = {"source": "dcmdt observe (synthetic PC-MRI of a twin run)",
            "dcmdt_version": here["dcmdt_version"],
            "source_run_lammps_version": run_meta.get("lammps_version"),
            "noise_seed": protocol.seed}
    path = measured.write(out, manifest_protocol(protocol, n_dyn), condition, images, xs, prov,
                          {seg: [xs[seg], -c, c] for seg in images})
    write_json(out / "forward_model.json",
               {"protocol": protocol.to_dict(), "source_run": str(run_dir.resolve()),
                "source_run_config_hash": run_meta.get("config_hash"),
                "code_version": here["code_version"],
                "created": time.strftime("%Y-%m-%dT%H:%M:%S")})
    return path
