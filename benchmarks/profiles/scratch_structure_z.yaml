# scratch_structure.yaml with a latent code in G's trunk, from step 0: 8 channels of N(0, 1) noise
# per trunk cell entering the residual blocks, with the diversity-sensitive term. Dropout in the
# residual blocks alone varies two samples of a tile no more than the shipped model (IoU 0.48-0.51,
# four seeds on uniform land 0.25-0.28, real 0.13); the latent codes tried before were fine-tunes
# of the shipped state, whose trunk had already learnt one template, and changed texture
# (diversity 1.0, cap 0.4) or added clutter (4.0, cap 1.0). Weight 2.0, cap 0.5: between the two.
# On the frozen encoder of scratch_structure (--autoencoder training/scratch_structure_resume.pt,
# the same autoencoder as every structure run); one seed.
extends: scratch_structure.yaml
name: scratch_structure_z
run: runs/scratch_structure_z
generator: {latent_channels: 8}
train_cgan: {diversity_weight: 2.0, diversity_cap: 0.5}
