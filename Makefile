# streetlib — every target creates the virtual environment it needs.
# `make help` lists the targets.

PYTHON      ?= python3.11
VENV        := .venv
BIN         := $(VENV)/bin
STAMP       := $(VENV)/.installed
RECIPE      ?= data_recipes/sample.yaml
# a profile name (configs/NAME.yaml) or a path to a profile YAML
PROFILE     ?= sample
PROFILE_FILE := $(if $(filter %.yaml %.yml,$(PROFILE)),$(PROFILE),configs/$(PROFILE).yaml)
RECIPE_NAME := $(basename $(notdir $(RECIPE)))
DATA_DIR    ?= data/$(RECIPE_NAME)
RUN_DIR     ?= runs/$(RECIPE_NAME)
FIGURES     ?= figures
DEVICE      ?= auto
SEED        ?= 0
# samples per condition set in 04-06 (the paper draws 1000 per case)
SAMPLES     ?= 8
# training steps (empty: the profile's), and RESUME=1 to continue an interrupted run
AE_STEPS    ?=
CGAN_STEPS  ?=
RESUME      ?=
NB_OUT      ?= outputs/notebooks
REPORT      ?= outputs/report.html
DOCS        ?= docs

export MPLBACKEND := Agg
export PYTHONHASHSEED := 0

.DEFAULT_GOAL := help
.PHONY: help setup test reproduce reproduce-unlocked data notebooks figures report docs sync lint freeze clean lab FORCE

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

test: $(STAMP)  ## run the test suite (unit tests, doctests, headless notebook runs), offline
	$(BIN)/python -m pytest -q

$(DATA_DIR)/manifest.json: $(STAMP) $(RECIPE)
	$(BIN)/streetlib data build $(RECIPE) --out $(DATA_DIR)

data: $(DATA_DIR)/manifest.json  ## build the dataset of RECIPE (default: the offline sample) into data/NAME

