# scratch_structure_zs.yaml with seed 2, on the same encoder (--autoencoder
# training/scratch_structure_resume.pt): the per-street diversity recipe's second seed, for the
# spread between seeds; its rule is "The per-tile amount ended" in benchmarks/RESULTS.md.
extends: scratch_structure_zs.yaml
name: scratch_structure_zs_seed2
run: runs/scratch_structure_zs_seed2
seed: 2
