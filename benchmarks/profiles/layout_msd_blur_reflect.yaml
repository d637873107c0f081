# The shipped recipe (layout_msd_blur_seed1.yaml) from its step-19,000 state with the encoder's last
# conv padded by reflection instead of zeros (autoencoder.output_padding): F_s then has no frame at
# the tile's border, which on uniform land the shipped G draws as rings (RESULTS, "Where the frames
# come from"); switched at inference alone it scores 0.297 against 0.273, G having been trained with
# the frame. 2,000 steps at the constant 1e-4, as the pilots of RESULTS "Pilots at equal steps";
# judged by the same rule. Two seeds (layout_msd_blur_reflect_seed2.yaml).
extends: layout_msd_blur_seed1.yaml
name: layout_msd_blur_reflect
run: runs/layout_msd_blur_reflect
autoencoder: {output_padding: reflect}
train_cgan:
  steps: 21000
  optim: {decay_from: 21000}
