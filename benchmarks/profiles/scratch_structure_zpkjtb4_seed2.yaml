# scratch_structure_zpkjtb4.yaml with seed 2, resumed from the state scratch_structure_zpkjtb_seed2
# committed at 8,053 (Adam afresh); its rule is "The heavier bridge term" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkjtb4.yaml
name: scratch_structure_zpkjtb4_seed2
run: runs/scratch_structure_zpkjtb4_seed2
seed: 2
