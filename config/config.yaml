# dcmdt base configuration. Profiles in config/profiles/ override a few keys.
# Units are in the key names. Values marked "paper" are Schütt et al. 2022 (Tables 2-5);
# every deviation from the paper is explained in docs/engine.md.

geometry:
  lumen_radius_m: 0.020              # paper: inner diameter 0.040 m
  segments: 10
  rings_per_segment: 3
  particles_per_ring: 25
  ring_spacing_m: 6.283e-3           # paper r0; rings and bonds share it
  rings_total: 100                   # 100 rings span the 0.622 m model (paper: 2,500 particles one layer)
  fixed_row_indices: [0, 8, 16]      # the three longitudinal rows held fixed (haustra seams)
  fixed_row_angle_deg: 90.0          # row 0 at the top of the lumen; the bottom lies inside a chamber
  flexure_weir_top_over_R: 0.65      # hepatic flexure: a weir closing the lumen below z = 0.65 R (ours)
  rigid_wall_spacing_m: 6.0e-3       # spacing of the particles of caps and weir

fluid:
  rho_kg_m3: {LOVIS: 1017.0, HIVIS: 1020.0}
  viscosity_pa_s: {LOVIS: 0.026, HIVIS: 0.085}
  power_law_K_pa_s_n: {LOVIS: 0.04, HIVIS: 0.20}
  power_law_n: {LOVIS: 0.87, HIVIS: 0.74}
  # Fluid volume per design fill level: the paper's particle counts x particle volume
  # (11,507 and 18,076 particles of 1.302e-8 m3). Other fills: fill x lumen x compartment length.
  volume_ml_by_fill: {0.6: 149.8, 0.8: 235.3}
  gravity_m_s2: 9.81

membrane:
  particle_mass_kg: 3.89e-4          # paper
  k_bond_n_m: 0.1                    # paper; LAMMPS bond harmonic K = k/2
  damping_kg_s: 0.01                 # paper
  # Tether (ours, replaces the paper's 0.012 N/m, which cannot carry the fluid: SPEC 1.2): a 3D
  # spring to the neutral position; the segment drive moves its equilibrium radially to
  # R(1 - occlusion target), so it is also the proportional part of the force controller.
  drive_stiffness_n_m: 40.0
  drive_damping_kg_s: 0.15

motility:
  pattern: ppw                       # ppw | table
  speed_m_s: {slow: 0.004, fast: 0.008}
  relaxation_occlusion: -0.20
  contraction_occlusion: 0.60
  # Phase durations of one segment's cycle in units of the segment delay L_segment / speed.
  relax_phase: 0.5                   # 0 -> -0.2
  relaxed_hold_phase: 0.5            # holds -0.2 while the previous segment contracts
  contract_phase: 0.5                # -0.2 -> +0.6
  contracted_hold_phase: 0.0
  slow_relax_phase: 1.0              # +0.6 -> 0, slower than contraction (viscoelastic wall)
  start_s: 0.0                       # wave start after the settling phase
  direction: antegrade               # antegrade (segment 1 -> 10) | retrograde (10 -> 1)
  waves: 1                           # repeated waves ...
  rest_s: 0.0                        # ... with this pause between them
  table_csv: null                    # pattern=table: CSV with columns time_s, segment, occlusion

