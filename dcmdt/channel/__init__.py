"""The 2D partially filled channel of Alexiadis et al. (the second paper, SPEC 5): ten haustral
pockets, a three-layer mass-spring membrane, the sub-period wave tables, overflow and tracers.

Modules: `wave` (the wave tables as data), `analysis` (front penetration and velocity, alpha,
the pouring/surfing model and the dimensionless groups; pure numpy, no simulator)."""
