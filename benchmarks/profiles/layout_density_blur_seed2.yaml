# layout_density_blur.yaml with seed 2: one of its three seeds.
extends: layout_density_blur.yaml
name: layout_density_blur_seed2
run: runs/layout_density_blur_seed2
seed: 2
