# The combination of the 2026-12-22 rounds: no zero padding left in A, G or D
# (layout_msd_blur_reflect_d.yaml: no frames on uniform land) with the land use of half the training
# items erased (loader.landuse_dropout 0.5, twice layout_msd_blur_erase.yaml's quarter, which
# gave dense housing 1.2x the streets of sparse instead of 1.0x but left the junctions on
# erased validation tiles at 0.40-0.46x the real). From step 19,000, 2,000 steps at the constant
# 1e-4; judged by the rule of RESULTS "Layout realism". Two seeds (..._seed2.yaml).
extends: layout_msd_blur_reflect_d.yaml
name: layout_msd_blur_reflect_erase
run: runs/layout_msd_blur_reflect_erase
loader: {landuse_dropout: 0.5}
