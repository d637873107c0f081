# layout_msd.yaml with another seed (the batches, D's new scale, dropout masks): the spread between
# seeds that a difference between pilots must exceed.
extends: layout_msd.yaml
name: layout_msd_seed1
run: runs/layout_msd_seed1
seed: 1
