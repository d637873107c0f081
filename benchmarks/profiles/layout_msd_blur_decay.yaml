# The shipped model's recipe (layout_msd_blur_seed1.yaml: two D scales, feature matching 10, D's
# inputs blurred by 1 px) continued from its state at step 19,000 (training/world_resume.pt) with
# the learning rate lowered linearly from 1e-4 to zero over 3,000 steps (pix2pix's schedule), where
# the long run (layout_msd_blur_long.yaml) kept it constant and slid (0.324, 0.384, 0.394). Two
# seeds (layout_msd_blur_decay_seed2.yaml); layout_msd_blur_z_decay.yaml adds a latent code.
extends: layout_msd_blur_seed1.yaml
name: layout_msd_blur_decay
run: runs/layout_msd_blur_decay
train_cgan:
  steps: 22000
  optim: {decay_from: 19000}
