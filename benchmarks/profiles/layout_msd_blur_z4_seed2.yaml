# layout_msd_blur_z4.yaml with seed 2.
extends: layout_msd_blur_z4.yaml
name: layout_msd_blur_z4_seed2
run: runs/layout_msd_blur_z4_seed2
seed: 2
