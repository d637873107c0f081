# Item 8's lever: configs/world.yaml with a topology term in L_G, 1 - clDice(G(F), y) against the
# paired real tile (streetlib.train.losses.cldice_loss). Resumed from the same step-8,000 state as
# the shipped run and decayed the same way, so the two differ in this term alone.
extends: ../../configs/world.yaml
name: world_cldice
run: runs/world_cldice
train_cgan: {cldice_weight: 1.0}
