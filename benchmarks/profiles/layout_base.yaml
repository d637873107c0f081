# Layout-realism pilots (the layouts issue), common ground: the shipped model's recipe
# (world_unknown_finetune.yaml: every tile, unmapped land unknown, L_G + 0.2 (1 - clDice)) started
# from the shipped state (training/world_resume.pt, step 17,000) with --init-from, 3,000 more steps
# at a constant rate of 1e-4. This profile itself is the pilots' baseline: the recipe as it ships.
extends: world_unknown_finetune.yaml
name: layout_base
run: runs/layout_base
train_cgan:
  steps: 20000
  optim: {lr: 1.0e-4, decay_from: 20000}
  validate_every: 1000
  snapshot_every: 1000
  sample_every: 1000
