# Smallest run that exercises every code path (test suite).
resolution:
  fluid_spacing_m: 4.0e-3
run:
  duration_s: 2.0
  checkpoint_interval_s: 1.0
