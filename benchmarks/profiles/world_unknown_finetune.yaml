# The shipped model (step 16,000 of world.yaml + world_cldice_02.yaml) taught the unknown band:
# unmapped land marked unknown and every training tile kept (world_unknown.yaml), with the clDice
# term of its second stage, the rate from 1e-4 falling linearly to zero over 4,000 more steps.
# Started from training/world_resume.pt (training/README.md). world_unknown_cldice.yaml, the same
# lever from the unknown-band run's own step 6,000, collapsed under the decaying rate (validation
# 0.48 -> 0.72 -> 0.92 at steps 6,000, 8,000, 10,000; 2.6 junctions per tile), so this one starts
# from the model that draws streets and asks whether it learns to draw them on unmapped land too.
extends: world_unknown.yaml
name: world_unknown_finetune
run: runs/world_unknown_finetune
train_cgan:
  steps: 20000
  cldice_weight: 0.2
  validate_every: 1000
  snapshot_every: 1000
  optim: {lr: 1.0e-4, decay_from: 16000}
