# Pilot: configs/world.yaml trained on every tile, land use mapped or not (benchmarks/RESULTS.md
# "World model: pilots"): what tiles without conditions teach.
extends: pilot_g32.yaml
name: pilot_keepall
run: runs/pilot_keepall
loader: {min_landuse_mapped: 0.0}
