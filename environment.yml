# Conda route: `conda env create -f environment.yml && conda activate twolink-book && pip install -e . --no-deps`
# Keep in step with pyproject.toml (tests/test_packaging.py checks that both list the same packages).
name: twolink-book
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
  - ipykernel
  - nbgrader
  - pypdf
  - jupyterlab
  - pytest
  - pytest-xdist
  - nbval
  - hypothesis
  - ruff
  - nbqa
  - nbstripout
  - pre-commit
  - pinocchio  # pip: pin
  - mujoco
  - control
  - nodejs
  - pip
  - pip:
      - jupyter-book==1.0.4.post1
      - playwright
