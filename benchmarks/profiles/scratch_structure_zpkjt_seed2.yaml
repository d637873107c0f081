# scratch_structure_zpkjt.yaml with seed 2, resumed from the state scratch_structure_zpkj_seed2 committed
# at 6,037 (training/ at commit 0edfc99, Adam afresh): the pair of zpkj's second seed; its rule is "Told
# their share, held harder" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkjt.yaml
name: scratch_structure_zpkjt_seed2
run: runs/scratch_structure_zpkjt_seed2
seed: 2
