# A dense, poorly mapped city for validation (the layouts issue, item 5), never in any training
# set: Columbus, Ohio, roads only (no land use, no buildings), so its conditions are unknown land
# with no population, as most of Porto Alegre's (99 % unmapped) and Las Palmas' (69 %) are.
# Chosen from ../shared/data by what it is (dense grid, no land use), before any model was
# scored on it and without looking at a test score. Tiles as the world set's (128 px at 5 m/px,
# 3 px streets, at least 3 % street), not overlapping. The northern third is the validation area;
# split method "areas" also needs a train and a test area, so the middle and southern thirds are
# those, and nothing reads them (they are held back for a later test of poorly mapped land).
#
#   streetlib data build benchmarks/recipes/columbus_validation.yaml --out data/columbus_validation \
#       --data-root ../shared/data --offline --workers 2
#
# OSM content: (c) OpenStreetMap contributors, ODbL 1.0.
name: columbus_validation
description: Columbus, Ohio (roads only), a validation city without land use or buildings
crs: utm
tile_size_px: 128
resolution_m: 5.0
stride_px: 128
street_width_px: 3
min_street_fraction: 0.03
built_up_reach_m: 25.0
split:
  method: areas
  validation_areas: [columbus_north]
  test_areas: [columbus_south]
areas:
  - name: columbus_north
    osm:
      url: https://raw.githubusercontent.com/opentripplanner/OpenTripPlanner/fa993ddda8c8/application/src/test/resources/org/opentripplanner/graph_builder/module/linking/columbus.osm.pbf
      sha256: bd003c77e10d2b91b7e58ce034fc91512f026250bd11849230a564566ea69221
      path: world/columbus_us/columbus.osm.pbf
    bbox: [-83.15, 40.0, -82.86, 40.05]
  - name: columbus_middle
    osm:
      url: https://raw.githubusercontent.com/opentripplanner/OpenTripPlanner/fa993ddda8c8/application/src/test/resources/org/opentripplanner/graph_builder/module/linking/columbus.osm.pbf
      sha256: bd003c77e10d2b91b7e58ce034fc91512f026250bd11849230a564566ea69221
      path: world/columbus_us/columbus.osm.pbf
    bbox: [-83.15, 39.95, -82.86, 40.0]
  - name: columbus_south
    osm:
      url: https://raw.githubusercontent.com/opentripplanner/OpenTripPlanner/fa993ddda8c8/application/src/test/resources/org/opentripplanner/graph_builder/module/linking/columbus.osm.pbf
      sha256: bd003c77e10d2b91b7e58ce034fc91512f026250bd11849230a564566ea69221
      path: world/columbus_us/columbus.osm.pbf
    bbox: [-83.15, 39.90, -82.86, 39.95]
