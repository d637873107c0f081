# scratch_levers.yaml with seed 2, on that run's autoencoder
# (--autoencoder runs/scratch_levers/autoencoder/best.pt).
extends: scratch_levers.yaml
name: scratch_levers_seed2
run: runs/scratch_levers_seed2
seed: 2
