# scratch_structure_zp.yaml (feature matching on tile means) with seed 2, on the same encoder
# (--autoencoder training/scratch_structure_resume.pt): the pooled recipe's second seed, for the
# spread between seeds; its rule is "The pooled pilot's second seed" in benchmarks/RESULTS.md.
extends: scratch_structure_zp.yaml
name: scratch_structure_zp_seed2
run: runs/scratch_structure_zp_seed2
seed: 2