# ----------------------------------------------------------------- notebooks
# Each executed notebook in $(NB_OUT)/ is the stamp of its stage: it appears only
# when every cell ran (streetlib.notebook run writes it atomically; a failed run
# leaves NAME.failed.ipynb and prints the failing cell and its error), and it is
# remade when its notebook, its inputs or the package code it drives change.
# $(NB_OUT)/.parameters holds the variables below; it is rewritten only when they
# change, so switching RECIPE/PROFILE/... reruns the stages and nothing else does.
# 02 and 03 train (-p train True) only when what training reads changed (data,
# profile, model code, training variables; $? below) or the checkpoint is missing;
# a change to a notebook or to plotting code reruns them with -p train False.
NB_RUN     := $(BIN)/python -m streetlib.notebook run
NB_PARAMS  := $(NB_OUT)/.parameters
NB_TRAIN_AE   := $(NB_OUT)/.train-autoencoder
NB_TRAIN_CGAN := $(NB_OUT)/.train-cgan
TRAIN_CONFIG  := profile=$(PROFILE_FILE) data=$(DATA_DIR) run=$(RUN_DIR) device=$(DEVICE)
AE_CONFIG     := $(TRAIN_CONFIG)$(if $(AE_STEPS), steps=$(AE_STEPS))
CGAN_CONFIG   := $(TRAIN_CONFIG)$(if $(CGAN_STEPS), steps=$(CGAN_STEPS))
NB_CONFIG  := recipe=$(RECIPE) $(TRAIN_CONFIG) figures=$(FIGURES) seed=$(SEED) samples=$(SAMPLES)
NB_COMMON  := $(STAMP) $(NB_PARAMS) streetlib/notebook.py streetlib/plot.py streetlib/legend.py
NB_MODEL   := $(PROFILE_FILE) $(wildcard streetlib/train/*.py streetlib/encoding.py streetlib/profile.py streetlib/nn/*.py)
NB_SYNTH   := $(wildcard streetlib/synthesize.py)
AE_CKPT    := $(RUN_DIR)/autoencoder/best.pt
CGAN_CKPT  := $(RUN_DIR)/cgan/last.pt
AE_TRAIN_DEPS   := $(DATA_DIR)/manifest.json $(NB_MODEL) $(NB_TRAIN_AE)
CGAN_TRAIN_DEPS := $(AE_CKPT) $(NB_MODEL) $(NB_TRAIN_CGAN)
NOTEBOOKS  := 01_dataset 02_autoencoder 03_cgan 04_extraction 05_statistics 06_visual 07_explore
EXECUTED   := $(NOTEBOOKS:%=$(NB_OUT)/%.ipynb)
P_BASE     := -p data_dir $(DATA_DIR) -p figures_dir $(FIGURES)
P_DATA     := $(P_BASE) -p recipe $(RECIPE) -p seed $(SEED)
P_MODEL    := $(P_BASE) -p profile $(PROFILE_FILE) -p run_dir $(RUN_DIR) -p device $(DEVICE)
P_CGAN     := $(P_MODEL) -p n_samples $(SAMPLES)
P_SAMPLES  := $(P_CGAN) -p seed $(SEED)
# RESUME=1: training continues from RUN/<phase>/last.pt (after an interruption)
P_RESUME   := $(if $(RESUME), -p resume True)
# True when a training input is newer than the stage (or the stage/checkpoint is missing)
train_flag = $(if $(filter $(1),$?)$(if $(wildcard $(2)),,missing),True,False)

$(NB_PARAMS): FORCE
	@mkdir -p $(@D)
	@echo '$(NB_CONFIG)' | cmp -s - $@ 2>/dev/null || echo '$(NB_CONFIG)' > $@

$(NB_TRAIN_AE): FORCE
	@mkdir -p $(@D)
	@echo '$(AE_CONFIG)' | cmp -s - $@ 2>/dev/null || echo '$(AE_CONFIG)' > $@

$(NB_TRAIN_CGAN): FORCE
	@mkdir -p $(@D)
	@echo '$(CGAN_CONFIG)' | cmp -s - $@ 2>/dev/null || echo '$(CGAN_CONFIG)' > $@

$(NB_OUT)/01_dataset.ipynb: notebooks/01_dataset.ipynb $(DATA_DIR)/manifest.json $(NB_COMMON)
	$(NB_RUN) $< $@ $(P_DATA)

$(NB_OUT)/02_autoencoder.ipynb: notebooks/02_autoencoder.ipynb $(NB_COMMON) $(AE_TRAIN_DEPS)
	$(NB_RUN) $< $@ $(P_MODEL) -p train $(call train_flag,$(AE_TRAIN_DEPS),$(AE_CKPT))$(if $(AE_STEPS), -p steps $(AE_STEPS))$(P_RESUME)

# the checkpoints are made by the stages above/below; these empty rules only order them
$(AE_CKPT): $(NB_OUT)/02_autoencoder.ipynb ;
$(CGAN_CKPT): $(NB_OUT)/03_cgan.ipynb ;

$(NB_OUT)/03_cgan.ipynb: notebooks/03_cgan.ipynb $(NB_COMMON) $(NB_SYNTH) $(CGAN_TRAIN_DEPS)
	$(NB_RUN) $< $@ $(P_CGAN) -p train $(call train_flag,$(CGAN_TRAIN_DEPS),$(CGAN_CKPT))$(if $(CGAN_STEPS), -p steps $(CGAN_STEPS))$(P_RESUME)

$(NB_OUT)/04_extraction.ipynb: notebooks/04_extraction.ipynb $(CGAN_CKPT) $(NB_COMMON) $(NB_SYNTH) $(wildcard streetlib/extract.py streetlib/graph.py streetlib/fidelity.py)
	$(NB_RUN) $< $@ $(P_SAMPLES)

$(NB_OUT)/05_statistics.ipynb: notebooks/05_statistics.ipynb $(CGAN_CKPT) $(NB_COMMON) $(NB_SYNTH) $(wildcard streetlib/extract.py streetlib/metrics.py streetlib/adherence.py streetlib/repair.py)
	$(NB_RUN) $< $@ $(P_SAMPLES)

$(NB_OUT)/06_visual.ipynb: notebooks/06_visual.ipynb $(CGAN_CKPT) $(NB_COMMON) $(NB_SYNTH) $(wildcard streetlib/extract.py streetlib/graph.py)
	$(NB_RUN) $< $@ $(P_SAMPLES)

# the explore walk-through: one design of the shipped model on the sample recipe, headless
$(NB_OUT)/07_explore.ipynb: notebooks/07_explore.ipynb $(RECIPE) $(NB_COMMON) $(NB_SYNTH) $(wildcard streetlib/explorer.py streetlib/design.py streetlib/extract.py streetlib/repair.py)
	$(NB_RUN) $< $@ -p figures_dir $(FIGURES)

# stage shortcuts: make 01_dataset ... make 07_explore
.PHONY: $(NOTEBOOKS)
$(NOTEBOOKS): %: $(NB_OUT)/%.ipynb

notebooks: $(EXECUTED)  ## run the seven notebooks (only stages whose inputs changed) into outputs/notebooks/

# one reproduce per tree at a time: a second one ends at once with a line (flock(1) of util-linux;
# the kernel drops the lock when its holder ends, even killed); without flock it runs unguarded
REPRO_LOCK := outputs/.reproduce.lock
reproduce:  ## the paper's pipeline and figures, offline on the sample (PROFILE=paper RECIPE=data_recipes/sydney.yaml: paper scale)
	@mkdir -p $(dir $(REPRO_LOCK))
	@if command -v flock >/dev/null; then \
	  flock -n -E 75 $(REPRO_LOCK) $(MAKE) --no-print-directory reproduce-unlocked; status=$$?; \
	  if [ $$status = 75 ]; then echo "make reproduce: another make reproduce is running in this tree ($(REPRO_LOCK)); wait for it to finish" >&2; fi; \
	  exit $$status; \
	else $(MAKE) --no-print-directory reproduce-unlocked; fi

reproduce-unlocked: $(EXECUTED)
	@echo "reproduce: executed notebooks in $(NB_OUT)/, figures in $(FIGURES)/ (PNG + PDF), run in $(RUN_DIR)/"

figures: $(STAMP) $(DATA_DIR)/manifest.json  ## regenerate every figure from an existing run, without training
	@test -e $(CGAN_CKPT) || { echo "figures: no trained run in $(RUN_DIR); run make reproduce first"; exit 1; }
	$(NB_RUN) notebooks/01_dataset.ipynb $(NB_OUT)/figures/01_dataset.ipynb $(P_DATA)
	$(NB_RUN) notebooks/02_autoencoder.ipynb $(NB_OUT)/figures/02_autoencoder.ipynb $(P_MODEL) -p train False
	$(NB_RUN) notebooks/03_cgan.ipynb $(NB_OUT)/figures/03_cgan.ipynb $(P_CGAN) -p train False
	$(NB_RUN) notebooks/04_extraction.ipynb $(NB_OUT)/figures/04_extraction.ipynb $(P_SAMPLES)
	$(NB_RUN) notebooks/05_statistics.ipynb $(NB_OUT)/figures/05_statistics.ipynb $(P_SAMPLES)
	$(NB_RUN) notebooks/06_visual.ipynb $(NB_OUT)/figures/06_visual.ipynb $(P_SAMPLES)
	$(NB_RUN) notebooks/07_explore.ipynb $(NB_OUT)/figures/07_explore.ipynb -p figures_dir $(FIGURES)
	@echo "figures: $(FIGURES)/ (PNG + PDF)"

$(REPORT): $(EXECUTED) streetlib/notebook.py
	$(BIN)/python -m streetlib.notebook report $@ $(EXECUTED)

report: $(REPORT)  ## one HTML page of the executed notebooks (code hidden, figures and tables kept)

# figures shown in the README, small PNG copies committed under docs/ (never hand-edited)
DOC_FIGURES := 01_dataset_tiles 02_autoencoder_reconstructions 03_cgan_samples 03_cgan_world_test_tiles \
               03_cgan_world_vs_sample 04_extraction_steps 05_statistics_distributions 05_statistics_world_distributions \
               05_statistics_no_bridges 06_visual_cases 06_visual_world_cases 06_visual_variability 06_visual_export \
               06_visual_scene
docs: $(EXECUTED)  ## regenerate the README figures under docs/ from a reproduce run
	$(BIN)/python -m streetlib.notebook docs $(FIGURES) $(DOCS) $(DOC_FIGURES)

# JupyterLab opens a paired notebook's .py as a notebook (jupytext), and saving writes both files
LAB_SETTINGS := $(VENV)/share/jupyter/lab/settings/overrides.json
$(LAB_SETTINGS): configs/jupyterlab_overrides.json $(STAMP)
	@mkdir -p $(@D)
	cp $< $@

lab: $(LAB_SETTINGS)  ## open JupyterLab on the notebooks (07_explore has the interactive app)
	$(BIN)/jupyter lab --ServerApp.root_dir=$(CURDIR) --LabApp.default_url=/lab/tree/notebooks/07_explore.ipynb

sync: $(STAMP)  ## keep notebook pairs (.ipynb <-> .py) in sync and strip outputs
	$(BIN)/python -m streetlib.notebook sync notebooks

lint: $(STAMP)  ## ruff (rules in pyproject.toml) over the package, tests, benchmarks and notebooks
	$(BIN)/ruff check streetlib tests benchmarks notebooks

freeze: $(STAMP)  ## rewrite constraints.txt from the current environment
	{ echo '# Full pinned environment (direct + transitive). Regenerate with `make freeze` after changing pyproject.toml.'; \
	  $(BIN)/python -m pip freeze --exclude-editable | sed 's/+cpu$$//' | sort -f; } > constraints.txt

clean:  ## remove generated data, runs, outputs and figures (keeps .venv)
	rm -rf data runs outputs figures
