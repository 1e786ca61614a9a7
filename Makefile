# Tendon routing: model, optimisation studies, figures. `make help` lists the targets.
# The first target that needs Python creates .venv and installs the package into it.
#
# Results are a pipeline of files, each rebuilt only when it is missing or older than what it
# is made from, so `make report` on a fresh clone makes everything it needs and a second
# `make report` does nothing:
#
#   RESULTS/<study>/runs.parquet   <- studies/<study>.toml, tendon_model/**/*.py  tendon study run
#   RESULTS/reproduction.md        <- tendon_model/**/*.py                        tendon reproduce
#   RESULTS/compare.md             <- every shipped study's runs.parquet          tendon compare
#   RESULTS/figures/figures.json   <- RESULTS/all/runs.parquet, compare.md        tendon plot
#   RESULTS/report.md              <- reproduction.md, compare.md, figures/       tendon report
#
# (compare, figures and report also depend on the package sources; figures on compare.md
# because `tendon plot` takes its runtime targets from compare.parquet.) The phony names
# (study-ga, studies, reproduce, compare, plots, report) are aliases of these files. A study
# whose file or code changed is re-run with `tendon study run`, which resumes (skips finished
# tasks). The venv is an order-only prerequisite: rebuilding it reruns nothing.
# No .DELETE_ON_ERROR: the tool writes every file atomically, and a study with a failed task
# exits 1 but its runs.parquet (which records why) must stay.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
JOBS ?= 2
RESULTS ?= results

ifeq ($(strip $(RESULTS)),)
$(error RESULTS is empty: name a results folder, e.g. RESULTS=results; nothing was done)
endif
ifneq ($(findstring :,$(RESULTS))$(findstring %,$(RESULTS)),)
$(error RESULTS='$(RESULTS)': make cannot name files whose path holds ':' or '%'; nothing was done)
endif

# Paths are quoted: in recipes $(call q,PATH) is one shell word whatever it holds (spaces,
# quotes); in targets and prerequisites $(call esc,PATH) escapes spaces for make.
empty :=
space := $(empty) $(empty)
comma := ,
q = '$(subst ','\'',$(1))'
esc = $(subst $(space),\$(space),$(1))

R := $(call esc,$(RESULTS))
RES := $(call q,$(RESULTS))
VENV_STAMP := $(call esc,$(STAMP))
PY := $(call q,$(BIN)/python)
TENDON := $(call q,$(BIN)/tendon)
SOURCES := $(shell find tendon_model -name '*.py')

.DEFAULT_GOAL := help
.PHONY: help install test test-all lint reproduce calibrate bench study-ga study-cmaes study-de study-nsga2 \
        sensitivity study-local study-all study-stroke study-radii study-pareto-stroke study-three-phalanx study-tuning study-robust study-mechanics studies compare plots \
        report clean

help: ## Show this help
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z0-9_-]+:.*## / {printf "  \033[36m%-20s\033[0m %s\n", $$1, $$2}' $(MAKEFILE_LIST)
	@echo "  Results are files: a target rebuilds only what is missing or out of date."
	@echo "  Variables: RESULTS=DIR (default results), JOBS=N (default 2), PYTHON (default python3)."

$(VENV_STAMP): pyproject.toml
	$(call q,$(PYTHON)) -m venv $(call q,$(VENV))
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@touch $(call q,$(STAMP))

install: $(VENV_STAMP) ## Create .venv and install the package with its dev tools

test: $(VENV_STAMP) ## Run the test suite (slow tests excluded)
	$(PY) -m pytest -q

test-all: $(VENV_STAMP) ## Run every test, slow ones included
	$(PY) -m pytest -q -m ''

lint: $(VENV_STAMP) ## Check style with ruff
	$(call q,$(BIN)/ruff) check tendon_model tests benchmarks
	$(call q,$(BIN)/ruff) format --check tendon_model tests benchmarks

calibrate: $(VENV_STAMP) ## Fit the two undisclosed parameters to the paper's efficiencies
	$(TENDON) calibrate

BASELINE ?= 336eadf
bench: $(VENV_STAMP) ## Model latency and throughput; studies against scipy's DE and against BASELINE (a commit)
	$(PY) benchmarks/bench_model.py
	$(PY) benchmarks/bench_studies.py --baseline $(call q,$(BASELINE))
	$(PY) benchmarks/bench_sensitivity.py

# --- the results pipeline: file targets ---------------------------------------------------

