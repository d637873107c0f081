# The shipped recipe (layout_msd_blur_seed1.yaml) from its step-19,000 state with a quarter of the
# training items' land use erased (loader.landuse_dropout: every class but water and parkland becomes
# unknown, on tiles with people living there): on the largely unmapped test cities the shipped model
# draws 0.24x the real junctions against 0.98x on the mapped validation areas, and the only
# unknown land with people that training showed it was São Paulo's. 2,000 steps at the constant
# 1e-4, as the pilots of RESULTS "Pilots at equal steps"; judged by the same rule, with
# `layout_realism.py --erase-landuse` on the validation areas reported beside it (RESULTS, "The
# erase round"). Two seeds (layout_msd_blur_erase_seed2.yaml).
extends: layout_msd_blur_seed1.yaml
name: layout_msd_blur_erase
run: runs/layout_msd_blur_erase
loader: {landuse_dropout: 0.25}
train_cgan:
  steps: 21000
  optim: {decay_from: 21000}
