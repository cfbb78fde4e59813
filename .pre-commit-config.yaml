# pre-commit install   (then every commit strips notebook outputs and runs ruff)
repos:
  - repo: local
    hooks:
      - id: strip-notebook-outputs
        name: strip notebook outputs (keep the small checked text outputs)
        entry: python tools/strip_outputs.py
        language: system
        files: ^notebooks/.*\.ipynb$
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types_or: [python, jupyter]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types_or: [python, jupyter]
