# scratch_structure_zs.yaml (latent code + diversity per street) with every training item turned by
# any angle (loader.any_angle) from step 0: every seed of the per-street recipe lays more of its
# street length along the tile's axes as it trains (0.25-0.30 at step 4,000, 0.34-0.43 from 10,000;
# the validation areas 0.15, the training tiles 0.30, turned 0.13), and the sample sheets show long
# straight strokes along the axes. Turned from step 16,000 the structure recipe kept its grids
# (RESULTS, "The rotation round"); from step 0 it was never tried. On the structure runs' encoder
# (--autoencoder training/scratch_structure_resume.pt); one seed; its rules are "The turned per-street
# pilot", "The turned pilot continued" and "The turned recipe to its schedule's end" in
# benchmarks/RESULTS.md (not adopted at 12,000 nor at 20,000; its pick, step 12,000, did not ship;
# its state at 20,044 is training/scratch_structure_zr_resume.pt).
extends: scratch_structure_zs.yaml
name: scratch_structure_zr
run: runs/scratch_structure_zr
loader: {any_angle: true}
