# Sydney (Greater Sydney's urban area, Penrith to the coast, Hornsby to Campbelltown)
# Built from downloads (nothing here is in the repository): `streetlib data download data_recipes/sydney.yaml`
# fetches them once into the cache (~/.cache/streetlib, or --cache DIR); `streetlib data build`
# does it too when needed. Rebuild the dataset with
#   streetlib data build data_recipes/sydney.yaml --out data/sydney
# A file downloaded by hand can be put where the offline error says (the cache path).
#
# The paper ("Dataset Preparation"): OSM streets of the seven highway types below, the
# populated regions of Sydney, Melbourne and Brisbane only, 512 x 512 tiles at 5 m/px in Web
# Mercator with 3-px streets, 2021 Census population density and land use, elevation, 70/30.
# Open details, our choices:
#   - region: the bbox below around the metropolitan urban area (not the much larger Greater
#     Capital City Statistical Area, which is mostly bush and farmland);
#   - "populated regions only": a tile is kept when its mean population density is at least
#     200 persons/km² (the ABS's own urban threshold for Mesh Blocks, applied to the tile) and
#     at least 3 % of its pixels are streets (about 13 km of street in a tile); this also
#     drops the bush and sea tiles of the bbox, where OSM tagging is incomplete;
#   - non-overlapping tiles (stride 512 px) and a spatially blocked split (10.24 km blocks), so
#     no ground is in both train and test;
#   - target_tiles: the paper reports 2586 tiles for the three cities together and no count per
#     city; 841 is 2586 split by our estimated share of this city (see the README).
# Sources (sha256: null where the hash cannot be known in advance; the manifest records the
# SHA-256 of every file actually used):
#   - OSM: Geofabrik's Australia extract (~1 GB, updated daily), clipped to the bbox while
#     reading; the three city recipes share the one download. (Without `osm:` the streets
#     come from Overpass for the bbox instead, through osmnx.)
#   - population and land use: ABS ASGS Edition 3 Mesh Block boundaries 2021 (GDA2020) joined
#     on MB_CODE21 with the 2021 Census Mesh Block counts (persons, `Person`); density =
#     persons / Mesh Block area; the Mesh Block category MB_CAT21 is the land use (the paper's
#     legend); OSM coastline marks only the open sea beyond the outermost Mesh Blocks.
#   - elevation: Copernicus GLO-30 (1 arc-second, public COGs on AWS, one 1° tile per file,
#     named by its south-west corner), resampled bilinearly onto each tile grid.
name: sydney
description: Sydney as in the paper (OSM streets, ABS 2021 Mesh Blocks, Copernicus GLO-30)
crs: web_mercator  # the paper's projection; `crs: utm` gives true metres instead
tile_size_px: 512
resolution_m: 5.0
street_width_px: 3
highway_types: [motorway, primary, secondary, tertiary, residential, living_street, pedestrian]
min_population_density: 200
min_street_fraction: 0.03
target_tiles: 841
split:
  test_fraction: 0.3
  method: blocks
  seed: 2023
areas:
  - name: sydney
    bbox: [150.60, -34.12, 151.35, -33.57]  # west, south, east, north (degrees)
    osm:
      url: https://download.geofabrik.de/australia-oceania/australia-latest.osm.pbf
      sha256: null  # changes daily
    land_use: census
    population:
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
