# scratch_structure_zs.yaml with G half again as wide (48 -> 96 channels in place of 32 -> 64), D as it
# is: whether G's width is why every model draws 0.3-0.6x the real junctions on the very cities it
# was trained on (benchmarks/RESULTS.md, "The fit on the training tiles"). From step 0 on the
# structure runs' encoder (--autoencoder training/scratch_structure_resume.pt), seed 0; its rule is
# "The wider G pilot" in benchmarks/RESULTS.md.
extends: scratch_structure_zs.yaml
name: scratch_structure_zs_g48
run: runs/scratch_structure_zs_g48
generator: {width: 48, max_width: 96}
