# What Binder (repo2docker) installs for a launched chapter: the package's runtime dependencies and JupyterLab.
# repo2docker reads binder/ before the repository root, so the heavier root environment.yml (book build, tests)
# is not installed on Binder. postBuild then installs twolink itself from the repository.
name: twolink-binder
channels:
  - conda-forge
dependencies:
  - python=3.11
  - numpy
  - scipy
  - sympy
  - matplotlib
  - ipywidgets
  - numba
  - jupyterlab
  - pip