numerics:
  consistent:
    c0_m_s: 5.0
    density: summation               # summed every step; continuity: the plugin's drift update (docs/engine.md 2)
    viscosity: morris                # physical (laminar) viscosity
    h_over_spacing: 2.0              # kernel support / fluid spacing (2.4 until 2026-12-22:
                                     # docs/engine.md 6e measured 2.0 with the hydrostatic
                                     # subtraction cheaper and more consistent)
    cfl: 0.25                        # dt <= cfl * h / c0 (0.3: the power-law pipe is off by 4-6 %: docs/engine.md 6c)
    # Morris coefficient per fluid, calibrated so the effective viscosity (steady Kolmogorov
    # flow, dcmdt.verification) matches the fluid. Resolution-specific: set in the profiles;
    # null here = calibrate automatically (cached) before the run.
    morris_viscosity_pa_s: null
    morris_effective_pa_s: null      # what the calibrated coefficients give (profiles)
    hydrostatic_initial_density: false
    density_bound: 0.05              # health stop beyond this density deviation
    core_range_over_spacing: 0.0     # fluid-fluid core repulsion below this distance (0 = off;
                                     # measured in docs/engine.md section 7: it removes
                                     # coincident particles, not the clustering)
    # kernel: lucy                   # (unset = lucy) the SPH package's: sph/rhosum's quartic
                                     # density, Lucy's gradient; `wendland`: Wendland's C2 for
                                     # both through the compiled plugin, which does not pair
                                     # particles (docs/engine.md section 7; its Morris
                                     # coefficients: a `wendland:` entry in the tables above,
                                     # else calibrated automatically)
    hydrostatic_subtraction: true    # the pair forces take the pressure less the fluid's
                                     # hydrostatic state at rest below its level, whose gradient
                                     # is applied exactly (the compiled plugin): without it the
                                     # loaded fluid holds a yield stress (docs/engine.md 7, 6e)
    # hydrostatic_level: fixed       # (unset = fixed) the subtraction's level: `fixed`, the
                                     # initial free surface (a trough below it keeps the weight
                                     # of the fluid that left it: a standing wave creeps
                                     # instead of oscillating); `surface`, the fluid's own
                                     # surface along the axis, found at every step (the
                                     # standing wave within 3 % of theory, but the surface's
                                     # weight loads the bulk: a yield stress); `traction`, the
                                     # fixed level while settling, then a weightless fluid whose
                                     # free surface carries its weight as a potential (an
                                     # option, not yet the default: docs/engine.md 7, "The free
                                     # surface's weight as a potential")
    # traction_softness_over_spacing: 3.0   # `traction`: the soft maximum's height scale
    # rest_density: hydrostatic      # (unset = hydrostatic) the subtracted fluid's density at
                                     # rest: `hydrostatic`, compressed by its weight (1-1.5 % at
                                     # the bottom wall at c0 = 5 m/s); `uniform`, rho0 at every
                                     # depth, its density carrying only the pressure beyond the
                                     # hydrostatic state (an option, not yet the default:
                                     # docs/engine.md 7, "A fluid uniform at rest")
    # wall_fill_reach_over_spacing: 0 # (unset = 0, off) the walls fill the fluid's density
                                     # kernel at its first layer and push back with its
                                     # pressure term, their pairs' support rc + this x spacing
                                     # (an option, not yet the default: docs/engine.md 7, "A
                                     # wall that fills the kernel")
  paper:
    c0_m_s: 0.1
    density: summation               # sph/rhosum with h_density
    viscosity: monaghan              # alpha from nu = alpha h c0 / 10 (paper eq. 11)
    h_over_spacing: 4.005            # h_M = 9.42 mm at 2.352 mm spacing
    h_density_over_spacing: 2.003    # h = 4.71 mm
    dt_s: 5.0e-4
    hydrostatic_initial_density: false
    density_bound: 3.0               # c0 = 0.1 m/s compresses the fluid ~2x: reported, not hidden
    core_range_over_spacing: 0.0     # the paper's scheme has none
  wall:
    cutoff_over_ring_spacing: 1.5    # soft repulsion range; blocks the 5 x 6.3 mm membrane gaps
    force_safety: 4.0                # peak wall force / (rho g 2R spacing^2)
    friction_over_viscosity: 1.0     # no-slip drag gamma, in units of the fluid's SPH viscous coupling
    friction_reach_over_spacing: 0.25 # the drag acts up to rc + this x fluid spacing, weight 1
  settle_s: 1.5                      # damped settling (3 stages, damping 1, 0.1, 0.01x) before the wave
  # dt divides the output interval into whole 10 ms drive refreshes (exact resume; docs/engine.md)
  drive_aligned_time_step: true
  # neighbour-list skin / kernel support: cost only (lists are checked every step, rebuilt
  # every ~18 steps at 0.1); 0.1 costs 0.88x of 0.25 per step at quick (docs/engine.md 6a)
  neighbor_skin_over_h: 0.1
  settle_damping_kg_s_per_kg: 200.0  # fix viscous gamma / particle mass during settling

