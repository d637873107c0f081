# Item 7 of the layouts issue on top of layout_msd.yaml (two D scales, feature matching 10): every
# street image D sees, real and fake, blurred by a Gaussian of 1 px (5 m). Real strokes are exactly
# -1/+1 and G's are not, so an unblurred D can win on pixel values alone. Two seeds
# (layout_msd_blur_seed1.yaml).
extends: layout_msd.yaml
name: layout_msd_blur
run: runs/layout_msd_blur
discriminator: {input_blur_px: 1.0}
