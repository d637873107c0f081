# Items 1 and 3 of the layouts issue: layout_msd.yaml (two D scales, feature matching 10) plus a
# street-share term: L1 between the share of street pixels of G's tile and of the real one in
# 16 px (80 m) cells, weight 10 (streetlib.train.losses.density_loss). It says how much street a
# cell holds, not where, so the adversarial loss still chooses the shapes. Three seeds
# (layout_density_seed1/2.yaml), because the msd pilot's two seeds differed more than any two
# recipes did.
extends: layout_msd.yaml
name: layout_density
run: runs/layout_density
train_cgan: {density_weight: 10.0, density_cell_px: 16}
