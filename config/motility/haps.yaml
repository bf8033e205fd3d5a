# HAPS-like wave: a high-amplitude propagating contraction. In the human colon HAPS are the
# strongest, fastest propagating contractions; here: 85 % occlusion, no pre-relaxation hold,
# a short hold at peak, at the wave speed chosen with --speed (e.g. --speed 1.0 for 1 cm/s).
motility:
  contraction_occlusion: 0.85
  relaxed_hold_phase: 0.0
  contracted_hold_phase: 0.25
