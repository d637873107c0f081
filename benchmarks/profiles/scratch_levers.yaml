# Every lever of the layouts issue that measured well as a fine-tune, from step 0 instead of from
# the shipped state, whose 19,000 steps of streets read from land-use outlines and of a zero-padded
# frame no 2,000-step fine-tune undid (RESULTS, "Land use erased, and no zero padding left"):
# - unmapped land unknown and every tile kept from the start (world_unknown.yaml; item 4: taught
#   for 1,000 steps only in the shipped model, and its from-scratch run collapsed with one D);
# - no zero padding in A, G or D (no frames, no template on uniform land);
# - half the populated items' land use erased (loader.landuse_dropout);
# - D at two scales with feature matching 10 and its inputs blurred by 1 px (the shipped pilot);
# - the clDice term at 0.2 from step 0 (the shipped lineage's collapse after step 8,000 stopped
#   when it was added).
# Its own autoencoder (A's last conv reflects). Judged at equal steps against the shipped lineage
# (RESULTS, "From step 0"), over sessions: its state is committed in training/. Seed 2:
# scratch_levers_seed2.yaml, with this run's autoencoder.
extends: world_unknown.yaml
name: scratch_levers
run: runs/scratch_levers
autoencoder: {output_padding: reflect}
discriminator: {scales: 2, input_blur_px: 1.0, head_padding: reflect}
loader: {landuse_dropout: 0.5}
train_cgan:
  steps: 24000
  cldice_weight: 0.2
  feature_matching_weight: 10.0
  optim: {lr: 2.0e-4, decay_from: 12000}
  validate_every: 1000
  snapshot_every: 1000
  sample_every: 1000
