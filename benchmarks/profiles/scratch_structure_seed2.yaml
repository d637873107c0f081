# scratch_structure.yaml with seed 2, on scratch_levers' autoencoder
# (--autoencoder runs/scratch_levers/autoencoder/best.pt).
extends: scratch_structure.yaml
name: scratch_structure_seed2
run: runs/scratch_structure_seed2
seed: 2
