# The software every rule uses: dcmdt with its pinned dependencies (pyproject.toml), installed
# from this repository. Only for `snakemake --sdm conda`; the README's commands use the venv.
channels: [conda-forge]
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
