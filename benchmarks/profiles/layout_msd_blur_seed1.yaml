# layout_msd_blur.yaml with seed 1: its second seed.
extends: layout_msd_blur.yaml
name: layout_msd_blur_seed1
run: runs/layout_msd_blur_seed1
seed: 1
