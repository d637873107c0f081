# Benchmark-only recipe: Las Palmas de Gran Canaria, a full OSM extract with land use
# (2297 landuse ways) and buildings, named by its upstream URL and SHA-256; not copied into the
# repository. Offline, read it from a local copy of ../shared/data (see its README) with
# STREETLIB_DATA_ROOT=../shared/data. Used by benchmarks/design_region.py and
# benchmarks/scene_build.py for a 10 x 10 km region.
name: las_palmas
crs: utm
tile_size_px: 128
resolution_m: 5.0
areas:
  - name: las_palmas
    osm:
      url: https://raw.githubusercontent.com/healthysustainablecities/global-indicators/4d4f218ea7c5/process/data/OpenStreetMap/Example/example_las_palmas_2023_osm_20230221.pbf
      sha256: 0cb51193ca02c081d083407870c8e340d8de4e3b875b8c64c52b74b222cb82f1
      path: world/las_palmas_es/las_palmas_2023-02-21.osm.pbf
