# Default of `snakemake --cores 2`: coarse particles, consistent numerics.
resolution:
  fluid_spacing_m: 4.0e-3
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
discovery:
  # after the parabola, one run in the wider side of a bracket more than 1.5 x its best theta:
  # the timing 0.5 s case's parabola through 0, 0.329 and the 1 s probe sat at 0.344, its
  # held-out TSS excess fell 29 % (docs/discovery.md, 2026-12-24)
  calibration_runs: 3
  candidates:
    # the 0.5 s probe of config.yaml read signal-to-noise 1.06 (one seed), 1.27 (two) against
    # the twin's run-to-run spread in quick's 20 s window: unresolved, and both timing cases
    # were named none; a shift's response grows with the probe, the twin's noise does not: the
    # 1 s probe reads 4.6 at one seed and both are named (docs/discovery.md, 2026-12-23)
    timing_offset_s: {probe: 1.0}
