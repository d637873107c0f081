# layout_msd_blur_reflect.yaml with seed 2.
extends: layout_msd_blur_reflect.yaml
name: layout_msd_blur_reflect_seed2
run: runs/layout_msd_blur_reflect_seed2
seed: 2
