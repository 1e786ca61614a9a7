# Tendon routing: model, optimisation studies, figures. `make help` lists the targets.
# The first target that needs Python creates .venv and installs the package into it.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
JOBS ?= 2
RESULTS ?= results

.DEFAULT_GOAL := help
.PHONY: help install test test-all lint reproduce calibrate bench study-ga study-cmaes study-de study-nsga2 \
        study-local studies compare plots report clean

help: ## Show this help
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z0-9_-]+:.*## / {printf "  \033[36m%-13s\033[0m %s\n", $$1, $$2}' $(MAKEFILE_LIST)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $@

install: $(STAMP) ## Create .venv and install the package with its dev tools

test: $(STAMP) ## Run the test suite (slow tests excluded)
	$(BIN)/python -m pytest -q

test-all: $(STAMP) ## Run every test, slow ones included
	$(BIN)/python -m pytest -q -m ''

lint: $(STAMP) ## Check style with ruff
	$(BIN)/ruff check tendon_model tests benchmarks
	$(BIN)/ruff format --check tendon_model tests benchmarks

reproduce: $(STAMP) ## Re-derive every number the paper publishes: results/reproduction.{md,parquet}
	$(BIN)/tendon reproduce --results $(RESULTS)

calibrate: $(STAMP) ## Fit the two undisclosed parameters to the paper's efficiencies
	$(BIN)/tendon calibrate

bench: $(STAMP) ## Throughput of the model and of the study runner
	$(BIN)/python benchmarks/bench_model.py
	$(BIN)/python benchmarks/bench_studies.py

study-ga: $(STAMP) ## Run the GA study (studies/ga.toml) into results/ga/
	$(BIN)/tendon study run studies/ga.toml --results $(RESULTS) --jobs $(JOBS)

study-cmaes: $(STAMP) ## Run the CMA-ES study into results/cmaes/
	$(BIN)/tendon study run studies/cmaes.toml --results $(RESULTS) --jobs $(JOBS)

study-de: $(STAMP) ## Run the DE study into results/de/
	$(BIN)/tendon study run studies/de.toml --results $(RESULTS) --jobs $(JOBS)

study-nsga2: $(STAMP) ## Run the NSGA-II study (FTE vs stroke-contact margin) into results/nsga2/
	$(BIN)/tendon study run studies/nsga2.toml --results $(RESULTS) --jobs $(JOBS)

study-local: $(STAMP) ## Run the SLSQP baseline (single start and multistart) into results/local/
	$(BIN)/tendon study run studies/local.toml --results $(RESULTS) --jobs $(JOBS)

studies: $(STAMP) ## Run every algorithm (studies/all.toml) into results/all/
	$(BIN)/tendon study run studies/all.toml --results $(RESULTS) --jobs $(JOBS)

compare: $(STAMP) ## Compare global and local optima from stored results: results/compare.{md,parquet}
	$(BIN)/tendon compare --results $(RESULTS)

plots: $(STAMP) ## Draw every figure from stored results into results/figures/
	$(BIN)/tendon plot --results $(RESULTS)

report: $(STAMP) ## Write results/report.md from stored results and figures
	$(BIN)/tendon report --results $(RESULTS)

clean: ## Remove generated results (keeps results/README.md) and caches
	find $(RESULTS) -mindepth 1 ! -name README.md -exec rm -rf {} +
	rm -rf .pytest_cache .ruff_cache .hypothesis
