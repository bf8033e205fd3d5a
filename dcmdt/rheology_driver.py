"""Run a generated LAMMPS input with shear-thinning rheology (see dcmdt.rheology).

    mpiexec -n N python -m dcmdt.rheology_driver in.lmp rheology.json LOG

Every rank executes the input through LAMMPS' Python module (the same LAMMPS library the
`lmp` binary uses). Each `run N ...` is split into runs of `update_every` steps; between them
every rank re-estimates the strain rate of its own fluid particles (neighbours from the local
and ghost atoms), smooths it in time (per particle, stored in a `fix property/atom` so it
migrates with the particle and is in the restart files), and moves each particle to the
viscosity class of eta(gd). Each run command re-runs LAMMPS' set-up, so ghost atoms carry the
new types before the next force evaluation.
"""
from __future__ import annotations

import json
import sys

import numpy as np

from .effects import RheologyParams
from .rheology import ViscosityClasses, velocity_gradient

D_NAMES = ("d_Dxx", "d_Dyy", "d_Dzz", "d_Dxy", "d_Dxz", "d_Dyz")


class Updater:
    def __init__(self, lmp, spec: dict):
        self.lmp = lmp
        self.rheo = RheologyParams(**spec["rheology"])
        c = spec["classes"]
        self.classes = ViscosityClasses(tuple(c["eta_pa_s"]), tuple(c["morris_pa_s"]),
                                        c["update_every"], c["smoothing_s"])
        self.class_types = np.asarray(self.classes.types)
        self.h = spec["h_m"]
        self.dt = spec["dt_s"]
        self.last_step = None

    def __call__(self) -> None:
        lmp = self.lmp
        step = lmp.extract_global("ntimestep")
        nlocal = lmp.extract_global("nlocal")
        nall = nlocal + lmp.extract_global("nghost")
        types_all = np.asarray(lmp.numpy.extract_atom("type", nelem=nall)).copy()
        x = np.asarray(lmp.numpy.extract_atom("x", nelem=nall, dim=3))
        v = np.asarray(lmp.numpy.extract_atom("v", nelem=nall, dim=3))
        rho = np.asarray(lmp.numpy.extract_atom("rho", nelem=nall))
        mass = np.asarray(lmp.numpy.extract_atom("mass"))       # per type: the SPH mass
        is_fluid = np.isin(types_all, self.class_types)
        local_fluid = np.flatnonzero(is_fluid[:nlocal])
        ghost_fluid = nlocal + np.flatnonzero(is_fluid[nlocal:])
        order = np.concatenate([local_fluid, ghost_fluid])
        if local_fluid.size == 0:
            self.last_step = step
            return
        vol = mass[types_all[order]] / np.maximum(rho[order], 1e-30)
        G = velocity_gradient(x[order], v[order], vol, local_fluid.size, self.h)
        D = 0.5 * (G + np.transpose(G, (0, 2, 1)))
        comps = np.stack([D[:, 0, 0], D[:, 1, 1], D[:, 2, 2], D[:, 0, 1], D[:, 0, 2],
                          D[:, 1, 2]], axis=1)
        store = [lmp.numpy.extract_atom(name) for name in D_NAMES]
        elapsed = (step - self.last_step) * self.dt if self.last_step is not None else None
        alpha = 1.0 if not elapsed else min(1.0, elapsed / self.classes.smoothing_s)
        smoothed = np.empty_like(comps)
        # a particle never seen before (all zeros: a fresh start) begins from its current value
        fresh = np.all(np.stack([np.asarray(a)[local_fluid] for a in store]) == 0.0, axis=0)
        for k, arr in enumerate(store):
            old = np.asarray(arr)[local_fluid]
            new = np.where(fresh, comps[:, k], old + alpha * (comps[:, k] - old))
            arr[local_fluid] = new
            smoothed[:, k] = new
        dxx, dyy, dzz, dxy, dxz, dyz = smoothed.T
        gd = np.sqrt(2.0 * (dxx ** 2 + dyy ** 2 + dzz ** 2 + 2 * (dxy ** 2 + dxz ** 2 + dyz ** 2)))
        cls = self.classes.classify(self.rheo.viscosity(gd))
        types = lmp.numpy.extract_atom("type")
        types[local_fluid] = self.class_types[cls]
        self.last_step = step


def run_script(lmp, lines: list[str], update: Updater) -> None:
    every = update.classes.update_every
    for line in lines:
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        if words[0] != "run":
            lmp.command(line)
            if words[0] in ("read_data", "read_restart"):
                update.last_step = None
            continue
        n, rest = int(words[1]), " ".join(words[2:])
        if n == 0:
            lmp.command(line)
            update()
            continue
        done = 0
        while done < n:
            m = min(every, n - done)
            lmp.command(f"run {m} {rest}")
            done += m
            update()


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    script, spec_file, log = argv
    from lammps import lammps
    spec = json.loads(open(spec_file).read())
    lmp = lammps(cmdargs=["-log", log, "-nocite"])
    try:
        run_script(lmp, open(script).read().splitlines(), Updater(lmp, spec))
    except Exception as exc:   # LAMMPS errors arrive as exceptions: print them like lmp does
        print(f"ERROR: {exc}", flush=True)
        lmp.close()
        return 1
    lmp.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
