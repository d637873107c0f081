# scratch_structure_zpkj.yaml with the junctions held per street pixel (train_cgan.junction_per_street):
# zpkj drew the real junctions of the training cities and of Geneva, but 1.25x Holly Springs'
# street, asked its amount: per tile pixel, a G short of junctions is also paid to draw more
# street, each new stroke crossing others. Per street pixel, more street lowers the share unless it
# branches. Weight 6: on a tile of the training tiles' mean street share (0.12) it pulls on the
# junction share 6 / 0.12 = 50 per unit, against zpkj's 40 (the real training tiles hold 0.150
# junction pixels per street pixel, 0.0275 per tile pixel). From step 0 on the structure runs'
# encoder (--autoencoder training/scratch_structure_resume.pt), seed 0; its rule is "Junctions per
# street pixel" in benchmarks/RESULTS.md.
extends: scratch_structure_zpkj.yaml
name: scratch_structure_zpkjs
run: runs/scratch_structure_zpkjs
train_cgan: {junction_weight: 6.0, junction_per_street: true}
