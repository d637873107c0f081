# scratch_structure.yaml with seed 3, on the same encoder (--autoencoder
# training/scratch_structure_resume.pt): the structure recipe's third seed, for the spread between
# seeds (seed 0 picks 0.252 at step 16,000, seed 2 0.334 at 11,000). It ended its schedule (24,000)
# over sessions on the CPU.
extends: scratch_structure.yaml
name: scratch_structure_seed3
run: runs/scratch_structure_seed3
seed: 3
