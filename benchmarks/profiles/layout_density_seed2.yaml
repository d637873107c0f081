# layout_density.yaml with seed 2 (batches, D's new scale, dropout masks): one of its three seeds.
extends: layout_density.yaml
name: layout_density_seed2
run: runs/layout_density_seed2
seed: 2
