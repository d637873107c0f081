# layout_msd.yaml with seed 2: its third seed, for the spread between seeds.
extends: layout_msd.yaml
name: layout_msd_seed2
run: runs/layout_msd_seed2
seed: 2
