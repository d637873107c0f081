# scratch_structure_zpk.yaml (pooled matching, the whole-tile amount term, a street share asked of
# the tile) with the junction term (streetlib.train.losses.junction_loss): the share of the tile's
# pixels that are junctions held to the paired real tile's. Asked the amount, zpk drew it as long
# strokes with a third to two thirds of the real junctions; this asks whether a term on how many
# junctions the amount makes gives it the real pattern. Weight 40: a tile missing all its junctions
# (real training tiles: 0.028 of their pixels) then costs about what one missing all its street
# (0.12) costs under the amount term's 10. From step 0 on the structure runs' encoder
# (--autoencoder training/scratch_structure_resume.pt), seed 0; its rule is "A junction term" in
# benchmarks/RESULTS.md.
extends: scratch_structure_zpk.yaml
name: scratch_structure_zpkj
run: runs/scratch_structure_zpkj
train_cgan: {junction_weight: 40.0, junction_reach_px: 5}
