$schema: "https://json-schema.org/draft/2020-12/schema"
description: dcmdt configuration (config/config.yaml merged with a profile)
type: object
additionalProperties: false
required: [geometry, fluid, membrane, motility, numerics, effects, resolution, run]
definitions:
  candidate:
    type: object
    additionalProperties: false
    required: [probe, bounds]
    properties:
      probe: {type: number, not: {const: 0}}
      bounds: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  resources:
    type: object
    additionalProperties: false
    required: [mem_mb, runtime_min]
    properties:
      mem_mb: {type: integer, minimum: 100}
      runtime_min: {type: integer, minimum: 1}
  positive: {type: number, exclusiveMinimum: 0}
  nonneg: {type: number, minimum: 0}
  per_fluid:
    type: object
    additionalProperties: false
    required: [LOVIS, HIVIS]
    properties:
      LOVIS: {type: number, exclusiveMinimum: 0}
      HIVIS: {type: number, exclusiveMinimum: 0}
  # a calibrated table: per fluid (Lucy's kernel), and/or per kernel and fluid
  per_fluid_or_kernel:
    oneOf:
      - {type: "null"}
      - type: object
        additionalProperties: false
        minProperties: 1
        dependentRequired: {LOVIS: [HIVIS], HIVIS: [LOVIS]}
        properties:
          LOVIS: {type: number, exclusiveMinimum: 0}
          HIVIS: {type: number, exclusiveMinimum: 0}
          lucy: {$ref: "#/definitions/per_fluid"}
          wendland: {$ref: "#/definitions/per_fluid"}
          continuity: {$ref: "#/definitions/per_fluid"}
  numerics_set:
    type: object
    additionalProperties: false
    required: [c0_m_s, density, viscosity, h_over_spacing, hydrostatic_initial_density, density_bound]
    properties:
      c0_m_s: {type: number, exclusiveMinimum: 0}
      density: {enum: [continuity, summation]}
      viscosity: {enum: [morris, monaghan]}
      h_over_spacing: {type: number, minimum: 1.2, maximum: 6}
      h_density_over_spacing: {type: number, minimum: 1.2, maximum: 6}
      cfl: {type: number, exclusiveMinimum: 0, maximum: 0.5}
      dt_s: {type: number, exclusiveMinimum: 0, maximum: 0.01}
      hydrostatic_initial_density: {type: boolean}
      morris_viscosity_pa_s: {$ref: "#/definitions/per_fluid_or_kernel"}
      morris_effective_pa_s: {$ref: "#/definitions/per_fluid_or_kernel"}
      density_bound: {type: number, exclusiveMinimum: 0}
      core_range_over_spacing: {type: number, minimum: 0, maximum: 0.9}
      hydrostatic_subtraction: {type: boolean}
      hydrostatic_level: {enum: [fixed, surface, traction]}
      traction_softness_over_spacing: {type: number, exclusiveMinimum: 0, maximum: 10}
      rest_density: {enum: [hydrostatic, uniform]}
      wall_fill_reach_over_spacing: {type: number, minimum: 0, maximum: 3}
      kernel: {enum: [lucy, wendland]}
