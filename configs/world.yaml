# The shipped model (streetlib/models/world.pt): trained on the tiles of
# data_recipes/world_model.yaml, sized for 2 CPU cores (one torch thread for training, the
# other core left for the rest; benchmarks/RESULTS.md "Training throughput" and "World model").
# Starts from the sample profile and lists what differs; docs/model.md says why.
extends: sample.yaml
name: world
data: data/world_model
run: runs/world
threads: 1              # one torch thread: the other core stays free (and 1 beat 2 threads on this shared VM)
encoding:
  landuse: onehot        # ten 0/1 bands: no order read into land-use codes (the paper: one coded band)
  terrain: elevation+slope
autoencoder:
  feature_channels: 16   # the sample's widths (8 -> 32); twice its F_s channels for 13 input bands
generator:
  width: 32
  max_width: 64
  conditioning: spade    # F_s after every norm: uniform conditions survive instance norm (docs/model.md)
  condition_channels: 32
discriminator:
  width: 16
  max_width: 64
train_autoencoder:
  steps: 1500
  batch_size: 16
  optim: {lr: 2.0e-4, betas: [0.5, 0.999], lr_step: 1000, lr_gamma: 0.1}
  sample_every: 500
  checkpoint_every: 500
  eval_every: 100
train_cgan:
  # constant, then linear to 0 (pix2pix's schedule). The run first planned 48,000 steps decaying from 24,000:
  # at the constant rate G drew the real street density by step 8,000, then collapsed to a few long
  # curves (2 intersections per tile by step 10,000); resumed from step 8,000, the rate now falls to 0
  # by step 16,000 (docs/model.md, benchmarks/RESULTS.md "World model")
  steps: 16000
  batch_size: 8
  optim: {lr: 2.0e-4, betas: [0.5, 0.999], schedule: linear, decay_from: 8000}
  log_every: 10
  sample_every: 2000
  checkpoint_every: 500
  ema_decay: 0.999
  validate_every: 2000   # scores G on 160 tiles of the validation areas; best.pt keeps the best score
  snapshot_every: 2000   # the networks every 2000 steps, for benchmarks/validate_checkpoints.py
loader:
  select_split: val      # validation areas pick the best autoencoder; the test areas pick nothing
  sample_tiles: 6
  min_landuse_mapped: 0.3
