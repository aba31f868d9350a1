# OpenEV-ThermoSciML — every result behind one target.  `make help` lists the targets.
SHELL := /bin/bash
.DEFAULT_GOAL := help

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
UV_VERSION := 0.13.14
JOBS   ?= $(shell nproc)
# where the closed-loop runs execute: BACKEND=loky (local processes) or BACKEND=dask with
# SCHEDULER=tcp://host:8786 (a Dask cluster; without SCHEDULER a local cluster of JOBS workers)
BACKEND ?= loky
SCHEDULER ?=
RUN_BACKEND := --backend $(BACKEND)$(if $(SCHEDULER), --scheduler $(SCHEDULER))
# one rule for JOBS everywhere (openev.experiments.runner.resolve_jobs says the same): a positive integer
ifeq ($(shell [ "$(JOBS)" -ge 1 ] 2>/dev/null && echo ok),)
$(error JOBS must be a positive integer (the number of parallel workers), got '$(JOBS)'; unset it to use every core)
endif
export JOBS
export MPLBACKEND := Agg
# one BLAS thread per process: the experiments parallelise over runs instead
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MKL_NUM_THREADS := 1

.PHONY: help setup lock data test unit integration lint gates energyplus bench reproduce verify notebooks experiments design fmu paper latex docs clean

help:  ## list the targets
	@grep -E '^[a-zA-Z_%./-]+:.*## ' $(MAKEFILE_LIST) | \
	  awk 'BEGIN {FS = ":.*## "} {printf "  make %-12s %s\n", $$1, $$2}'

PIP_QUIET := 2> >(grep -v 'is ignored: it is neither a file nor a directory' >&2)

$(STAMP): environment.lock pyproject.toml
	@echo "==> creating $(VENV) from environment.lock with $(PYTHON)"
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), "Python 3.11 is required, found " + sys.version' 
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@echo "==> installing the $$(grep -c '^[a-z0-9]' environment.lock) pinned packages of environment.lock (hash-checked; pip's progress follows)"
	$(PY) -m pip install --progress-bar off --disable-pip-version-check --require-hashes --no-deps -r environment.lock $(PIP_QUIET) \
	  | grep -E '^(Collecting|Installing|Successfully)' --line-buffered | sed -e 's/^/    /'; test $${PIPESTATUS[0]} -eq 0
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e . $(PIP_QUIET)
	$(PY) -m pip check
	touch $@

setup: $(STAMP)  ## create .venv and install exactly environment.lock (hash-checked) + openev editable

lock:  ## regenerate environment.lock from the ranges in pyproject.toml (uv pip compile)
	test -x .venv-lock/bin/uv || ($(PYTHON) -m venv .venv-lock && .venv-lock/bin/pip install --quiet uv==$(UV_VERSION))
	.venv-lock/bin/uv pip compile pyproject.toml --extra build --extra docs --extra cluster --generate-hashes \
	  --python-version 3.11 --python-platform x86_64-manylinux_2_35 \
	  --no-header --output-file environment.lock
	@echo "# locked for CPython 3.11, Linux x86-64 (glibc >= 2.35) by 'make lock' (uv $(UV_VERSION))" | cat - environment.lock > environment.lock.tmp && mv environment.lock.tmp environment.lock

data: $(STAMP)  ## fetch registry inputs into data/raw, verify every input against data/MANIFEST.csv
	$(VENV)/bin/openev data

unit: $(STAMP) data $(FMU)  ## unit tests only (tests/unit: one module or function at a time)
	$(PY) -m pytest tests/unit -q

integration: $(STAMP) data $(FMU)  ## integration tests only (tests/integration: episodes, the FMU, the run engine)
	$(PY) -m pytest tests/integration -q

lint: $(STAMP)  ## ruff check (configuration in pyproject.toml)
	$(VENV)/bin/ruff check .

