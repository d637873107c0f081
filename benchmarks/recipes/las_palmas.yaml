# Benchmark-only recipe: Las Palmas de Gran Canaria, a full OSM extract with land use
# (2297 landuse ways) and buildings, from ../shared/data (see its README); not copied
# into the repository. Used by benchmarks/design_region.py for a 10 x 10 km region.
name: las_palmas
crs: utm
tile_size_px: 128
resolution_m: 5.0
areas:
  - name: las_palmas
    osm: ../../../shared/data/world/las_palmas_es/las_palmas_2023-02-21.osm.pbf
