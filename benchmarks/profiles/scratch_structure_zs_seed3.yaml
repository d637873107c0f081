# scratch_structure_zs.yaml with seed 3, on the same encoder (--autoencoder
# training/scratch_structure_resume.pt): the per-street diversity recipe's third seed, for the
# spread between seeds; its rule is "Its third seed" in benchmarks/RESULTS.md.
extends: scratch_structure_zs.yaml
name: scratch_structure_zs_seed3
run: runs/scratch_structure_zs_seed3
seed: 3
