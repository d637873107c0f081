# scratch_structure_zpkj.yaml (pooled matching, the whole-tile amount term, a street share asked of
# the tile, the junction term) with seed 2, on the same encoder (--autoencoder
# training/scratch_structure_resume.pt): the junction term's second seed, for the spread between
# seeds; its rule is "The junction term's second seed" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkj.yaml
name: scratch_structure_zpkj_seed2
run: runs/scratch_structure_zpkj_seed2
seed: 2
