# The paper's dataset: Sydney, Melbourne and Brisbane together (the three city recipes'
# areas, thresholds and split in one recipe; tests/test_recipes.py keeps them identical).
# The paper reports 2586 tiles; see the city recipes for every choice and source.
#   streetlib data download data_recipes/paper.yaml     # ~2.5 GB, once
#   streetlib data build data_recipes/paper.yaml --out data/paper
# The national files (Geofabrik extract, Mesh Blocks, counts) are named once and reused
# with YAML anchors.
name: paper
description: Sydney, Melbourne and Brisbane as in the paper (OSM streets, ABS 2021 Mesh Blocks, Copernicus GLO-30)
crs: web_mercator  # the paper's projection; `crs: utm` gives true metres instead
tile_size_px: 512
resolution_m: 5.0
street_width_px: 3
highway_types: [motorway, primary, secondary, tertiary, residential, living_street, pedestrian]
min_population_density: 200
min_street_fraction: 0.03
target_tiles: 2586
split:
  test_fraction: 0.3
  method: blocks
  seed: 2023
areas:
  - name: sydney
    bbox: [150.60, -34.12, 151.35, -33.57]  # west, south, east, north (degrees)
    osm: &australia_osm
      url: https://download.geofabrik.de/australia-oceania/australia-latest.osm.pbf
      sha256: null  # changes daily
    land_use: census
    population: &abs_mesh_blocks
      path:
        url: https://www.abs.gov.au/statistics/standards/australian-statistical-geography-standard-asgs-edition-3/jul2021-jun2026/access-and-downloads/digital-boundary-files/MB_2021_AUST_SHP_GDA2020.zip
        sha256: null  # not known offline
      persons_column: Person
      counts:
        url: https://www.abs.gov.au/census/guide-census-data/mesh-block-counts/2021/Mesh%20Block%20Counts%2C%202021.xlsx
        sha256: null  # not known offline
      code_column: MB_CODE21
      counts_code_column: MB_CODE_2021
      category_column: MB_CAT21
    elevation:
      paths:
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S35_00_E150_00_DEM/Copernicus_DSM_COG_10_S35_00_E150_00_DEM.tif
          sha256: null  # not known offline
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S35_00_E151_00_DEM/Copernicus_DSM_COG_10_S35_00_E151_00_DEM.tif
          sha256: null  # not known offline
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S34_00_E150_00_DEM/Copernicus_DSM_COG_10_S34_00_E150_00_DEM.tif
          sha256: null  # not known offline
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S34_00_E151_00_DEM/Copernicus_DSM_COG_10_S34_00_E151_00_DEM.tif
          sha256: null  # not known offline
  - name: melbourne
    bbox: [144.55, -38.20, 145.50, -37.55]  # west, south, east, north (degrees)
    osm: *australia_osm
    land_use: census
    population: *abs_mesh_blocks
    elevation:
      paths:
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S39_00_E144_00_DEM/Copernicus_DSM_COG_10_S39_00_E144_00_DEM.tif
          sha256: null  # not known offline
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S39_00_E145_00_DEM/Copernicus_DSM_COG_10_S39_00_E145_00_DEM.tif
          sha256: null  # not known offline
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S38_00_E144_00_DEM/Copernicus_DSM_COG_10_S38_00_E144_00_DEM.tif
          sha256: null  # not known offline
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S38_00_E145_00_DEM/Copernicus_DSM_COG_10_S38_00_E145_00_DEM.tif
          sha256: null  # not known offline
  - name: brisbane
    bbox: [152.75, -27.75, 153.30, -27.20]  # west, south, east, north (degrees)
    osm: *australia_osm
    land_use: census
    population: *abs_mesh_blocks
    elevation:
      paths:
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S28_00_E152_00_DEM/Copernicus_DSM_COG_10_S28_00_E152_00_DEM.tif
          sha256: null  # not known offline
        - url: https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S28_00_E153_00_DEM/Copernicus_DSM_COG_10_S28_00_E153_00_DEM.tif
          sha256: null  # not known offline
