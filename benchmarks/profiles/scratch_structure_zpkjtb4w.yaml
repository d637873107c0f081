# scratch_structure_zpkjtb4.yaml with the water term (train_cgan.water_weight 400): asked per area its
# layouts put 0.0159 of their street on water at 10,000 (the real tiles 0.0019; the ship rule asks at most
# 0.010), rising with the steps in every run of its family, and nothing in L_G but D tells G that water is
# dry. Weight 400: a wet pixel is pushed off as hard as a bridge pixel is pulled on. Resumed from the state
# zpkjtb4 reached at 10,028 (Adam afresh); its rule is "The water term" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkjtb4.yaml
name: scratch_structure_zpkjtb4w
run: runs/scratch_structure_zpkjtb4w
train_cgan: {water_weight: 400.0}
