# layout_msd_blur_reflect_d.yaml with another seed.
extends: layout_msd_blur_reflect_d.yaml
name: layout_msd_blur_reflect_d_seed2
run: runs/layout_msd_blur_reflect_d_seed2
seed: 2
