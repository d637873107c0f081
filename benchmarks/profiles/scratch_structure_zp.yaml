# scratch_structure_zs.yaml (the per-street recipe) with feature matching on each D block's per-channel
# means over the tile instead of on every position. Per position, the term charges a real layout
# moved by 32 px more than an empty tile (benchmarks/RESULTS.md "What L_G charges for a misplaced
# street"), so a G unsure where a street goes is paid to leave it out: the suspected cause of every
# model drawing half the street of its own training cities. From step 0 on the structure runs'
# encoder (--autoencoder training/scratch_structure_resume.pt), one seed; its rule is "The pooled
# feature matching pilot" in benchmarks/RESULTS.md.
extends: scratch_structure_zs.yaml
name: scratch_structure_zp
run: runs/scratch_structure_zp
train_cgan: {feature_matching_pool: true}
