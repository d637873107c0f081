# Item 1 of the layouts issue: a second discriminator on the tile pooled 2x, whose one patch is the
# whole tile (it sees a tile's street density beside its conditions), and pix2pixHD's feature
# matching on both scales (weight 10, pix2pixHD's). Otherwise layout_base.yaml.
extends: layout_base.yaml
name: layout_msd
run: runs/layout_msd
discriminator: {scales: 2}
train_cgan: {feature_matching_weight: 10.0}
