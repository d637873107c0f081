# scratch_structure.yaml with every training item turned by any angle (loader.any_angle) from step 0,
# so that G never learns the training set's north-facing grids (0.30 of its street length within
# 5 degrees of the tile's axes, 0.13 turned; the validation areas 0.15). Continued from step 16,000,
# where scratch_structure had already learnt them, turning raised the orientation entropy but kept
# the grids along the axes (RESULTS, "The rotation round"). On the structure runs' encoder
# (--autoencoder training/scratch_structure_resume.pt); one seed.
extends: scratch_structure.yaml
name: scratch_rotate
run: runs/scratch_rotate
loader: {any_angle: true}
