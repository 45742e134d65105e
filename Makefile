# The project's verbs. Every target creates the virtual environment it needs (.venv) on first use.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
DEMO_OUT ?= out/demo
PYTEST_ARGS ?=

.PHONY: all venv generate check-generated controller test test-fast demo bench docs mutants mutants-c mutants-py clean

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

## the standalone C99 controller library of each painting model (generated/controller/<arm>/vgc.c, no
## Python needed): build/controller/<arm>/{vgc.h, libvgc.a, libvgc.so} (docs/CONTROLLER.md)
CC ?= cc
CONTROLLER_CFLAGS := -std=c99 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off
CONTROLLER_ARMS := $(notdir $(wildcard generated/controller/*))
CONTROLLER_OUT ?= build/controller

controller:
	@for arm in $(CONTROLLER_ARMS); do \
	  out=$(CONTROLLER_OUT)/$$arm; mkdir -p $$out && \
	  $(CC) $(CONTROLLER_CFLAGS) -c generated/controller/$$arm/vgc.c -o $$out/vgc.o && \
	  ar rcs $$out/libvgc.a $$out/vgc.o && \
	  $(CC) $(CONTROLLER_CFLAGS) -fPIC -shared generated/controller/$$arm/vgc.c -o $$out/libvgc.so -lm && \
	  cp generated/controller/$$arm/vgc.h $$out/ && rm $$out/vgc.o && echo "$$out: vgc.h libvgc.a libvgc.so"; \
	done

## the test suite (slow cases included; deselect them with PYTEST_ARGS='-m "not slow"')
test: $(STAMP)
	$(PY) -m pytest -n 2 $(PYTEST_ARGS)

## the main job: regenerate, simulate the thesis's runs, write the report, plots and outputs table
demo: $(STAMP) generate
	$(PY) -m vangogh_codegen.cli reproduce --out $(DEMO_OUT)
	$(PY) -m vangogh_codegen.cli paint examples/sunflower.toml --out $(DEMO_OUT)/painting --report $(DEMO_OUT)/REPORT.md

## the API reference from the docstrings (Sphinx autodoc) into docs/_build/html; warnings are errors
docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -q -b html docs/api docs/_build/html

## benchmarks (times and ratios measured side by side in one run)
bench: $(STAMP)
	$(PY) benchmarks/bench.py
	$(PY) benchmarks/bench_painting.py

## mutation testing on a scratch copy: the curated C and physics mutants, then mutmut over the Python
## modules (MUTANTS_PATHS; the default is the units, outputs and deviations modules and painting.py,
## which takes hours: give fewer paths for a quick look). The score: README "How it is checked".
MUTANTS_PATHS ?= vangogh_codegen/units.py vangogh_codegen/results/outputs.py vangogh_codegen/studies/thesis/deviations.py vangogh_codegen/symbolic/painting.py
MUTANTS_STAMP := $(VENV)/.mutants-stamp

$(MUTANTS_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e ".[test,bench,distributed,mutants]"
	@touch $(MUTANTS_STAMP)

mutants: mutants-c mutants-py

mutants-c: $(STAMP)
	$(PY) tools/mutants.py c

mutants-py: $(MUTANTS_STAMP)
	PATH="$(abspath $(VENV))/bin:$$PATH" $(PY) tools/mutants.py py --paths $(MUTANTS_PATHS)

clean:
	rm -rf $(VENV) out build .pytest_cache docs/_build
