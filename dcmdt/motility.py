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
        """The segment's local contraction episode: when it starts relaxing (`relax_start_s`),
        is most relaxed (`relaxed_s`), starts contracting (`contract_start_s`), is most
        contracted (`contracted_s`) and is back at (or past) its neutral lumen (`released_s`),
        with the extreme occlusions."""
        knots = self.knots[segment]
        occ = [o for _, o in knots]
        i_min, i_max = int(np.argmin(occ)), int(np.argmax(occ))
        after = [t for t, o in knots[i_max + 1:] if o <= 1e-9]
        return {"relax_start_s": knots[max(i_min - 1, 0)][0], "relaxed_s": knots[i_min][0],
                "contract_start_s": knots[max(i_max - 1, 0)][0], "contracted_s": knots[i_max][0],
                "released_s": after[0] if after else knots[-1][0],
                "relaxation": min(occ), "contraction": max(occ)}

    def in_episode(self, t: np.ndarray, segment: int) -> np.ndarray:
        """Mask of the times within the segment's local contraction episode (`events`: from
        its relaxation start to its return to the neutral lumen), where the metrics take its
        antegrade and backflow peaks."""
        ev = self.events(segment)
        return (t >= ev["relax_start_s"]) & (t <= ev["released_s"])


def ppw_schedule(m: MotilityParams, g: GeometryParams, t0: float = 0.0) -> Schedule:
    """Propagating wave, segment 1 to the last (antegrade) or back (retrograde); each segment
    lags the previous one by L_segment / speed; `waves` repeats with `rest_s` between waves.

    Segment k relaxes while the segment before it contracts (the 2D paper's pocket table):
    with the default phases, k relaxes during [t_k, t_k + Δ/2], holds, then contracts during
    [t_k + Δ, t_k + 1.5Δ], exactly when the next one relaxes.
    """
    delay = g.segment_length_m / m.speed_m_s
    phases = (m.relax_phase, m.relaxed_hold_phase, m.contract_phase, m.contracted_hold_phase,
              m.slow_relax_phase)
    one_wave = (g.segments - 1) * delay + sum(phases) * delay
    knots: dict[int, list[tuple[float, float]]] = {k: [] for k in range(1, g.segments + 1)}
    for w in range(m.waves):
        for k in range(1, g.segments + 1):
            order = k - 1 if m.direction == "antegrade" else g.segments - k
            t = t0 + m.start_s + w * (one_wave + m.rest_s) + order * delay
            contraction = m.contraction_occlusion * (m.segment_factors[k - 1]
                                                     if m.segment_factors else 1.0)
            pts = [(t, 0.0)]
            for phase, occ in zip(phases, (m.relaxation_occlusion, m.relaxation_occlusion,
                                           contraction, contraction, 0.0)):
                if phase > 0:
                    t = t + phase * delay
                    pts.append((t, occ))
            knots[k] += pts if not knots[k] or knots[k][-1][0] < pts[0][0] else pts[1:]
    return Schedule({k: tuple(v) for k, v in knots.items()})


def table_schedule(path: str | Path, t0: float = 0.0,
                   segment_factors: tuple[float, ...] | None = None) -> Schedule:
    """Schedule from a CSV with columns time_s, segment, occlusion (e.g. a measured wall curve);
    contractions (occlusion > 0) of segment k are scaled by segment_factors[k-1]."""
    rows: dict[int, list[tuple[float, float]]] = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            k, occ = int(row["segment"]), float(row["occlusion"])
            if segment_factors and occ > 0:
                occ *= segment_factors[k - 1]
            rows.setdefault(k, []).append((t0 + float(row["time_s"]), occ))
    return Schedule({k: tuple(sorted(v)) for k, v in rows.items()})


def schedule_for(m: MotilityParams, g: GeometryParams, t0: float = 0.0) -> Schedule:
    if m.pattern == "table":
        return table_schedule(m.table_csv, t0 + m.start_s, m.segment_factors)
    return ppw_schedule(m, g, t0)


