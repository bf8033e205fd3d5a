"""Motility (SPEC 1.3): the propagating pressure wave as data.

A schedule is, per segment, a list of knots (time_s, occlusion). Between knots the target
follows a smoothstep s^2 (3 - 2 s), so the wall starts and stops with zero velocity. The same
representation drives LAMMPS (`lammps_variables`) and is evaluated in numpy (`target`) for
analysis and tests: one definition, two evaluators.

Occlusion of a segment = mean inward radial displacement of its driven wall particles / R
(positive = contraction, negative = relaxation). The DCM's occlusion is 0.60 +- 0.05.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import GeometryParams, MotilityParams


@dataclass(frozen=True)
class Schedule:
    knots: dict[int, tuple[tuple[float, float], ...]]   # segment -> ((t, occlusion), ...)

    @property
    def segments(self) -> list[int]:
        return sorted(self.knots)

    @property
    def end_s(self) -> float:
        return max(k[-1][0] for k in self.knots.values())

    def target(self, t: np.ndarray | float, segment: int) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        knots = self.knots[segment]
        out = np.full(t.shape, knots[0][1])
        for (ta, oa), (tb, ob) in zip(knots[:-1], knots[1:]):
            if tb <= ta:
                continue
            s = np.clip((t - ta) / (tb - ta), 0.0, 1.0)
            out = out + (ob - oa) * s * s * (3.0 - 2.0 * s)
        return out

    def events(self, segment: int) -> dict[str, float]:
        """Times at which the segment reaches its extreme relaxation and contraction."""
        knots = self.knots[segment]
        occ = [o for _, o in knots]
        t_min = knots[int(np.argmin(occ))][0]
        t_max = knots[int(np.argmax(occ))][0]
        return {"relaxed_s": t_min, "contracted_s": t_max,
                "relaxation": min(occ), "contraction": max(occ)}


def ppw_schedule(m: MotilityParams, g: GeometryParams, t0: float = 0.0) -> Schedule:
    """Antegrade PPW from segment 1 to the last; segment k lags k-1 by L_segment / speed.

    Segment k relaxes while segment k-1 contracts (the 2D paper's pocket table): with the
    default phases, k relaxes during [t_k, t_k + Δ/2], holds, then contracts during
    [t_k + Δ, t_k + 1.5Δ], exactly when k+1 relaxes.
    """
    delay = g.segment_length_m / m.speed_m_s
    knots = {}
    for k in range(1, g.segments + 1):
        t = t0 + m.start_s + (k - 1) * delay
        pts = [(t, 0.0)]
        for phase, occ in ((m.relax_phase, m.relaxation_occlusion),
                           (m.relaxed_hold_phase, m.relaxation_occlusion),
                           (m.contract_phase, m.contraction_occlusion),
                           (m.contracted_hold_phase, m.contraction_occlusion),
                           (m.slow_relax_phase, 0.0)):
            if phase > 0:
                t = t + phase * delay
                pts.append((t, occ))
        knots[k] = tuple(pts)
    return Schedule(knots)


def table_schedule(path: str | Path, t0: float = 0.0) -> Schedule:
    """Schedule from a CSV with columns time_s, segment, occlusion (e.g. a measured wall curve)."""
    rows: dict[int, list[tuple[float, float]]] = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            rows.setdefault(int(row["segment"]), []).append(
                (t0 + float(row["time_s"]), float(row["occlusion"])))
    return Schedule({k: tuple(sorted(v)) for k, v in rows.items()})


def schedule_for(m: MotilityParams, g: GeometryParams, t0: float = 0.0) -> Schedule:
    if m.pattern == "table":
        return table_schedule(m.table_csv, t0)
    return ppw_schedule(m, g, t0)


def lammps_variables(schedule: Schedule, time_var: str = "t") -> tuple[list[str], dict[int, str]]:
    """LAMMPS `variable` lines and, per segment, the name of its target-occlusion variable."""
    lines, names = [], {}
    for k in schedule.segments:
        knots = schedule.knots[k]
        terms = [f"{knots[0][1]:.6g}"]
        for i, ((ta, oa), (tb, ob)) in enumerate(zip(knots[:-1], knots[1:])):
            if tb <= ta or ob == oa:
                continue
            s, u = f"s{k}_{i}", f"u{k}_{i}"
            # clamp to [0, 1] with comparisons (LAMMPS' min()/max() reduce computes, not numbers)
            lines.append(f"variable {u} equal (v_{time_var}-{ta:.6g})/{tb - ta:.6g}")
            lines.append(f"variable {s} equal (v_{u}>=1.0)+(v_{u}>0.0)*(v_{u}<1.0)*v_{u}")
            terms.append(f"({ob - oa:.6g})*v_{s}*v_{s}*(3.0-2.0*v_{s})")
        names[k] = f"occ{k}"
        lines.append(f"variable occ{k} equal {'+'.join(terms)}")
    return lines, names
