"""The 2D partially filled channel of Alexiadis et al. (the second paper, SPEC 5): ten haustral
pockets, a three-layer mass-spring membrane, the sub-period wave tables, overflow and tracers.

Modules: `wave` (the wave tables as data), `geometry` (the particles), `lammps` (data file and
input script), `run` (running LAMMPS, health, the per-run analysis), `setup` (config to a run),
`analysis` (front penetration and velocity, alpha, the pouring/surfing model and the
dimensionless groups; pure numpy, no simulator)."""
