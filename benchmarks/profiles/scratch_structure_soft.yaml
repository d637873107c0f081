# scratch_structure.yaml with soft targets (item 7 of the layouts issue): the background of every
# training target is -min(d / 4 px, 1) at d px from the nearest street pixel instead of -1, so a
# stroke drawn a pixel or two off costs G less than one drawn far off, and real tiles are not
# exactly -1/1 where G's output is continuous (D could tell them apart by grey levels alone).
# Streets stay 1 and all background below 0, so a raster thresholded at 127 is the binary one.
# From step 0 on the structure runs' encoder (--autoencoder training/scratch_structure_resume.pt); one seed.
extends: scratch_structure.yaml
name: scratch_structure_soft
run: runs/scratch_structure_soft
loader: {target_reach_px: 4.0}
