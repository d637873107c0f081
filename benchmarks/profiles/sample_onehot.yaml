# Benchmark-only profile (benchmarks/sample_quality.py): configs/sample.yaml with the
# other condition encoding (one-hot land use, elevation + slope), to measure which encoding
# the model respects better. Everything else as the sample profile.
extends: ../../configs/sample.yaml
name: sample_onehot
run: runs/sample_onehot
encoding:
  landuse: onehot        # ten 0/1 land-use bands instead of the paper's single coded band
  terrain: elevation+slope
