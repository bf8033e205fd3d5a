# Three antegrade waves with a 20 s rest between them (run.duration_s auto covers all three).
motility:
  waves: 3
  rest_s: 20.0
