# Item 7 of the layouts issue on top of layout_density.yaml: every street image D sees, real and
# fake, blurred by a Gaussian of 1 px (5 m): real strokes are exactly -1/+1 and G's are not, so
# unblurred D can win on pixel values alone. Three seeds (layout_density_blur_seed1/2.yaml).
extends: layout_density.yaml
name: layout_density_blur
run: runs/layout_density_blur
discriminator: {input_blur_px: 1.0}
