# layout_msd_blur_decay.yaml plus layout_msd_z.yaml's latent code (8 channels at G's bottleneck,
# diversity term 1.0, cap 0.4): the best combination of the levers tried (the blur won, the
# latent code reached the real junction count but kept the template), at the same schedule.
extends: layout_msd_blur_decay.yaml
name: layout_msd_blur_z_decay
run: runs/layout_msd_blur_z_decay
generator: {latent_channels: 8}
train_cgan: {diversity_weight: 1.0, diversity_cap: 0.4}
