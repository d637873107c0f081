#!/usr/bin/env bash
# The layouts issue's device run in two halves (benchmarks/RESULTS.md "Layout realism"):
#   bash benchmarks/gpu_train.sh pack    # here: the training tiles into one file + PyYAML/tqdm wheels
#   bash benchmarks/gpu_train.sh train   # on the lent machine, carrying $PACK and $WHEELS
# A device run carries at most 64 MiB: the pack of data/world_model's train and val tiles is
# about 25 MiB, the wheels under 1 MiB each. The device has PyTorch with CUDA, numpy and scipy and
# no network, so `train` installs only what is missing, from the carried wheels.
set -euo pipefail
PACK=${PACK:-build/world_model.npz}
WHEELS=${WHEELS:-build/wheels}
# by default the per-street recipe with feature matching on tile means, the recipe that fits the
# training cities best, from its state (carried over sessions since 2026-12-24); INIT= trains
# PROFILE from step 0 on AUTOENCODER's encoder instead
PROFILE=${PROFILE:-benchmarks/profiles/scratch_structure_zp.yaml}
INIT=${INIT-training/scratch_structure_zp_resume.pt}
AUTOENCODER=${AUTOENCODER-training/scratch_structure_resume.pt}
RUN=${RUN:-runs/gpu}
MINUTES=${MINUTES:-8}
DEVICE=${DEVICE:-cuda}
pin() { grep -i "^$1==" constraints.txt | cut -d= -f3; }

case "${1:-}" in
  pack)
    .venv/bin/streetlib data pack "${DATA:-data/world_model}" --out "$PACK"
    mkdir -p "$WHEELS"
    .venv/bin/python -m pip download --quiet --no-deps --only-binary=:all: --dest "$WHEELS" "tqdm==$(pin tqdm)"
    for py in 3.10 3.11 3.12 3.13; do  # the device's Python is not known before it starts
      .venv/bin/python -m pip download --quiet --no-deps --only-binary=:all: --python-version "$py" \
        --platform manylinux2014_x86_64 --dest "$WHEELS" "PyYAML==$(pin PyYAML)"
    done
    du -sh "$PACK" "$WHEELS"
    ;;
  train)
    PYTHON=${PYTHON:-python3}
    "$PYTHON" -c "import tqdm, yaml" 2>/dev/null || \
      "$PYTHON" -m pip install --quiet --no-index --find-links "$WHEELS" tqdm PyYAML
    PYTHONPATH=. "$PYTHON" benchmarks/gpu_train.py --pack "$PACK" --profile "$PROFILE" \
      ${INIT:+--init-from "$INIT"} ${AUTOENCODER:+--autoencoder "$AUTOENCODER"} --run "$RUN" --minutes "$MINUTES" --device "$DEVICE" ${STEPS:+--steps "$STEPS"} ${BATCH:+--batch-size "$BATCH"}
    if [ -n "${OUT:-}" ]; then  # what comes back from the device: the last checkpoint, its losses, the timing
      mkdir -p "$OUT/run" && cp "$RUN/cgan/last.pt" "$RUN/cgan/gpu_run.json" "$RUN/cgan/losses.csv" "$OUT/run/"
    fi
    ;;
  *)
    echo "usage: bash benchmarks/gpu_train.sh pack|train" >&2
    exit 2
    ;;
esac
