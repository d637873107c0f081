# scratch_structure_zs.yaml with the street share of the whole tile (one 128 px cell) held to the
# paired real tile's: how much street, not where. The per-street diversity run drew 1.22-1.37x the
# real length for its variety; scratch_structure_zn.yaml held the share per 160 m cell and never met
# it (the term stayed at 0.087-0.090), because a share per cell also says where the streets go,
# which two differing samples cannot both match. From step 0 on the structure runs' encoder
# (--autoencoder training/scratch_structure_resume.pt), one seed; its rule is "The per-street
# round's long run and the per-tile amount" in benchmarks/RESULTS.md, which stopped it at 5,000 for
# drawing 1.5x the validation areas' street. Resumed on 2026-12-24 ("Seed 3 stops at 20,000, and
# the whole-tile amount term resumes") because it fits the cities it was trained on best (0.71x the
# real junctions at 4,000, the seeds 0.37-0.47x; RESULTS "The fit on the training tiles"); its state
# is training/scratch_structure_zt_resume.pt.
extends: scratch_structure_zs.yaml
name: scratch_structure_zt
run: runs/scratch_structure_zt
train_cgan: {density_weight: 10.0, density_cell_px: 128}
