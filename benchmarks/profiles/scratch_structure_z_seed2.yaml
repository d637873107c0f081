# scratch_structure_z.yaml with seed 2, on the same frozen encoder
# (--autoencoder training/scratch_structure_resume.pt).
extends: scratch_structure_z.yaml
name: scratch_structure_z_seed2
run: runs/scratch_structure_z_seed2
seed: 2
