"""The segment drive's target occlusions as LAMMPS evaluates them (real LAMMPS, one atom).

`motility.lammps_variables` caches the schedule's formulas in `fix ave/time` stages so that a
refresh does not parse the chain u -> s -> occ over a thousand times (docs/engine.md §6). The
caches must hand the drive the same doubles as the plain chain of equal-style variables that
the twin used before them (so no trajectory moved), and both must follow the schedule that
numpy evaluates (`Schedule.target`, the analyses' own definition)."""
from __future__ import annotations

import subprocess

import numpy as np

from dcmdt import lammps_env, motility
from dcmdt.config import load_config, resolve


def _plain_chain(schedule: motility.Schedule) -> list[str]:
    """The formulas without caches, as the twin wrote them until 2026-12-21 (names `*_p`)."""
    lines = []
    for k in schedule.segments:
        knots = schedule.knots[k]
        terms = [f"{knots[0][1]:.6g}"]
        for i, ((ta, oa), (tb, ob)) in enumerate(zip(knots[:-1], knots[1:])):
            if tb <= ta or ob == oa:
                continue
            u, s = f"u{k}_{i}_p", f"s{k}_{i}_p"
            lines += [f"variable {u} equal (v_t-{ta:.6g})/{tb - ta:.6g}",
                      f"variable {s} equal (v_{u}>=1.0)+(v_{u}>0.0)*(v_{u}<1.0)*v_{u}"]
            terms.append(f"({ob - oa:.6g})*v_{s}*v_{s}*(3.0-2.0*v_{s})")
        lines.append(f"variable occ{k}_p equal {'+'.join(terms)}")
    return lines


def test_cached_targets_equal_the_plain_formulas_and_the_schedule(tmp_path):
    p = resolve(load_config("test", {"run": {"speed": "fast"}}))
    # the runner's schedule: the wave starts after the settling phase
    schedule = motility.schedule_for(p.motility, p.geometry, t0=p.numerics.settle_s)
    dt, every = p.numerics.dt_s, p.numerics.drive_refresh_steps
    steps = every * (int(schedule.end_s / dt) // every + 2)
    cached, refs = motility.lammps_variables(schedule, every)
    # each target read by an atom-style formula, as the drive reads it (its mol term aside):
    # b from the plain chain, a from the caches
    segs = schedule.segments
    per_atom = [f"variable {x}{k} atom 1.0*{ref}" for k in segs
                for x, ref in (("b", f"v_occ{k}_p"), ("a", refs[k]))]
    cols = " ".join(f"$(c_b{k}:%.17g) $(c_a{k}:%.17g)" for k in segs)
    lines = ["units si", "boundary f f f", "region b block 0 1 0 1 0 1", "create_box 1 b",
             "create_atoms 1 single 0.5 0.5 0.5", "mass 1 1", f"timestep {dt:.10g}",
             "variable t equal step*dt", *cached, *_plain_chain(schedule), *per_atom,
             *[f"compute {x}{k} all reduce max v_{x}{k}" for k in segs for x in "ab"],
             f'fix out all print {every} "$(step) {cols}" screen no file targets.txt',
             f"run {steps}"]
    (tmp_path / "d.lmp").write_text("\n".join(lines) + "\n")
    proc = subprocess.run(lammps_env.command("d.lmp", "d.log", 1), cwd=tmp_path,
                          env=lammps_env.environment(), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    rows = np.loadtxt(tmp_path / "targets.txt", comments="#")
    assert len(rows) == steps // every + 1
    plain, cached_vals = rows[:, 1::2], rows[:, 2::2]
    # the same doubles, to the last bit, at every refresh over the whole wave
    assert np.array_equal(plain, cached_vals)
    t = rows[:, 0] * dt
    expected = np.stack([schedule.target(t, k) for k in segs], axis=1)
    # the formulas carry the knot times to 6 significant digits (up to 5e-5 s at t < 38 s);
    # the steepest ramp (0.8 over 1.57 s at the fast wave) moves by at most 1.5 x 0.8 / 1.57
    # per second there: 4e-5
    assert np.max(np.abs(cached_vals - expected)) < 1e-4
    assert np.max(cached_vals) > 0.55 and np.min(cached_vals) < -0.15   # the wave is in it