# Model extensions (issue 3; docs/extensions.md): all off by default. Public names for
# `dcmdt simulate --effect NAME=VALUE` are listed in dcmdt/effects.py.
effects:
  rheology:
    model: newtonian                 # newtonian | power_law | cross
    K_pa_s_n: null                   # power law tau = K gd^n; null = the fluid's measured K
    n: null                          # null = the fluid's measured n
    eta_min_pa_s: null               # caps; null = 0.1 x and 10 x the Newtonian fit
    eta_max_pa_s: null
    cross_eta0_pa_s: null            # Cross: eta_inf + (eta0 - eta_inf) / (1 + (lambda gd)^m);
    cross_eta_inf_pa_s: null         #   null eta0/eta_inf = the caps
    cross_lambda_s: 1.0
    cross_m: 0.5
    # numerical representation (dcmdt/rheology.py): viscosity classes (atom types) log-spaced
    # over eta(gd) for gd in shear_rate_range_s, re-assigned every update_every_s from the
    # particle's SPH strain rate smoothed over smoothing_s
    classes: 16
    shear_rate_range_s: [0.01, 100.0]
    update_every_s: 0.05
    smoothing_s: 0.25
  timing_offset_s: 0.0               # wave starts this much later (> 0) or earlier (< 0)
  occlusion_scale: 1.0               # contraction amplitude x factor
  segment_irregularity:              # per-segment contraction amplitude factors
    factors: null                    # explicit list, one per segment, or
    spread: 0.0                      # uniform 1 +- spread (seeded)
    seed: 1
  tilt_deg: 0.0                      # gravity rotated about y; > 0 raises the hepatic flexure
  membrane_stiffness_scale: 1.0      # wall tone: tether and bonds x factor
  fill_error: 0.0                    # actual volume = nominal x (1 + fill_error)
  adaptive_tone: false               # neutral lumen shrunk to the content volume

resolution:
  fluid_spacing_m: 4.0e-3

run:
  speed: slow
  fluid: LOVIS
  fill: 0.6
  numerics: consistent
  duration_s: auto                   # seconds after settling; auto = until the wave has passed
  output_interval_s: 0.25            # fluid state (paper: 0.25 s)
  ovito_interval_s: 1.0
  checkpoint_interval_s: 5.0
  thermo_interval_s: 0.05
  leak_tolerance_particles: 0
  seed: 20220113                    # every random draw of a run (start perturbation, noise)
  initial_jitter_over_spacing: 0.02  # seeded random shift of the fluid lattice (+-, per axis):
                                     # change `seed` for an ensemble of perturbed starts

# The validation workflow (Snakefile; issue 5): the paper's 2^3 full-factorial design.
workflow:
  design:
    speed: [slow, fast]
    fluid: [LOVIS, HIVIS]
    fill: [0.6, 0.8]
  # simulated seconds after settling: the slow wave's 60 s MRI scan; the fast wave has passed
  # all ten segments after 36 s (auto), its scan holds 18 dynamics
  duration_s: {slow: 60.0, fast: auto}
  slices: [2, 6, 10]                 # MRI slices (segment centres), SPEC 2
  response_segment: 6                # the ANOVA's response: bottom-wall shear at this segment
  ranks: 1                           # MPI ranks per simulation (snakemake runs them side by side)
  shear_convention: central          # central (1/2L, correct) | paper (1/L)
  # The synthetic DCM (data_synthetic/): truth runs with what the baseline lacks (SPEC 4).
  truth_effects: ["rheology=power_law", "segment_irregularity=0.05", "timing_offset_s=0.5"]
  # config keys of the truth runs only (`dcmdt simulate --set`): the shear-thinning runs are
  # noisier; quick fast/HIVIS/0.8 spiked to 5.1 % density deviation at step 19474 (9 s) against
  # the 5 % health stop, so the truth runs stop at 6 %
  truth_set: ["numerics.consistent.density_bound=0.06"]
  noise_seed: 2022
  # the measured data sets: <measured_dir>/<condition>/ (e.g. slow_LOVIS_fill0.6), each a
  # measured data set (maps or metrics-only); null = data_synthetic/<profile>/
  measured_dir: null
  resources:
    simulate: {mem_mb: 2000, runtime_min: 120}
    analysis: {mem_mb: 2000, runtime_min: 20}
