# layout_msd_blur_decay.yaml with seed 2 (its other batches and dropout masks).
extends: layout_msd_blur_decay.yaml
name: layout_msd_blur_decay_seed2
run: runs/layout_msd_blur_decay_seed2
seed: 2
