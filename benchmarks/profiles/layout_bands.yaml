# Item 3 of the layouts issue: G and D also read the encoded condition bands, averaged over F_s's
# 8 x 8 px cells, beside F_s (generator.condition_bands). The frozen A keeps population but drops
# commercial land, education, transport and the terrain (benchmarks/feature_probe.py: R² <= 0.14);
# the shipped G's input convolutions are widened with zeros for the new channels (--init-from), so
# it starts as the shipped model. Otherwise layout_base.yaml.
extends: layout_base.yaml
name: layout_bands
run: runs/layout_bands
generator: {condition_bands: true}
