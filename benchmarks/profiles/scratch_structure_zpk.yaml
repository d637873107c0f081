# scratch_structure_zpt.yaml (pooled feature matching with the whole-tile amount term) with the street
# share asked of the tile as an input to G and D (generator.street_share_input): the paired real
# tile's share for half the training items, none for the other half (train_cgan.street_share_dropout).
# Every model draws the training cities' amount on Holly Springs' sparse suburbs, whose conditions
# look like theirs (benchmarks/RESULTS.md "The fit on the training tiles"); a designer knows whether
# a region is a suburb or a centre and can say so with one number. From step 0 on the structure
# runs' encoder (--autoencoder training/scratch_structure_resume.pt), seed 0; its rule is "A street
# share asked of the tile" in benchmarks/RESULTS.md.
extends: scratch_structure_zpt.yaml
name: scratch_structure_zpk
run: runs/scratch_structure_zpk
generator: {street_share_input: true}
train_cgan: {street_share_dropout: 0.5}
