# scratch_structure_zpkj.yaml (pooled matching, the whole-tile amount term, a street share asked of the
# tile, the junction term) with the amount term held harder on the items told their share
# (train_cgan.told_density_weight 30: weight 40 on those, 10 on the rest). Asked each tile's own real share,
# zpkj at 6,000 draws 1.21x Holly Springs' street share (zpk 1.12x): the junction term adds street that the
# amount term lets through. Resumed from the state zpkj committed at 6,034 (training/ at commit 0edfc99,
# Adam afresh); its rule is "Told their share, held harder" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkj.yaml
name: scratch_structure_zpkjt
run: runs/scratch_structure_zpkjt
train_cgan: {told_density_weight: 30.0}