def lammps_variables(schedule: Schedule, every: int, time_var: str = "t"
                     ) -> tuple[list[str], dict[int, str]]:
    """LAMMPS lines and, per segment, the variable reference (`v_occK_now`) of its target
    occlusion, evaluated every `every` steps (the drive's refresh).

    The formulas are evaluated in three stages, each cached in a `fix ave/time` of one sample
    (which stores the value itself: one sample, divided by 1): the ramps' normalised times u,
    the clamped ramps s, the segments' targets. LAMMPS parses an equal-style formula anew at
    every reference, so without the caches each refresh parsed the chain u -> s -> occ some
    1,300 times on every rank (s appears three times in a term, u three times in s): 9 % of a
    quick step on one rank, and not divided by the ranks. The cached values are the same
    doubles, so the drive is the same to the last bit. The fixes are defined in this order, and
    before the drive's `fix store/state`, so that at a refresh step each stage is computed
    before the next reads it (LAMMPS calls end-of-step fixes in the order they were defined)."""
    ramps = [(k, i, ta, tb, ob - oa) for k in schedule.segments
             for i, ((ta, oa), (tb, ob)) in enumerate(zip(schedule.knots[k][:-1],
                                                          schedule.knots[k][1:]))
             if tb > ta and ob != oa]

    def ref(fix_id: str, j: int, n: int) -> str:
        # a fix ave/time of one value is a global scalar, of several a global vector
        return f"f_{fix_id}" if n == 1 else f"f_{fix_id}[{j + 1}]"

    def cache(fix_id: str, names: list[str], as_referenced: bool = True) -> list[str]:
        # A formula that names an equal-style variable reads it as LAMMPS prints it (15
        # significant digits); the fix evaluates it at full precision. `as_referenced` caches
        # the value a reference reads (through `variable NAME_r equal v_NAME`), so that the
        # formulas downstream see the same doubles as they did reading the variables.
        if not names:
            return []
        src = [f"{v}_r" for v in names] if as_referenced else names
        return ([f"variable {v}_r equal v_{v}" for v in names] if as_referenced else []) + \
            [f"fix {fix_id} all ave/time {every} 1 {every} " + " ".join(f"v_{v}" for v in src)]
    lines = [f"variable u{k}_{i} equal (v_{time_var}-{ta:.6g})/{tb - ta:.6g}"
             for k, i, ta, tb, _ in ramps]
    lines += cache("drive_u", [f"u{k}_{i}" for k, i, *_ in ramps])
    for j, (k, i, *_rest) in enumerate(ramps):
        u = ref("drive_u", j, len(ramps))
        # clamp to [0, 1] with comparisons (LAMMPS' min()/max() reduce computes, not numbers)
        lines.append(f"variable s{k}_{i} equal ({u}>=1.0)+({u}>0.0)*({u}<1.0)*{u}")
    lines += cache("drive_s", [f"s{k}_{i}" for k, i, *_ in ramps])
    for k in schedule.segments:
        terms = [f"{schedule.knots[k][0][1]:.6g}"]
        for j, (kk, _i, _ta, _tb, d) in enumerate(ramps):
            if kk == k:
                s_ = ref("drive_s", j, len(ramps))
                terms.append(f"({d:.6g})*{s_}*{s_}*(3.0-2.0*{s_})")
        lines.append(f"variable occ{k} equal {'+'.join(terms)}")
    segs = schedule.segments
    # the drive's atom-style formula reads them through equal-style variables (15 digits)
    lines += cache("drive_occ", [f"occ{k}" for k in segs], as_referenced=False)
    lines += [f"variable occ{k}_now equal {ref('drive_occ', j, len(segs))}"
              for j, k in enumerate(segs)]
    return lines, {k: f"v_occ{k}_now" for k in segs}
