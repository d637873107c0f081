# Benchmark-only profile (benchmarks/sample_quality.py): configs/sample.yaml's networks
# and settings, but D's widths, on the 128 px world set of benchmarks/recipes/world128.yaml
# (922 tiles, 644 train), for a fairer measure than the 44 sample tiles.
extends: ../../configs/sample.yaml
name: world128
data: data/world128
run: runs/world128
threads: 1             # one torch thread: the measured run shared the 2 cores with another training run
discriminator:
  width: 8               # not the sample profile's 16 -> 64: on this set that D left G too sparse
  max_width: 32          # (a fifth of the real street length, 0/5 metrics even against the grid null)
