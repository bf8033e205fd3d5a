# Default of `snakemake --cores 2`: coarse particles, consistent numerics.
resolution:
  fluid_spacing_m: 4.0e-3
