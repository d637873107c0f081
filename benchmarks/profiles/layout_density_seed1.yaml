# layout_density.yaml with seed 1 (batches, D's new scale, dropout masks): one of its three seeds.
extends: layout_density.yaml
name: layout_density_seed1
run: runs/layout_density_seed1
seed: 1
