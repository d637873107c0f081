# Paper scale, for a GPU: 512 px tiles at 5 m/px (F_s 64 x 64), the paper's optimiser
# and schedule. The paper does not give widths, block counts, feature channels,
# batch size or step counts: those are ours (pix2pix-like sizes), see the README table.
# Build a 512 px dataset first (e.g. a recipe with tile_size_px: 512) and pass --data.
name: paper
tile_size_px: 512        # paper
seed: 0
data: data/paper
run: runs/paper
device: auto
encoding:
  landuse: code          # paper: one land-use image
  terrain: elevation     # paper: one elevation image
autoencoder:
  width: 32
  max_width: 256
  res_blocks: 3
  feature_channels: 16
generator:
  width: 64
  max_width: 512
  down_blocks: 2
  res_blocks: 9
  dropout_res_blocks: [3, 4, 5, 6, 7, 8]   # paper: six residual blocks
  dropout_up_blocks: [0, 1]                # paper: two upsampling blocks
  train_dropout: 0.5                       # paper
discriminator:
  width: 64
  max_width: 512
  patch_px: 64           # paper
  patch_stride_px: 0     # ours (the paper does not say): 0 = the patches tile the tile
  dropout: 0.5           # paper (rate; placement, after each head block, is ours)
  head_blocks: 2
  norm: batch            # paper: conv-BatchNorm blocks (configs/sample.yaml found "none" learns faster at small widths)
  input_noise: 0.0       # paper: none
train_autoencoder:
  steps: 3000
  batch_size: 16
  optim: {lr: 2.0e-4, betas: [0.5, 0.999], lr_step: 300, lr_gamma: 0.1}   # paper
  sample_every: 500
  checkpoint_every: 500
  eval_every: 100
train_cgan:
  steps: 20000
  batch_size: 8
  # paper lr and betas; the x0.1 decay is stated per 300 steps for the autoencoder and per 300 *epochs*
  # for the cGAN (its commented-out training text): 300 epochs of ~1800 tiles at batch 8 ~ 67 000 steps
  optim: {lr: 2.0e-4, betas: [0.5, 0.999], lr_step: 67000, lr_gamma: 0.1}
  sample_every: 500
  checkpoint_every: 1000
  l1_weight: 0.0         # paper
  ema_decay: 0.0         # paper: no moving average of G
loader:
  workers: 4
  augment: true
  select_split: test     # paper: best autoencoder on the test set
  sample_tiles: 4
precision:
  bf16: true
  channels_last: true
