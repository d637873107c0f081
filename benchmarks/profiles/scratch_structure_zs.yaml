# scratch_structure_zn.yaml without the street-share term: whether the per-street diversity term alone
# keeps the latent run's variety without its extra streets. One seed; its rule is "The per-street
# diversity round" in benchmarks/RESULTS.md.
extends: scratch_structure_zn.yaml
name: scratch_structure_zs
run: runs/scratch_structure_zs
train_cgan: {density_weight: 0.0}
