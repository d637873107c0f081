# Benchmark-only recipe (benchmarks/sample_quality.py): four cities of
# ../shared/data/world (see its README; not copied into the repository) at the sample
# profile's 128 px tiles (640 m at the paper's 5 m/px), no overlap, for a CPU-sized
# but fairer measure than the sample. Porto Alegre has a DEM and census population,
# Portland a DEM, Las Palmas full OSM land use; Harrisburg adds a US street pattern.
# Build offline:
#   .venv/bin/streetlib data build benchmarks/recipes/world128.yaml --out data/world128 \
#       --data-root ../shared/data --offline --quiet
# All OSM content: (c) OpenStreetMap contributors, ODbL 1.0.
name: world128
description: Four world cities at 128 px tiles, for benchmarks/sample_quality.py
crs: utm
tile_size_px: 128
resolution_m: 5.0
street_width_px: 3
min_street_fraction: 0.03
split:
  test_fraction: 0.3
  method: blocks
  seed: 0
areas:
  - name: porto_alegre
    osm:
      url: https://raw.githubusercontent.com/ipeaGIT/r5r/65e61dfce4c2/r-package/inst/extdata/poa/poa_osm.pbf
      sha256: d0d692b2b13c3ccabb494856966ea40068fbb3b6d5534b70b9234c74f465787d
      path: world/porto_alegre_br/poa_osm.pbf
    elevation:
      paths:
        - url: https://raw.githubusercontent.com/ipeaGIT/r5r/65e61dfce4c2/r-package/inst/extdata/poa/poa_elevation.tif
          sha256: 13e1d30246c9728e9468d7bd60baa1ba8347daed06908a338c63c6bc38ac302a
          path: world/porto_alegre_br/poa_elevation.tif
    population:
      path:
        url: https://raw.githubusercontent.com/ipeaGIT/r5r/65e61dfce4c2/r-package/inst/extdata/poa/poa_hexgrid.csv
        sha256: 2ed19dde671d13736faadba1a614650c93c2b7b96ec64ce1889d23b5796e5c8a
        path: world/porto_alegre_br/poa_hexgrid.csv
      persons_column: population
      points: {x_column: lon, y_column: lat}
  - name: portland
    osm:
      url: https://raw.githubusercontent.com/opentripplanner/OpenTripPlanner/fa993ddda8c8/application/src/test/resources/portland/portland-central-filtered.osm.pbf
      sha256: 4b02e1272be3cbb0d933ff7b15289f14def0da506612ef70a10236032ab273cf
      path: world/portland_us/portland-central-filtered.osm.pbf
    elevation:
      paths:
        - url: https://raw.githubusercontent.com/opentripplanner/OpenTripPlanner/fa993ddda8c8/application/src/test/resources/portland/portland-ned.tif
          sha256: 7bdfed3b21dc46694d06ac34027c54884535e0482c6a98d2514d5dc30c7af502
          path: world/portland_us/portland-ned.tif
  - name: harrisburg
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/harrisburg.osm.pbf
      sha256: 9d7dbd60b35708646bd239ac624268893c8f7b51ff88238512c4bcf162443bb6
      path: world/harrisburg_us/harrisburg.osm.pbf
  - name: las_palmas
    osm:
      url: https://raw.githubusercontent.com/healthysustainablecities/global-indicators/4d4f218ea7c5/process/data/OpenStreetMap/Example/example_las_palmas_2023_osm_20230221.pbf
      sha256: 0cb51193ca02c081d083407870c8e340d8de4e3b875b8c64c52b74b222cb82f1
      path: world/las_palmas_es/las_palmas_2023-02-21.osm.pbf
