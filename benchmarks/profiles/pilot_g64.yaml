# Pilot: configs/world.yaml with G and D twice as wide (benchmarks/RESULTS.md "World model: pilots").
extends: world_g64.yaml
name: pilot_g64
run: runs/pilot_g64
train_cgan: {validate_every: 1000}
