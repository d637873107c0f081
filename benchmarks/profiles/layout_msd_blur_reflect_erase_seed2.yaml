# layout_msd_blur_reflect_erase.yaml with another seed (its batches, dropout masks and erased items).
extends: layout_msd_blur_reflect_erase.yaml
name: layout_msd_blur_reflect_erase_seed2
run: runs/layout_msd_blur_reflect_erase_seed2
seed: 2
