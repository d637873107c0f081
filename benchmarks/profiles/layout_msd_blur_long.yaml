# The long run of the layouts pilots' pick by the rule after the second round (layout_msd_blur_seed1
# at step 19,000: two D scales, feature matching, D's inputs blurred by 1 px; 0.263 on the 160
# validation tiles): the same recipe continued from that run's state at the constant rate to step
# 30,000, then linearly to zero at 40,000. Stopped at step 22,000 (it slides); its state is in the
# history (training/README.md, "Continuations of the shipped state").
extends: layout_msd_blur_seed1.yaml
name: layout_msd_blur_long
run: runs/layout_msd_blur_long
train_cgan:
  steps: 40000
  optim: {decay_from: 30000}
  sample_every: 2000
