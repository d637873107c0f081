# The shipped recipe (layout_msd_blur_seed1.yaml) from its step-19,000 state with the latent code
# pushed harder than layout_msd_z.yaml did: 8 channels at G's bottleneck, diversity term 4 with the
# cap raised to 1.0 (layout_msd_z: 1.0 and 0.4, whose ratio stayed at 0.13-0.32 and changed
# texture, not composition). Aimed at the template: a uniform region drawn as concentric frames
# around its border, whatever the seed (RESULTS "Layout realism"). Constant 1e-4; two seeds
# (layout_msd_blur_z4_seed2.yaml).
extends: layout_msd_blur_seed1.yaml
name: layout_msd_blur_z4
run: runs/layout_msd_blur_z4
generator: {latent_channels: 8}
train_cgan:
  steps: 23000
  optim: {decay_from: 23000}
  diversity_weight: 4.0
  diversity_cap: 1.0
