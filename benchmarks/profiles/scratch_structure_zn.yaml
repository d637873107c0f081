# scratch_structure_z.yaml with a diversity term that does not grow with the amount of street, and a street-share
# term that pins how much street each 160 m cell holds. The latent run varied its samples (two
# samples IoU 0.23-0.30, structure seeds 0.36-0.59) by drawing more streets (2.1-2.3x the junctions,
# 1.6x the length from step 8,000): its term, mean |G(z1) - G(z2)| / mean |z1 - z2|, sat at 0.26-0.29,
# below its cap of 0.5, all run long, and any street one sample adds where the other has none raises
# it. Here the term is, per tile, the share of the two samples' street mass they do not share
# (streetlib.train.losses.street_disagreement, 1 - soft Dice; capped at 0.6 per tile), which twice
# the streets with the same overlap do not raise (a street only one sample draws still does), and the street share per 32 px (160 m) cell is held to the
# paired real tile's (weight 10, as layout_density.yaml at 80 m): how much street, not where, so the
# samples can still place it differently. From step 0 on the structure runs' encoder
# (--autoencoder training/scratch_structure_resume.pt), one seed; its rule is "The per-street
# diversity round" in benchmarks/RESULTS.md. scratch_structure_zs.yaml: the same without the
# street-share term.
extends: scratch_structure_z.yaml
name: scratch_structure_zn
run: runs/scratch_structure_zn
train_cgan: {diversity_weight: 1.0, diversity_cap: 0.6, diversity_per_street: true, density_weight: 10.0, density_cell_px: 32}
