# Items 1 + 2 of the layouts issue: layout_msd.yaml and a latent code G cannot ignore: 8 channels of
# N(0, 1) noise per 80 m cell of the trunk, with the diversity-sensitive term (weight 1, capped at
# 0.4: two real tiles of ~12 % street pixels that do not overlap differ by about 0.48 per pixel,
# per 1.13 of latent change).
extends: layout_msd.yaml
name: layout_msd_z
run: runs/layout_msd_z
generator: {latent_channels: 8}
train_cgan: {diversity_weight: 1.0, diversity_cap: 0.4}
