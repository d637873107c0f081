# scratch_structure.yaml with each training item turned by any angle (loader.any_angle), cut from
# the tile and its stride neighbours; items whose neighbours do not cover the turned tile (28 % of
# the world set's, at area edges) keep the 90-degree rotation. With right angles alone, streets
# aligned with the tile's axes are as common in training as in any rotated copy, so a grid aligned
# with the tile is a safe mode for G: scratch_structure turned to one (orientation entropy
# 2.44-2.56 from step 16,000, real 2.80). Continued from that run's pick
# (training/scratch_structure_pick_16000.pt, Adam afresh) on the same schedule to step 24,000;
# RESULTS, "The rule" (the rotation round). Measured after it started: the training tiles
# themselves have 0.30 of their street length along the tile's axes (El Centro, Portland and
# Vancouver face north), 0.13 turned (RESULTS, "Training items turned by any angle").
extends: scratch_structure.yaml
name: scratch_structure_rotate
run: runs/scratch_structure_rotate
loader: {any_angle: true}
