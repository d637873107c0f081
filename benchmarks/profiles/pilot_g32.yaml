# Pilot of configs/world.yaml (at most 30 minutes; benchmarks/RESULTS.md "World model: pilots").
extends: ../../configs/world.yaml
name: pilot_g32
run: runs/pilot_g32
train_cgan: {validate_every: 1000}
