# The frame round's profile (layout_msd_blur_reflect.yaml: the encoder's last conv reflecting) with
# D's head conv reflecting too (discriminator.head_padding), the one conv left in A, G and D that
# pads with zeros: fine-tuned without the encoder's frame, G drew the frames again within 1,000
# steps, so something else tells it where a tile ends. If D's coarsest scale (whose patch is the
# whole tile) was it, four seeds on a uniform tile stay near the 0.19 that the reflected encoder
# gives at inference instead of returning to 0.37 (RESULTS, "Where the frames come from").
extends: layout_msd_blur_reflect.yaml
name: layout_msd_blur_reflect_d
run: runs/layout_msd_blur_reflect_d
discriminator: {head_padding: reflect}