# ---------------------------------------------------------------- the FMU plant (build product)
FMU := build/fmu/openev_plant.fmu
$(FMU): fmu/src/model.c $(wildcard fmu/include/*.h) $(wildcard src/openev/fmu/*.py) src/openev/params.py \
        src/openev/units.py src/openev/vocabulary.py src/openev/elementary.py src/openev/validation/cabin_reference.py | $(STAMP)
	$(PY) -m openev.fmu build

fmu: $(FMU)  ## build the FMI 2.0 co-simulation FMU from fmu/src with gcc (same bytes every build) and validate it

test: $(STAMP) data $(FMU)  ## lint, unit, integration and gate tests (what CI runs)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest tests -q

gates: $(STAMP) data $(FMU)  ## run the 13 gates, one line each, and write results/gates.csv
	$(PY) -m pytest tests/gates -q -m gate

energyplus: $(STAMP) data  ## re-run EnergyPlus 25.2.0 on data/energyplus/cabin.idf, refresh data/energyplus/outputs.csv
	$(PY) -m openev.validation.energyplus

bench: $(STAMP) data $(FMU)  ## benchmarks of the hot paths (plant step, MPC decision, FMU step, ...) with spread, CPU time and reference kernels -> results/bench.csv
	$(PY) -m openev.bench

# ---------------------------------------------------------------- notebooks -> results/
# Each notebook is a file target: it reruns when it, or the library, changed since its
# last successful execution (stamps live in the cache, so a fresh clone reruns all).
SRC       := $(wildcard src/openev/*.py src/openev/*/*.py)
NB_STAMPS := .cache/stamps
# the trained surrogates are a design output (results/models, committed; `make design` trains them),
# so the closed-loop runs start at once and the notebooks fill the other workers
NOTEBOOKS := $(sort $(wildcard notebooks/[0-9][0-9]_*.py))
NB_DONE   := $(patsubst notebooks/%.py,$(NB_STAMPS)/%.done,$(NOTEBOOKS))

$(NB_STAMPS)/%.done: notebooks/%.py $(SRC) data/MANIFEST.csv | $(STAMP)
	@mkdir -p $(NB_STAMPS)
	$(VENV)/bin/openev notebook $<
	@touch $@

# closed-loop experiments: cached runs (.cache/runs) -> results/runs/<experiment>.csv; they
# need the frozen prediction models (results/models), and notebooks 09-11 read them
RUNS := results/runs/main.csv results/runs/pareto.csv results/runs/ablation.csv results/runs/sensitivity.csv results/runs/heldout.csv \
        results/runs/fmu.csv
# (a stamp per experiment records that its CSV is up to date: openev leaves an unchanged CSV's
# mtime alone, so notebooks 09-11 do not rerun, and the stamp keeps make from asking again)
$(NB_STAMPS)/runs_%.done: results/models/MANIFEST.json $(SRC) results/design_freeze.json | $(STAMP)
	$(VENV)/bin/openev reproduce $* $(RUN_BACKEND)
	@touch $@
results/runs/%.csv: $(NB_STAMPS)/runs_%.done ;
.SECONDARY: $(patsubst results/runs/%.csv,$(NB_STAMPS)/runs_%.done,$(RUNS))  # stamps, not intermediates

$(NB_STAMPS)/09_closed_loop.done: results/runs/main.csv results/runs/pareto.csv results/runs/heldout.csv
$(NB_STAMPS)/10_ablation.done: results/runs/ablation.csv
$(NB_STAMPS)/11_sensitivity.done: results/runs/sensitivity.csv
# notebook 08 also reads the committed results/runs/design.csv and design_check.csv, which only `make design` rewrites
$(NB_STAMPS)/07_surrogates.done: results/models/MANIFEST.json
# the claims table reads every value file: it comes last
$(NB_STAMPS)/13_claims.done: $(filter-out $(NB_STAMPS)/13_claims.done,$(NB_DONE)) paper/claims.csv
# the fmu experiment steps the C plant
$(NB_STAMPS)/runs_fmu.done: $(FMU)
$(NB_STAMPS)/12_fmu.done: $(FMU) results/runs/main.csv results/runs/fmu.csv

