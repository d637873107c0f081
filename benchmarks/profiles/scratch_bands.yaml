# scratch_structure.yaml with the encoded condition bands beside F_s from step 0
# (generator.condition_bands; item 3 of the layouts issue). The frozen A drops commercial land,
# education, transport and the terrain (benchmarks/feature_probe.py: R² <= 0.14), so no G that
# reads F_s alone can follow them: on uniform tiles both structure seeds draw 0.20-0.31x the
# residential streets on commercial land (target >= 0.5x). The bands fine-tune from the shipped
# state (layout_bands.yaml) had 2,000 steps to learn them and did not; this one has them from the
# start. From step 0 on the structure runs' encoder (--autoencoder training/scratch_structure_resume.pt),
# one seed; its rule is "The bands round" in benchmarks/RESULTS.md.
extends: scratch_structure.yaml
name: scratch_bands
run: runs/scratch_bands
generator: {condition_bands: true}
