# Smallest run that exercises every code path (test suite).
resolution:
  fluid_spacing_m: 4.0e-3          # 5 mm is unstable (density drift > 5 %): 4 mm is the coarsest
run:
  duration_s: 4.0
  checkpoint_interval_s: 1.0
numerics:
  consistent:
    # measured by `python benchmarks/calibrate_viscosity.py --profile quick` (4 mm spacing,
    # c0 = 5 m/s, support 2.0 spacings; Kolmogorov flow averaged over 6 decay times,
    # 2026-12-22): LOVIS 0.0182 -> 28.6 mPa s (+9.9 %, near the minimum reachable: below it
    # particle noise dissipates more); HIVIS 0.07338 -> 83.7 mPa s (-1.5 %). docs/engine.md 6e.
    # `continuity`: the continuity density's own (density: continuity, the plugin's drift
    # update), the same calibration with --set numerics.consistent.density=continuity
    # (2026-12-24): LOVIS 0.01485 -> 25.7 mPa s (-1.1 %), HIVIS 0.04485 -> 85.0 (-0.0 %)
    morris_viscosity_pa_s: {LOVIS: 0.0182, HIVIS: 0.07338,
                            continuity: {LOVIS: 0.01485, HIVIS: 0.04485}}
    # the effective viscosities those coefficients give (the same measurement; recorded in
    # run.json's viscosity_calibration)
    morris_effective_pa_s: {LOVIS: 0.0286, HIVIS: 0.0837,
                            continuity: {LOVIS: 0.0257, HIVIS: 0.0850}}
workflow:
  duration_s: {slow: 12.0, fast: 8.0}   # segment 1's local contraction on either wave
  slices: [1, 2]
  response_segment: 1
discovery:
  duration_s: 8.0                      # fast wave: segments 1 and 2 relax and contract
  calibration_runs: 2
channel:
  run:
    waves: 2                           # two waves at V_w = 10 cm/s (about 2 min on one core)
  sweep:
    waves: 1                           # the old and the new wave side by side, one wave each (~1 min, 2 cores)
    runs: [{}, {wave: new}]
