# scratch_structure_zpt.yaml (pooled feature matching with the whole-tile amount term) with seed 2,
# on the same encoder (--autoencoder training/scratch_structure_resume.pt): the recipe's second
# seed, for the spread between seeds; its rule is "The pooled recipe with the whole-tile amount,
# long" in benchmarks/RESULTS.md.
extends: scratch_structure_zpt.yaml
name: scratch_structure_zpt_seed2
run: runs/scratch_structure_zpt_seed2
seed: 2