# Discrepancy discovery (dcmdt discover; issue 6, docs/discovery.md).
discovery:
  # simulated seconds after settling of every discovery run (signatures, calibration): the
  # measurement's dynamics up to this time are used; null = the measurement's whole scan
  duration_s: 20.0
  # candidate library: probe magnitude of each signature run (within the bounds: checked at
  # load) and the bounds of the parameter
  # (rheology: theta = 1 - n of a power law through the Newtonian viscosity at
  # rheology_reference_shear_s; occlusion_scale, membrane_stiffness_scale: theta = scale - 1;
  # segment_irregularity: +theta on odd-numbered, -theta on even-numbered segments)
  candidates:
    rheology: {probe: 0.7, bounds: [0.0, 0.8]}
    timing_offset_s: {probe: 0.5, bounds: [-3.0, 3.0]}
    occlusion_scale: {probe: 0.25, bounds: [-0.5, 0.3]}   # 0.6 x 1.31 leaked (measured)
    segment_irregularity: {probe: 0.2, bounds: [-0.3, 0.3]}
    tilt_deg: {probe: 5.0, bounds: [-20.0, 20.0]}
    membrane_stiffness_scale: {probe: 3.0, bounds: [-0.8, 4.0]}
    fill_error: {probe: 0.1, bounds: [-0.4, 0.4]}
    mri_background_offset: {probe: 0.1, bounds: [-1.5, 1.5]}
  # NaCMC's measured power laws cross their Newtonian fits at ~27 1/s (LOVIS 27.5, HIVIS 26.9)
  rheology_reference_shear_s: 27.0
  # selection: a candidate is named when it lowers BIC by at least this much (strong evidence;
  # x SNR / (SNR - 1) for a simulated signature of signal-to-noise SNR)
  bic_threshold: 10.0
  # a simulated signature must exceed the twin's run-to-run noise this many times (per
  # observation, in sigma^2) to be named; weaker ones are reported as unresolved
  signature_snr_min: 1.5
  # two candidates whose chi2 differ by less than this are reported as confounded
  confound_chi2: 4.0
  # model-form variance floor: sigma^2 of each observable >= (floor_fraction x its rms)^2
  floor_fraction: 0.02
  # the replicate's squared difference is averaged over this many neighbouring dynamics
  noise_window_dynamics: 5
  # real-simulator calibration runs after the linear estimate: 1 (the estimate), 2 (and the
  # parabola's minimum), 3 (and a bracketing run where the points lie far apart)
  calibration_runs: 2
  # replicate baselines (no effect, seeds seed + seed_offset_replicate + 0, 1, ...): with the
  # baseline they measure the twin's run-to-run spread (sigma, the noise floor); the selection's
  # residual is taken against their mean. One replicate gave floors a factor 3 apart between
  # engine states (docs/discovery.md)
  replicates: 3
  seed_offset_replicate: 1
  # a simulated signature whose signal-to-noise is below signature_snr_refine gets probe runs at
  # this many seeds, each paired with the no-effect run of its seed (the baseline, then the
  # first replicates): its noise averages down; the selection's residual is then taken
  # against the other replicates only (at most `replicates`)
  signature_seeds: 2
  signature_snr_refine: 3.0

