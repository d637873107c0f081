# scratch_structure_zpkjtb.yaml with the bridge term four times as heavy (bridge_weight 400): at 100 the
# term's value fell only from 0.0009-0.0012 to 0.0006 of a tile's pixels over 2,000 steps and the largest
# piece asked per area rose by 0.03-0.06, so G closes the gaps it is shown too slowly to reach the ship
# rule's 0.80. Resumed from the state zpkjtb committed at 8,054 (Adam afresh); its rule is "The heavier
# bridge term" in benchmarks/RESULTS.md, with zpkjtb itself carried from the same state as the control.
extends: scratch_structure_zpkjtb.yaml
name: scratch_structure_zpkjtb4
run: runs/scratch_structure_zpkjtb4
train_cgan: {bridge_weight: 400.0}
