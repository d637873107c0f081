# layout_density_blur.yaml with seed 1: one of its three seeds.
extends: layout_density_blur.yaml
name: layout_density_blur_seed1
run: runs/layout_density_blur_seed1
seed: 1
