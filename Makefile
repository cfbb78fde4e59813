# twolink-book: `make book` builds the whole book, `make test` runs every test.
# Both set everything up first (a .venv with pinned dependencies, offline web assets).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# The URL an adopter publishes the book's repository under (turns on repository, Binder and Colab buttons).
REPO_URL ?=
export TWOLINK_REPO_URL := $(REPO_URL)

.PHONY: help setup assets book lab test lint format strip bench clean

help:
	@echo "make book   - set up and build the whole book into _build/html"
	@echo "make test   - set up and run every test (lint, unit, doctest, notebooks, browser)"
	@echo "make lab    - JupyterLab on the notebooks"
	@echo "make bench  - speed benchmarks (ratios against a baseline measured in the same run)"
	@echo "make strip  - strip notebook outputs except the small checked ones"

$(STAMP): pyproject.toml requirements/constraints.txt
	@$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "python3 >= 3.11 is required"'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c requirements/constraints.txt -e ".[book,lab,test]"
	touch $@

setup: $(STAMP) assets

assets: $(STAMP)
	@$(PY) tools/offline_assets.py

book: setup
	$(PY) tools/build_book.py

lab: setup
	$(VENV)/bin/jupyter lab notebooks

lint: $(STAMP)
	$(VENV)/bin/ruff check twolink tests tools benchmarks notebooks
	$(VENV)/bin/ruff format --check twolink tests tools benchmarks notebooks

format: $(STAMP)
	$(VENV)/bin/ruff check --fix twolink tests tools benchmarks notebooks
	$(VENV)/bin/ruff format twolink tests tools benchmarks notebooks

strip: $(STAMP)
	$(PY) tools/strip_outputs.py notebooks/*.ipynb

test: book lint
	$(PY) -m pytest -n 2 --dist loadfile --nbval-lax -q

bench: setup
	$(PY) benchmarks/run.py

clean:
	rm -rf _build _assets/site