$(R)/%/runs.parquet: studies/%.toml $(SOURCES) | $(VENV_STAMP)
	$(TENDON) study run studies/$*.toml --results $(RES) --jobs $(JOBS)

$(R)/sensitivity/%.parquet: analyses/%.toml $(SOURCES) | $(VENV_STAMP)
	$(TENDON) sensitivity analyses/$*.toml --results $(RES)

$(R)/reproduction.md: $(SOURCES) | $(VENV_STAMP)
	$(TENDON) reproduce --results $(RES)

SHIPPED_STUDIES := all stroke radii pareto-stroke three-phalanx tuning robust mechanics
SHIPPED_RUNS := $(foreach s,$(SHIPPED_STUDIES),$(R)/$(s)/runs.parquet)

$(R)/compare.md: $(SHIPPED_RUNS) $(SOURCES) | $(VENV_STAMP)
	$(TENDON) compare --results $(RES) --study $(subst $(space),$(comma),$(SHIPPED_STUDIES))

$(R)/figures/figures.json: $(R)/all/runs.parquet $(R)/compare.md $(SOURCES) | $(VENV_STAMP)
	$(TENDON) plot --results $(RES) --study all

$(R)/report.md: $(R)/reproduction.md $(R)/compare.md $(R)/figures/figures.json $(R)/sensitivity/sensitivity.parquet \
                 $(SOURCES) | $(VENV_STAMP)
	$(TENDON) report --results $(RES)

# --- their names ---------------------------------------------------------------------------

sensitivity: $(R)/sensitivity/sensitivity.parquet ## Sobol indices of FTE, worst stroke FTE, contact margin (analyses/sensitivity.toml)

reproduce: $(R)/reproduction.md ## Re-derive every number the paper publishes: results/reproduction.{md,parquet}

study-ga: $(R)/ga/runs.parquet ## Run the GA study (studies/ga.toml) into results/ga/

study-cmaes: $(R)/cmaes/runs.parquet ## Run the CMA-ES study into results/cmaes/

study-de: $(R)/de/runs.parquet ## Run the DE study into results/de/

study-nsga2: $(R)/nsga2/runs.parquet ## Run the NSGA-II study (FTE vs stroke-contact margin) into results/nsga2/

study-local: $(R)/local/runs.parquet ## Run the SLSQP baseline (single start and multistart) into results/local/

studies: $(SHIPPED_RUNS) ## Run the shipped studies (all, stroke, radii, pareto-stroke, three-phalanx, tuning, robust, mechanics) into results/

study-all: $(R)/all/runs.parquet ## Run every algorithm on the paper's cost (studies/all.toml) into results/all/

study-stroke: $(R)/stroke/runs.parquet ## Worst FTE over the stroke, contact as a hard constraint: results/stroke/

study-radii: $(R)/radii/runs.parquet ## Pins and pulley radii with a radius ratio: results/radii/

study-pareto-stroke: $(R)/pareto-stroke/runs.parquet ## NSGA-II / NSGA-III on whole-stroke objectives

study-three-phalanx: $(R)/three-phalanx/runs.parquet ## The three-phalanx finger over its whole stroke

study-tuning: $(R)/tuning/runs.parquet ## The tuning study behind the shipped settings (GA, DE, CMA-ES, scipy-de; two problems)

study-robust: $(R)/robust/runs.parquet ## Nominal versus robust (10 % quantile over uncertainty) worst stroke FTE: results/robust/

study-mechanics: $(R)/mechanics/runs.parquet ## Worst stroke FTE with and without excursion and torque-ratio constraints: results/mechanics/

compare: $(R)/compare.md ## Compare global and local optima (runs studies first if needed): results/compare.{md,parquet}

plots: $(R)/figures/figures.json ## Draw every figure (after studies, compare) into results/figures/

report: $(R)/report.md ## Write results/report.md, making reproduction, studies, comparison and figures first

# Standard library only, so it needs no venv (-I: isolated, -B: leaves no __pycache__ behind);
# it refuses an empty path, /, the checkout or a folder holding it, and any folder the tool did
# not create (see tendon_model/cli/clean.py).
clean: ## Remove generated results from RESULTS (only a folder tendon made; keeps README.md) and caches
	$(call q,$(PYTHON)) -I -B tendon_model/cli/clean.py -- $(RES)
	rm -rf .pytest_cache .ruff_cache .hypothesis
