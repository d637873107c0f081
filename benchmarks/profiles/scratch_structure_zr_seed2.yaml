# scratch_structure_zr.yaml with seed 2, on the same encoder (--autoencoder
# training/scratch_structure_resume.pt): the turned per-street recipe's second seed, for the spread
# between seeds; its rule is "The turned recipe to its schedule's end" in benchmarks/RESULTS.md.
extends: scratch_structure_zr.yaml
name: scratch_structure_zr_seed2
run: runs/scratch_structure_zr_seed2
seed: 2
