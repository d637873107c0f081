# The first lever of the shipped model's card: unmapped land marked unknown (world_unknown.yaml),
# resumed from its best step (6,000, training/world_unknown_resume.pt) with the shipped run's second
# stage, L_G + 0.2 (1 - clDice) and the rate falling linearly to zero over 8,000 steps.
extends: world_unknown.yaml
name: world_unknown_cldice
run: runs/world_unknown_cldice
train_cgan:
  steps: 14000
  cldice_weight: 0.2
  optim: {decay_from: 6000}
