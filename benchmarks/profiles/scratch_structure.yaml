# scratch_levers.yaml with dropout in the six residual blocks only, none in the two upsampling
# blocks (the paper has it in both). Sampled with dropout in its upsampling blocks alone, the
# shipped G draws 10.5 junctions per validation tile, with dropout in its residual blocks alone 2.2
# (real 12.2; RESULTS, "The sampling rate"): its junctions and small loops are texture that the
# upsampling blocks render from noise, and the trunk, which composes, draws a few long curves.
# Without noise to render there, the junctions have to come from the trunk. From step 0, on
# scratch_levers' autoencoder (--autoencoder runs/scratch_levers/autoencoder/best.pt); one seed.
extends: scratch_levers.yaml
name: scratch_structure
run: runs/scratch_structure
generator: {dropout_up_blocks: []}
