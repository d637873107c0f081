# scratch_structure_zp.yaml (the per-street recipe with pooled feature matching) with the street
# share of the whole tile (one 128 px cell) held to the paired real tile's, as in
# scratch_structure_zt.yaml. Pooled matching drew most of the training cities' street (0.70-0.74x
# their junctions) but the training cities' amount everywhere (2.26x Holly Springs' junctions at
# 8,000), and its own D came to find an empty tile nearly real, leaving the amount to D
# (benchmarks/RESULTS.md "What L_G charges for a misplaced street"). The amount term holds each
# tile's amount to its pair's instead. From step 0 on the structure runs' encoder
# (--autoencoder training/scratch_structure_resume.pt), seed 0; its rule is "Pooled matching with
# the whole-tile amount" in benchmarks/RESULTS.md.
extends: scratch_structure_zs.yaml
name: scratch_structure_zpt
run: runs/scratch_structure_zpt
train_cgan: {feature_matching_pool: true, density_weight: 10.0, density_cell_px: 128}
