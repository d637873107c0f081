# scratch_structure_zpkjt_j20.yaml with seed 2, resumed from the state scratch_structure_zpkj_seed2
# committed at 6,037 (training/ at commit 0edfc99, Adam afresh): the pair of zpkjt's second seed; its rule
# is "Half the junction weight" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkjt_j20.yaml
name: scratch_structure_zpkjt_j20_seed2
run: runs/scratch_structure_zpkjt_j20_seed2
seed: 2
