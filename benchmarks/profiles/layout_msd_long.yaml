# The long run of the layouts pilots' pick by the rule (layout_msd.yaml: two D scales + feature
# matching; the lowest validation score of the four at equal steps): the same recipe continued
# from its step 19,000 at the constant rate to step 30,000, then linearly to zero at 40,000.
# Resumable from training/layout_msd_resume.pt (training/README.md).
extends: layout_msd.yaml
name: layout_msd_long
run: runs/layout_msd_long
train_cgan:
  steps: 40000
  optim: {decay_from: 30000}
  sample_every: 2000
