# The first lever of the previous model card: unmapped land marked unknown (world_unknown.yaml),
# resumed from that run's best step (6,000; its state was committed as training/world_unknown_resume.pt)
# with the clDice stage of world_cldice_02.yaml, the rate falling linearly to zero over 8,000 steps.
# Collapsed all the same (validation 0.48 -> 0.72 -> 0.92 at steps 6,000, 8,000, 10,000; stopped at
# 10,630): benchmarks/RESULTS.md "Tiles without mapped conditions".
extends: world_unknown.yaml
name: world_unknown_cldice
run: runs/world_unknown_cldice
train_cgan:
  steps: 14000
  cldice_weight: 0.2
  optim: {decay_from: 6000}
