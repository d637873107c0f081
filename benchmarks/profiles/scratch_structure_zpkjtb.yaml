# scratch_structure_zpkjt.yaml (pooled matching, the whole-tile amount term held harder when told, a street
# share asked of the tile, the junction term) with the bridge term (train_cgan.bridge_weight 100, reach 12 px):
# asked a suburb's low share, zpkjt draws it as separate pieces (median largest piece 0.62 of a tile's
# street; the real tiles 0.91), half of the street outside its largest piece within 12 px (60 m) of it.
# Weight 100: a bridge pixel is pulled to street 2.5 times as hard as the amount term (40 on the items told
# their share) pushes any pixel. Resumed from the state zpkj committed at 6,034 (training/ at commit
# 0edfc99, Adam afresh), as zpkjt was, so that the two differ by the term alone; its rule is "The bridge
# term" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkjt.yaml
name: scratch_structure_zpkjtb
run: runs/scratch_structure_zpkjtb
train_cgan: {bridge_weight: 100.0, bridge_reach_px: 12.0}