properties:
  geometry:
    type: object
    additionalProperties: false
    properties:
      lumen_radius_m: {$ref: "#/definitions/positive"}
      segments: {type: integer, minimum: 1, maximum: 30}
      rings_per_segment: {type: integer, minimum: 1}
      particles_per_ring: {type: integer, minimum: 6}
      ring_spacing_m: {$ref: "#/definitions/positive"}
      rings_total: {type: integer, minimum: 2}
      fixed_row_indices: {type: array, items: {type: integer, minimum: 0}}
      fixed_row_angle_deg: {type: number}
      flexure_weir_top_over_R: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 1}
      rigid_wall_spacing_m: {$ref: "#/definitions/positive"}
  fluid:
    type: object
    additionalProperties: false
    properties:
      rho_kg_m3: {$ref: "#/definitions/per_fluid"}
      viscosity_pa_s: {$ref: "#/definitions/per_fluid"}
      power_law_K_pa_s_n: {$ref: "#/definitions/per_fluid"}
      power_law_n: {$ref: "#/definitions/per_fluid"}
      volume_ml_by_fill:
        type: object
        additionalProperties: {type: number, exclusiveMinimum: 0}
      gravity_m_s2: {$ref: "#/definitions/nonneg"}
  membrane:
    type: object
    additionalProperties: false
    properties:
      particle_mass_kg: {$ref: "#/definitions/positive"}
      k_bond_n_m: {$ref: "#/definitions/nonneg"}
      damping_kg_s: {$ref: "#/definitions/nonneg"}
      drive_stiffness_n_m: {$ref: "#/definitions/positive"}
      drive_damping_kg_s: {$ref: "#/definitions/nonneg"}
  motility:
    type: object
    additionalProperties: false
    properties:
      pattern: {enum: [ppw, table]}
      speed_m_s:
        type: object
        additionalProperties: {type: number, exclusiveMinimum: 0}
        minProperties: 1
      relaxation_occlusion: {type: number, minimum: -0.9, maximum: 0}
      contraction_occlusion: {type: number, minimum: 0, maximum: 0.95}
      relax_phase: {$ref: "#/definitions/positive"}
      relaxed_hold_phase: {$ref: "#/definitions/nonneg"}
      contract_phase: {$ref: "#/definitions/positive"}
      contracted_hold_phase: {$ref: "#/definitions/nonneg"}
      slow_relax_phase: {$ref: "#/definitions/positive"}
      start_s: {$ref: "#/definitions/nonneg"}
      direction: {enum: [antegrade, retrograde]}
      waves: {type: integer, minimum: 1, maximum: 20}
      rest_s: {$ref: "#/definitions/nonneg"}
      table_csv: {type: [string, "null"]}
  numerics:
    type: object
    additionalProperties: false
    required: [consistent, paper, wall, settle_s, settle_damping_kg_s_per_kg]
    properties:
      consistent: {$ref: "#/definitions/numerics_set"}
      paper: {$ref: "#/definitions/numerics_set"}
      wall:
        type: object
        additionalProperties: false
        properties:
          cutoff_over_ring_spacing: {type: number, minimum: 0.3, maximum: 2}
          force_safety: {$ref: "#/definitions/positive"}
          friction_over_viscosity: {$ref: "#/definitions/nonneg"}
          friction_reach_over_spacing: {type: number, minimum: 0, maximum: 2}
      settle_s: {$ref: "#/definitions/nonneg"}
      drive_aligned_time_step: {type: boolean}
      neighbor_skin_over_h: {type: number, exclusiveMinimum: 0, maximum: 1}
      settle_damping_kg_s_per_kg: {$ref: "#/definitions/nonneg"}
  effects:
    type: object
    additionalProperties: false
    required: [rheology, timing_offset_s, occlusion_scale, segment_irregularity, tilt_deg,
               membrane_stiffness_scale, fill_error, adaptive_tone]
    properties:
      rheology:
        type: object
        additionalProperties: false
        properties:
          model: {enum: [newtonian, power_law, cross]}
          K_pa_s_n: {oneOf: [{type: "null"}, {type: number, exclusiveMinimum: 0}]}
          n: {oneOf: [{type: "null"}, {type: number, exclusiveMinimum: 0, maximum: 2}]}
          eta_min_pa_s: {oneOf: [{type: "null"}, {type: number, exclusiveMinimum: 0}]}
          eta_max_pa_s: {oneOf: [{type: "null"}, {type: number, exclusiveMinimum: 0}]}
          cross_eta0_pa_s: {oneOf: [{type: "null"}, {type: number, exclusiveMinimum: 0}]}
          cross_eta_inf_pa_s: {oneOf: [{type: "null"}, {type: number, minimum: 0}]}
          cross_lambda_s: {type: number, exclusiveMinimum: 0}
          cross_m: {type: number, exclusiveMinimum: 0}
          classes: {type: integer, minimum: 2, maximum: 40}
          shear_rate_range_s:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
          update_every_s: {type: number, exclusiveMinimum: 0, maximum: 1}
          smoothing_s: {type: number, exclusiveMinimum: 0, maximum: 10}
      timing_offset_s: {type: number, minimum: -60, maximum: 60}
      occlusion_scale: {type: number, exclusiveMinimum: 0, maximum: 1.5}
      segment_irregularity:
        type: object
        additionalProperties: false
        properties:
          factors:
            oneOf:
              - {type: "null"}
              - {type: array, items: {type: number, exclusiveMinimum: 0}}
          spread: {type: number, minimum: 0, exclusiveMaximum: 0.5}
          seed: {type: integer, minimum: 0}
      tilt_deg: {type: number, minimum: -90, maximum: 90}
      membrane_stiffness_scale: {type: number, exclusiveMinimum: 0, maximum: 100}
      fill_error: {type: number, exclusiveMinimum: -0.5, exclusiveMaximum: 0.5}
      adaptive_tone: {type: boolean}
  resolution:
    type: object
    additionalProperties: false
    properties:
      fluid_spacing_m: {type: number, minimum: 1.0e-3, maximum: 1.0e-2}
  run:
    type: object
    additionalProperties: false
    properties:
      speed: {type: string}
      fluid: {enum: [LOVIS, HIVIS]}
      fill: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      numerics: {enum: [consistent, paper]}
      duration_s:
        oneOf:
          - {type: number, exclusiveMinimum: 0}
          - {const: auto}
      output_interval_s: {$ref: "#/definitions/positive"}
      ovito_interval_s: {$ref: "#/definitions/positive"}
      checkpoint_interval_s: {$ref: "#/definitions/positive"}
      thermo_interval_s: {$ref: "#/definitions/positive"}
      leak_tolerance_particles: {type: integer, minimum: 0}
      seed: {type: integer, minimum: 0}
      initial_jitter_over_spacing: {type: number, minimum: 0, maximum: 0.2}
  profile: {enum: [test, quick, paper]}
  discovery:
    type: object
    additionalProperties: false
    required: [duration_s, candidates, rheology_reference_shear_s, bic_threshold, confound_chi2,
               floor_fraction, noise_window_dynamics, signature_snr_min, calibration_runs,
               replicates, seed_offset_replicate, signature_seeds, signature_snr_refine]
    properties:
      duration_s: {oneOf: [{type: number, exclusiveMinimum: 0}, {type: "null"}]}
      candidates:
        type: object
        additionalProperties: false
        required: [rheology, timing_offset_s, occlusion_scale, segment_irregularity, tilt_deg,
                   membrane_stiffness_scale, fill_error, mri_background_offset]
        properties:
          rheology: {$ref: "#/definitions/candidate"}
          timing_offset_s: {$ref: "#/definitions/candidate"}
          occlusion_scale: {$ref: "#/definitions/candidate"}
          segment_irregularity: {$ref: "#/definitions/candidate"}
          tilt_deg: {$ref: "#/definitions/candidate"}
          membrane_stiffness_scale: {$ref: "#/definitions/candidate"}
          fill_error: {$ref: "#/definitions/candidate"}
          mri_background_offset: {$ref: "#/definitions/candidate"}
      rheology_reference_shear_s: {type: number, exclusiveMinimum: 0}
      bic_threshold: {type: number, minimum: 0}
      confound_chi2: {type: number, minimum: 0}
      floor_fraction: {type: number, minimum: 0, maximum: 1}
      noise_window_dynamics: {type: integer, minimum: 1}
      signature_snr_min: {type: number, minimum: 0}
      calibration_runs: {type: integer, minimum: 1, maximum: 3}
      replicates: {type: integer, minimum: 1, maximum: 16}
      seed_offset_replicate: {type: integer, minimum: 1}
      signature_seeds: {type: integer, minimum: 1, maximum: 16}
      signature_snr_refine: {type: number, minimum: 0}
  channel:
    type: object
    additionalProperties: false
    required: [geometry, physics, run, sweep]
    properties:
      geometry:
        type: object
        additionalProperties: false
        required: [pockets, pocket_length_m, pocket_depth_m, fluid_spacing_m, membrane_spacing_m,
                   wall_height_m]
        properties:
          pockets: {type: integer, minimum: 2}
          pocket_length_m: {type: number, exclusiveMinimum: 0}
          pocket_depth_m: {type: number, exclusiveMinimum: 0}
          fluid_spacing_m: {type: number, exclusiveMinimum: 0}
          membrane_spacing_m: {type: number, exclusiveMinimum: 0}
          wall_height_m: {type: number, exclusiveMinimum: 0}
      physics:
        type: object
        additionalProperties: false
        required: [rho0_kg_m3, c0_m_s, h_over_spacing, cfl, gravity_m_s2, bond_eps_j,
                   bond_rmax_over_r0, angle_k_j, repulsion_k_j, repulsion_safety,
                   repulsion_range_over_spacing, wall_sph_mass_fraction, tether_n_m,
                   membrane_damping_kg_s, settle_s, settle_damping_per_s,
                   push_force_per_uplift_n_m]
        properties:
          rho0_kg_m3: {type: number, exclusiveMinimum: 0}
          c0_m_s: {type: number, exclusiveMinimum: 0}
          h_over_spacing: {type: number, exclusiveMinimum: 1}
          cfl: {type: number, exclusiveMinimum: 0, maximum: 1}
          gravity_m_s2: {type: number, minimum: 0}
          bond_eps_j: {type: number, exclusiveMinimum: 0}
          bond_rmax_over_r0: {type: number, exclusiveMinimum: 0}
          angle_k_j: {type: number, minimum: 0}
          repulsion_k_j: {oneOf: [{type: number, exclusiveMinimum: 0}, {type: "null"}]}
          repulsion_safety: {type: number, exclusiveMinimum: 0}
          repulsion_range_over_spacing: {type: number, exclusiveMinimum: 0}
          wall_sph_mass_fraction: {type: number, minimum: 0, maximum: 1}
          tether_n_m: {type: number, minimum: 0}
          membrane_damping_kg_s: {type: number, minimum: 0}
          settle_s: {type: number, minimum: 0}
          settle_damping_per_s: {type: number, minimum: 0}
          push_force_per_uplift_n_m: {type: number, exclusiveMinimum: 0}
      run:
        type: object
        additionalProperties: false
        required: [nu_m2_s, level_m, uplift_m, wave_speed_m_s, wave, waves, output_interval_s,
                   tracer_pockets, tracer_nu_m2_s, density_bound, compressed_fraction_bound,
                   seed]
        properties:
          nu_m2_s: {type: number, exclusiveMinimum: 0}
          level_m: {type: number, exclusiveMinimum: 0}
          uplift_m: {type: number, exclusiveMinimum: 0}
          wave_speed_m_s: {type: number, exclusiveMinimum: 0}
          wave: {enum: [old, new]}
          waves: {type: number, exclusiveMinimum: 0}
          output_interval_s: {type: number, exclusiveMinimum: 0}
          tracer_pockets:
            type: array
            minItems: 1
            maxItems: 2
            uniqueItems: true
            items: {type: integer, minimum: 0}
          tracer_nu_m2_s: {oneOf: [{type: number, exclusiveMinimum: 0}, {type: "null"}]}
          density_bound: {type: number, exclusiveMinimum: 0}
          compressed_fraction_bound: {type: number, exclusiveMinimum: 0, maximum: 1}
          seed: {type: integer}
      sweep:
        type: object
        additionalProperties: false
        required: [waves, tracer_pockets, runs, grid, ranks, resources]
        properties:
          waves: {type: number, exclusiveMinimum: 0}
          tracer_pockets:
            type: array
            minItems: 1
            maxItems: 2
            uniqueItems: true
            items: {type: integer, minimum: 0}
          runs:
            type: array
            items:
              type: object
              additionalProperties: false
              properties:
                nu_m2_s: {type: number, exclusiveMinimum: 0}
                level_m: {type: number, exclusiveMinimum: 0}
                uplift_m: {type: number, exclusiveMinimum: 0}
                wave_speed_m_s: {type: number, exclusiveMinimum: 0}
                wave: {enum: [old, new]}
                tracer_nu_m2_s: {oneOf: [{type: number, exclusiveMinimum: 0}, {type: "null"}]}
          grid:
            oneOf:
              - {type: "null"}
              - type: object
                additionalProperties: false
                properties:
                  nu_m2_s: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
                  level_m: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
                  uplift_m: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
                  wave_speed_m_s: {type: array, minItems: 1,
                                   items: {type: number, exclusiveMinimum: 0}}
                  wave: {type: array, minItems: 1, items: {enum: [old, new]}}
          ranks: {type: integer, minimum: 1}
          resources:
            type: object
            additionalProperties: false
            required: [mem_mb, runtime_min]
            properties:
              mem_mb: {type: integer, minimum: 1}
              runtime_min: {type: integer, minimum: 1}
  workflow:
    type: object
    additionalProperties: false
    required: [design, duration_s, slices, response_segment, ranks, shear_convention,
               truth_effects, noise_seed, measured_dir, resources]
    properties:
      design:
        type: object
        additionalProperties: false
        required: [speed, fluid, fill]
        properties:
          speed: {type: array, items: {enum: [slow, fast]}, minItems: 2, maxItems: 2, uniqueItems: true}
          fluid: {type: array, items: {enum: [LOVIS, HIVIS]}, minItems: 2, maxItems: 2, uniqueItems: true}
          fill:
            type: array
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
            minItems: 2
            maxItems: 2
            uniqueItems: true
      duration_s:
        type: object
        additionalProperties: false
        required: [slow, fast]
        properties:
          slow: {oneOf: [{type: number, exclusiveMinimum: 0}, {const: auto}]}
          fast: {oneOf: [{type: number, exclusiveMinimum: 0}, {const: auto}]}
      slices:
        type: array
        items: {type: integer, minimum: 1, maximum: 30}
        minItems: 1
        uniqueItems: true
      response_segment: {type: integer, minimum: 1, maximum: 30}
      ranks: {type: integer, minimum: 1, maximum: 1024}
      shear_convention: {enum: [central, paper]}
      truth_effects: {type: array, items: {type: string, pattern: "^[a-z_.A-Z]+=.+$"}}
      truth_set: {type: array, items: {type: string, pattern: "^[a-z_.A-Z0-9]+=.+$"}}
      noise_seed: {type: integer, minimum: 0}
      measured_dir: {oneOf: [{type: string, minLength: 1}, {type: "null"}]}
      resources:
        type: object
        additionalProperties: false
        properties:
          simulate: {$ref: "#/definitions/resources"}
          analysis: {$ref: "#/definitions/resources"}
