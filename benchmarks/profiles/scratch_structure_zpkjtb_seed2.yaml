# scratch_structure_zpkjtb.yaml with seed 2, resumed from the state scratch_structure_zpkj_seed2 committed
# at 6,037 (training/ at commit 0edfc99, Adam afresh): the pair of zpkjt's second seed; its rule is "The
# bridge term" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkjtb.yaml
name: scratch_structure_zpkjtb_seed2
run: runs/scratch_structure_zpkjtb_seed2
seed: 2
