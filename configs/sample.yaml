# The offline default: CPU, small widths, the bundled sample dataset (128 px tiles,
# F_s 16 x 16). Autoencoder + cGAN train in under 10 minutes on 2 CPU cores.
# Values marked "paper" are the paper's; everything else is ours (README table
# "ours, not the paper's"). Paths are relative to the working directory.
name: sample
tile_size_px: 128
seed: 0
data: data/sample
run: runs/sample
device: auto
threads: 1             # one torch thread: the same networks on every machine, and on a shared 2-core VM
                       # 2 threads ran 3-10x slower than 1 whenever another job used the other core
encoding:
  landuse: code          # the paper's single land-use band
  terrain: elevation     # the paper's elevation band
autoencoder:
  width: 8
  max_width: 32
  res_blocks: 2
  feature_channels: 8
generator:
  width: 32
  max_width: 64
  down_blocks: 1
  res_blocks: 6
  dropout_res_blocks: [0, 1, 2, 3, 4, 5]   # paper: six residual blocks
  dropout_up_blocks: [0, 1]                # paper: two upsampling blocks
  train_dropout: 0.2     # paper: 0.5; ours: at these widths 0.5 in eight blocks left G too noisy to draw
                         # lines (blobs); 0 collapsed to one periodic texture; 0.2 drew connected streets
  norm: instance         # paper: BatchNorm; ours here: with BatchNorm the eval-mode output (running statistics)
                         # drifted from the trained one and collapsed to black or stripes on this small set
discriminator:
  width: 16              # ours; at 8 -> 32 channels G drew 2.5x the real intersections (a dense mesh)
  max_width: 64
  patch_px: 64           # paper: 64 x 64 patches
  patch_stride_px: 0     # ours: 0 = the patches tile the tile; 32 (patches across the seams too) was no better (RESULTS)
  head_blocks: 1
  norm: spectral         # paper: BatchNorm; ours: spectral norm on every conv (with BatchNorm D won within
                         # ~100 steps; with no norm G drew stripes and grids, then collapsed)
  dropout: 0.0           # paper: 0.5; ours 0 here: with it G stayed in an all-black optimum on this small set
  input_noise: 0.0
train_autoencoder:
  steps: 300
  batch_size: 8
  optim: {lr: 2.0e-4, betas: [0.5, 0.999], lr_step: 300, lr_gamma: 0.1}   # paper
  sample_every: 100
  checkpoint_every: 100
  eval_every: 25
train_cgan:
  steps: 1500
  batch_size: 4
  optim: {lr: 2.0e-4, betas: [0.5, 0.999], lr_step: 100000, lr_gamma: 0.1}   # paper lr and betas; no decay in this short run
  sample_every: 250
  checkpoint_every: 250
  l1_weight: 0.0         # paper: least-squares losses only
  ema_decay: 0.0         # paper: no moving average of G; 0.99-0.998 made no difference beyond run-to-run noise (RESULTS)
loader:
  workers: 0
  augment: true
  select_split: test
  sample_tiles: 4