experiments: $(RUNS)  ## the closed-loop experiments (JOBS=N workers; finished runs are cached)

verify: $(STAMP) data $(FMU)  ## re-run every committed run from scratch (BACKEND/SCHEDULER/JOBS as for reproduce) and report each difference -> verify.csv
	$(VENV)/bin/openev verify --all --jobs $(JOBS) $(RUN_BACKEND)

design: $(STAMP) data  ## the design, on development data: train the surrogates (results/models), the baseline's tuning (frozen in results/design_freeze.json), the MPC's steps and +-20 % check -> results/runs/{baseline_design,design,design_check}.csv
	@$(PY) -m openev.durations start design
	$(VENV)/bin/openev train
	$(VENV)/bin/openev reproduce baseline_design design design_check $(RUN_BACKEND)
	rm -f $(NB_STAMPS)/07_surrogates.done $(NB_STAMPS)/08_controllers.done
	@$(PY) -m openev.durations stop design

notebooks: $(NB_DONE)  ## execute the stale notebooks (each writes its declared tables/figures/values)

# the notebooks and experiments run JOBS at a time (independent notebooks side by side: the
# surrogate training of notebook 07 overlaps the validation notebooks); the paper comes last
reproduce: $(STAMP) data  ## regenerate every table, figure and value in results/, then the paper (its time -> results/durations.csv)
	@$(PY) -m openev.durations start reproduce
	$(MAKE) --no-print-directory -j$(JOBS) notebooks
	$(MAKE) --no-print-directory paper
	@$(PY) -m openev.durations stop reproduce

# ---------------------------------------------------------------- the documentation site
docs: $(STAMP) data  ## build the documentation site (docs/) into build/site/index.html; every warning is an error
	cd docs && ../$(VENV)/bin/mkdocs build --strict --quiet -f mkdocs.yml
	@echo "documentation: build/site/index.html"

# ---------------------------------------------------------------- the paper
paper: paper/main.pdf  ## build paper/main.pdf with latexmk (fails on undefined references or missing files)

paper/main.pdf: paper/main.tex paper/refs.bib $(wildcard results/values/*.tex results/tables/*.tex results/figures/*.pdf)
	@command -v latexmk >/dev/null || $(MAKE) --no-print-directory latex
	cd paper && latexmk -pdf -interaction=nonstopmode -halt-on-error -file-line-error main.tex > latexmk.out 2>&1 || { tail -40 latexmk.out; exit 1; }
	@! grep -E "undefined|Undefined|Missing|not found" paper/main.log | grep -v "^Package hyperref" || { echo "paper/main.log reports undefined references or missing files"; exit 1; }
	@echo "paper/main.pdf: $$(grep -c '' paper/main.log) log lines, no undefined references"

LATEX_PACKAGES := latexmk texlive-latex-extra texlive-fonts-recommended texlive-latex-recommended
latex:  ## install what the paper needs (Debian/Ubuntu packages, with sudo unless root) when latexmk is missing
	@command -v latexmk >/dev/null && exit 0; \
	  command -v apt-get >/dev/null || { echo "latexmk not found and no apt-get: install a TeX distribution with latexmk"; exit 1; }; \
	  SUDO=""; [ "$$(id -u)" -ne 0 ] && SUDO="sudo"; \
	  echo "==> installing LaTeX for the paper: $(LATEX_PACKAGES)"; \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends \
	    $(LATEX_PACKAGES) | grep -E '^(Get:|Setting up|Unpacking)' --line-buffered | sed -e 's/^/    /'; \
	  command -v latexmk >/dev/null || { echo "the LaTeX install failed: see apt-get's messages above"; exit 1; }

clean:  ## remove caches (keeps .venv and committed results)
	rm -rf .cache .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
