# The paper's resolution (fluid spacing from its particle mass, 1.324e-5 kg / 1017 kg m-3).
resolution:
  fluid_spacing_m: 2.352e-3
run:
  numerics: paper
channel:
  sweep:
    # the paper's 104 runs (section 3.3: nu 0.5e-6 ... 500e-6 m^2/s, V_w 4.3 ... 26.1 cm/s,
    # L 0.46 ... 1.6 cm; 10 waves each). Its design table is not printed: ours is 13 viscosities
    # (log-spaced, a quarter decade apart) x 4 levels x the two wave speeds = 104, plus the
    # mismatched tracer (Figure 13) and the new wave (Figure 11). At the default 1 mm spacing
    # nu < 2e-5 goes unstable (docs/channel.md): those runs stop with that message.
    waves: 10
    runs:
      - {nu_m2_s: 5.0e-4, level_m: 0.0081, wave_speed_m_s: 0.043, tracer_nu_m2_s: 1.0e-6}
      - {nu_m2_s: 8.9e-7, level_m: 0.0111, wave_speed_m_s: 0.043, wave: new}
    grid:
      nu_m2_s: [5.0e-7, 8.9e-7, 1.6e-6, 2.8e-6, 5.0e-6, 8.9e-6, 1.6e-5, 2.8e-5, 5.0e-5, 8.9e-5,
                1.6e-4, 2.8e-4, 5.0e-4]
      level_m: [0.0046, 0.0081, 0.0111, 0.0157]
      wave_speed_m_s: [0.043, 0.261]
