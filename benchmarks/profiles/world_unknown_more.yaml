# More steps on unknown land for the shipped model (step 17,000 of world_unknown_finetune.yaml,
# training/world_resume.pt): the same data and loss at a low constant rate, 5e-5, for 4,000 steps,
# to see whether it learns streets on unmapped land without collapsing (benchmarks/RESULTS.md
# "Tiles without mapped conditions").
extends: world_unknown_finetune.yaml
name: world_unknown_more
run: runs/world_unknown_more
train_cgan:
  steps: 21000
  optim: {lr: 5.0e-5, decay_from: 21000}
