# Item 8's lever at a fifth of the weight: the weight-1.0 pilot (world_cldice.yaml) hedged with grey
# washes over housing by step 10,000; this one asks whether a weaker topology term keeps G sharp.
extends: world_cldice.yaml
name: world_cldice_02
run: runs/world_cldice_02
train_cgan: {cldice_weight: 0.2}
