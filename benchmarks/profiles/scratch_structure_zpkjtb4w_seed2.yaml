# scratch_structure_zpkjtb4w.yaml with seed 2, resumed from the state scratch_structure_zpkjtb4_seed2 reached
# at 10,029 (Adam afresh); its rule is "The water term" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkjtb4w.yaml
name: scratch_structure_zpkjtb4w_seed2
run: runs/scratch_structure_zpkjtb4w_seed2
seed: 2
