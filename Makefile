# streetlib — every target creates the virtual environment it needs.
# `make help` lists the targets.

PYTHON      ?= python3.11
VENV        := .venv
BIN         := $(VENV)/bin
STAMP       := $(VENV)/.installed
RECIPE      ?= data_recipes/sample.yaml
PROFILE     ?= configs/sample.yaml
RECIPE_NAME := $(basename $(notdir $(RECIPE)))
DATA_DIR    ?= data/$(RECIPE_NAME)
RUN_DIR     ?= runs/$(RECIPE_NAME)
FIGURES     ?= figures

export MPLBACKEND := Agg
export PYTHONHASHSEED := 0

.DEFAULT_GOAL := help
.PHONY: help setup test reproduce data figures sync lint freeze clean

help:  ## list the targets
	@grep -hE '^[a-z][a-zA-Z_-]*:.*## ' $(MAKEFILE_LIST) | \
	  awk 'BEGIN {FS = ":.*## "}; {printf "  make %-12s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml constraints.txt
	@command -v $(PYTHON) >/dev/null || { echo "need $(PYTHON) on PATH (or make PYTHON=...)"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
	@touch $@

setup: $(STAMP)  ## create .venv and install the pinned environment

test: $(STAMP)  ## run the test suite (unit tests + headless notebook runs), offline
	$(BIN)/python -m pytest -q

$(DATA_DIR)/manifest.json: $(STAMP) $(RECIPE)
	$(BIN)/streetlib data build $(RECIPE) --out $(DATA_DIR)

data: $(DATA_DIR)/manifest.json  ## build the dataset of RECIPE (default: the offline sample) into data/NAME

figures: $(DATA_DIR)/manifest.json  ## regenerate figures from existing outputs into figures/ (PNG + PDF)
	$(BIN)/streetlib data show $(DATA_DIR) --out $(FIGURES)/dataset_tiles.png

reproduce: data figures  ## the main job, offline on the bundled sample: dataset -> figures
	@echo "reproduce: dataset in $(DATA_DIR), figures in $(FIGURES)/"

sync: $(STAMP)  ## keep notebook pairs (.ipynb <-> .py) in sync and strip outputs
	$(BIN)/jupytext --sync notebooks/*.py

lint: $(STAMP)  ## byte-compile everything (cheap syntax check)
	$(BIN)/python -m compileall -q streetlib tests benchmarks

freeze: $(STAMP)  ## rewrite constraints.txt from the current environment
	{ echo '# Full pinned environment (direct + transitive). Regenerate with `make freeze` after changing pyproject.toml.'; \
	  $(BIN)/python -m pip freeze --exclude-editable | sed 's/+cpu$$//' | sort -f; } > constraints.txt

clean:  ## remove generated data, runs, outputs and figures (keeps .venv)
	rm -rf data runs outputs figures
