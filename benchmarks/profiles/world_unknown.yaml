# The world profile with unmapped land marked as unknown (all land-use bands 0) instead of
# leaving its tiles out: the third way of item 1's question (benchmarks/RESULTS.md "World model").
extends: ../../configs/world.yaml
name: world_unknown
run: runs/world_unknown
encoding: {unmapped_below: 0.3, unmapped_window_px: 65}
loader: {min_landuse_mapped: 0.0}
train_cgan:
  steps: 20000
  optim: {decay_from: 8000}
