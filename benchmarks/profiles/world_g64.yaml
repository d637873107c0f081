# Throughput variant of configs/world.yaml: G and D twice as wide (benchmarks/RESULTS.md).
extends: ../../configs/world.yaml
name: world_g64
run: runs/world_g64
generator: {width: 64, max_width: 128}
discriminator: {width: 32, max_width: 128}
