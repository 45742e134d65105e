# The project's verbs. Every target creates the virtual environment it needs (.venv) on first use.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
DEMO_OUT ?= out/demo
PYTEST_ARGS ?=

.PHONY: all venv generate check-generated test test-fast demo bench docs clean

all: test

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,bench,distributed,docs]"
	@touch $(STAMP)

venv: $(STAMP)

## regenerate generated/ from the symbolic model
generate: $(STAMP)
	$(PY) -m vangogh_codegen.cli generate

## fail with a unified diff when generated/ is stale
check-generated: $(STAMP)
	$(PY) -m vangogh_codegen.cli generate --check

## the test suite (slow cases included; deselect them with PYTEST_ARGS='-m "not slow"')
test: $(STAMP)
	$(PY) -m pytest -n 2 $(PYTEST_ARGS)

## the main job: regenerate, simulate the thesis's runs, write the report, plots and outputs table
demo: $(STAMP) generate
	$(PY) -m vangogh_codegen.cli reproduce --out $(DEMO_OUT)

## the API reference from the docstrings (Sphinx autodoc) into docs/_build/html; warnings are errors
docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -q -b html docs/api docs/_build/html

## benchmarks (times and ratios measured side by side in one run)
bench: $(STAMP)
	$(PY) benchmarks/bench.py

clean:
	rm -rf $(VENV) out .pytest_cache docs/_build
