# scratch_structure_zpkjt.yaml (pooled matching, the whole-tile amount term held harder when told, a street
# share asked of the tile, the junction term) with half the junction weight (20): asked per area, zpkj and
# zpkjt draw 0.83-0.99x the validation areas' junctions but 1.07-1.22x Holly Springs' street, and the
# junction term adds street on sparse tiles. Resumed from the state zpkj committed at 6,034 (training/ at
# commit 0edfc99, Adam afresh), as zpkjt was, so that the two differ by the weight alone; its rule is
# "Half the junction weight" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkjt.yaml
name: scratch_structure_zpkjt_j20
run: runs/scratch_structure_zpkjt_j20
train_cgan: {junction_weight: 20.0}
