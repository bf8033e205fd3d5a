# The paper's resolution (fluid spacing from its particle mass, 1.324e-5 kg / 1017 kg m-3).
resolution:
  fluid_spacing_m: 2.352e-3
run:
  numerics: paper
