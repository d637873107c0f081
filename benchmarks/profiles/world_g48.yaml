# Throughput and pilot variant of configs/world.yaml: G and D 1.5x wider (benchmarks/RESULTS.md).
extends: ../../configs/world.yaml
name: world_g48
run: runs/world_g48
generator: {width: 48, max_width: 96}
discriminator: {width: 24, max_width: 96}