# The 2D partially filled channel (issue 7; Alexiadis et al., the second paper; docs/channel.md).
# 2D: masses and forces per metre of depth. Deviations from the paper's appendix A5 are marked.
channel:
  geometry:
    pockets: 10                      # N + 1 (paper)
    pocket_length_m: 0.02            # b (paper)
    pocket_depth_m: 0.004            # ours: below the sweep's lowest level (0.46 cm)
    fluid_spacing_m: 1.0e-3          # paper 2.5e-4 (16x fewer particles; docs/channel.md)
    membrane_spacing_m: 1.0e-3
    wall_height_m: 0.06              # the closed wall left of pocket 0 (the fast waves splash 3 cm)
  physics:
    rho0_kg_m3: 1000.0               # paper
    c0_m_s: 5.0                      # paper 1.0 compresses the fluid ~8 % under gravity (SPEC 5)
    h_over_spacing: 2.4              # kernel support / spacing (the 3D twin's until 2026-12-22; paper h = spacing)
    cfl: 0.25
    gravity_m_s2: 9.81
    bond_eps_j: 1.0e-2               # paper k_b 1e-4 J leaks at 1 mm spacing (measured)
    bond_rmax_over_r0: 1.8           # paper r_max / r0
    angle_k_j: 8.0e-5                # paper k_a
    repulsion_k_j: null              # paper K 1e-10 J; null = sized to hold the fluid column
    repulsion_safety: 10.0           # x the column's pressure; 4 let V_w 20 cm/s through (measured)
    repulsion_range_over_spacing: 1.5  # paper r* = spacing
    wall_sph_mass_fraction: 0.35
    tether_n_m: 400.0                # ours: holds the pockets' shape under the fluid
    membrane_damping_kg_s: 1.3       # the tether's critical damping
    settle_s: 0.3
    settle_damping_per_s: 200.0
    push_force_per_uplift_n_m: 530.0 # measured: 5.0 N lifted a pocket's centre 9.4 mm
  run:
    nu_m2_s: 1.0e-4
    level_m: 0.0081                  # L (paper levels 0.46, 0.81, 1.11, 1.57 cm)
    uplift_m: 0.01                   # h (paper ~1 cm, 0.88-1.16)
    wave_speed_m_s: 0.1              # V_w (paper 4.3-26.1 cm/s)
    wave: old                        # old: Table 1; new: Table 3
    waves: 10                        # paper: 10 per run
    output_interval_s: 0.05
    tracer_pockets: [0]              # pocket 0 (and 5: the paper's red particles)
    tracer_nu_m2_s: null             # tracers' own viscosity (paper: 1e-6 in a 500e-6 fluid)
    density_bound: 0.5               # the most compressed particle: squeezes at the weir as the
                                     # last pocket lifts reach 0.25 (measured, nu 3e-5)
    compressed_fraction_bound: 0.05  # fluid compressed by > 5 %: a drift (hydrostatic: 0.3 %)
    seed: 1
  # `snakemake --cores 2 channel`: every run of the sweep (each a set of channel.run keys over
  # the run above; `grid` adds the cartesian product of its lists), channel_metrics.json over
  # them and the report's channel section. The default is a reduced sweep that spans Re ~ 0.1-1
  # on 2 cores in <= 30 min (docs/channel.md); the paper's 104 runs are the `paper` profile's.
  sweep:
    waves: 6                         # paper 10; 6 is the fewest the u_F window search reads
    tracer_pockets: [0, 5]           # the paper's white and red particles
    runs:
      - {}                                            # nu 1e-4, L 0.81 cm, V_w 10 cm/s, old wave
      - {nu_m2_s: 3.0e-5}
      - {nu_m2_s: 2.0e-5}
      - {nu_m2_s: 3.0e-4}
      - {nu_m2_s: 5.0e-4}                             # the paper's matched case (Figure 13a)
      - {nu_m2_s: 5.0e-4, tracer_nu_m2_s: 1.0e-5}     # mismatch (paper 1e-6: unstable here)
      - {level_m: 0.0111}
      - {level_m: 0.0046}
      - {wave_speed_m_s: 0.2}                         # (at nu 3e-5 fluid leaves the channel in
                                                      # the first wave: measured)
      - {wave: new}                                   # Table 3 (Figure 11; at nu 3e-5 it pushes
                                                      # the membrane 1.5 cm down and leaks: measured)
    grid: null
    ranks: 1                         # MPI ranks per run (the runs go side by side)
    resources: {mem_mb: 1000, runtime_min: 30}
