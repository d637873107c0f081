# The training set of the shipped model (streetlib/models/world.pt): OSM extracts whose land
# use and buildings are mapped, so that most tiles carry the conditions the model learns from.
# The files are those of ../shared/data (see its README), each named by its public upstream
# URL and SHA-256; build offline from a local copy with
#
#   streetlib data build data_recipes/world_model.yaml --out data/world_model \
#       --data-root ../shared/data --offline --workers 2
#
# Split by whole areas: two validation areas pick checkpoints and stop training, three test
# areas are never used for any choice (docs/model.md). Tiles: the sample profile's 128 px at
# the paper's 5 m/px (640 m) with 3 px streets, every 64 px (half a tile) so that training sees
# four times as many crops of the same streets. Land that no land-use polygon covers takes the
# land use its buildings imply (built_up_reach_m); the population proxy counts homes wherever
# they stand. Two street-only areas (Portland, Harrisburg) are in for the measurement of what
# tiles without land use teach (profile key loader.min_landuse_mapped).
# All OSM content: (c) OpenStreetMap contributors, ODbL 1.0.
name: world_model
description: OSM extracts with mapped land use and buildings worldwide; the shipped model's training set
crs: utm
tile_size_px: 128
resolution_m: 5.0
stride_px: 64
street_width_px: 3
min_street_fraction: 0.03   # about 0.8 km of 3 px streets in a 640 m tile
open_land_share: 0.3        # ... but keep tiles a third water or parkland: they show where streets are not
built_up_reach_m: 25.0
split:
  method: areas
  validation_areas: [holly_springs, geneva]
  test_areas: [las_palmas, andorra, porto_alegre]
areas:
  # Malta, main-island conurbation: dense land use and buildings, sea all round
  - name: malta
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/1960b0f6239c/reader-shp/src/test/resources/data/malta-latest.osm.pbf
      sha256: acb9bb2a00ca497c5e2bf3b96ab55bbf4ce01599abdedcb6c56d5cd109215a12
      path: world/malta_mt/malta-latest.osm.pbf
    bbox: [14.33, 35.8, 14.57, 35.99]
  # Lauf an der Pegnitz, Germany: small town
  - name: lauf
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/9c458be52aa7/core/files/lauf-200115.osm.pbf
      sha256: 6c66ef683985a5d2514d1edecb816849be5a0f805fc42dd370241e68794423eb
      path: world/lauf_de/lauf-200115.osm.pbf
  # Dreieich-Sprendlingen, Germany: town centre
  - name: dreieich
    osm:
      url: https://raw.githubusercontent.com/abrensch/brouter/93c2d676d0dd/brouter-map-creator/src/test/resources/dreieich.pbf
      sha256: 828d4a92c7a2a941ab5489405e932ff0a0e91e0e1baccaaefdcf33d2b4d68c1c
      path: world/dreieich_de/dreieich.pbf
  # El Centro and Imperial, California: US grid town (few buildings mapped)
  - name: el_centro
    osm:
      url: https://raw.githubusercontent.com/jiawlu/OSM2GMNS/08e32245b643/dev/maps/imperial/map.osm.pbf
      sha256: a5f5f8ab97f9c68fb9e33a66e3d04d03a02c16345886c31399e69643385dbebf
      path: world/el_centro_us/map.osm.pbf
    bbox: [-115.62, 32.75, -115.52, 32.87]
  # Surprise / Sun City West, Arizona: suburban curvilinear streets
  - name: surprise
    osm:
      url: https://raw.githubusercontent.com/asu-trans-ai-lab/osm_test_data_set/df3a06a242d7/datasets/AZ303/map.pbf
      sha256: eb2d724473e5ab28cac6afcbac5c77d01dc184dd6901e6e5d72f23dee1ee70e5
      path: world/surprise_us/map.pbf
  # City of Vancouver: grid, parks, water
  - name: vancouver
    osm:
      url: https://raw.githubusercontent.com/pelias/openstreetmap/e5f68eb3a4cc/test/vancouver_canada.osm.pbf
      sha256: 3fa040108cae50f84b2afb342ffb93c04dd79e27b41cb9d5e1e78975f2358347
      path: world/vancouver_ca/vancouver_canada.osm.pbf
  # Bogota west, Colombia
  - name: bogota
    osm:
      url: https://raw.githubusercontent.com/caniza1es/Proyecto-grafos/67af5d3841ea/osm_bbox.osm.xml.gz
      sha256: null
      path: world/bogota_co/osm_bbox.osm.pbf
      path_sha256: 2a52fe992bfc012bdf9b69871206627d111e15e002f3fb63424fad795f3ea308
  # Nasr City, Cairo (no relations: multipolygon land use is missing)
  - name: cairo
    osm:
      url: https://raw.githubusercontent.com/nshafik/SUMO-Nasr-City/cd67c1012345/osm_bbox.osm.xml.gz
      sha256: null
      path: world/cairo_eg/osm_bbox.osm.pbf
      path_sha256: 693e6060474eca93b39b81c3d2cad6a6a84f5b41193abef8792d1cccf7df9195
  # Makati, Metro Manila: dense centre
  - name: makati
    osm:
      url: https://raw.githubusercontent.com/ErinDelaRosa/MotortaxiTraCI/0812a456425d/osm_bbox.osm.xml.gz
      sha256: null
      path: world/makati_ph/osm_bbox.osm.pbf
      path_sha256: 1140006b128943aeb6f9efe7bf904cd07a515b2cf8c5e7170161df8c0e63e4a3
  # Ankara north of Kizilay, Turkey
  - name: ankara
    osm:
      url: https://raw.githubusercontent.com/hadilou/hadilou.github.io-tools-/123bf67790c3/map.osm.pbf
      sha256: 50c85c5258540fa8f6b33b991cf77de7f3888778855d302d2abea1acdc0bd8ea
      path: world/ankara_tr/map.osm.pbf
  # Huainan, China
  - name: huainan
    osm:
      url: https://raw.githubusercontent.com/osmlab/atlas/bf5cb903df88/src/test/resources/org/openstreetmap/atlas/geography/atlas/raw/creation/7-105-51.osm.pbf
      sha256: 1e672faedc638d3c1f141b1dc366b62548ad596d1f8a0e870bb54394a32bf58d
      path: world/huainan_cn/7-105-51.osm.pbf
    bbox: [116.9, 32.55, 117.1, 32.7]
  # Liechtenstein: valley towns, land use and buildings
  - name: liechtenstein
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/liechtenstein-latest.osm.pbf
      sha256: b8b6c7f2122bd46a65b1d1c669b47c20df4f784a501ace3221d5ea6053121ecc
      path: world/liechtenstein/liechtenstein-latest.osm.pbf
  # Baltimore city: land use and buildings
  - name: baltimore
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/baltimore.osm.pbf
      sha256: cd68a7279cf160c10267b96eea42c4f7a6a9ba90593a70e780dd66e905e5e710
      path: world/baltimore_us/baltimore.osm.pbf
  # Bayreuth (north), Germany: land use, buildings and an SRTM DEM
  - name: bayreuth
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/north-bayreuth.osm.gz
      sha256: null
      path: world/bayreuth_de/north_bayreuth.osm.pbf
      path_sha256: 023b64a18f5dd6c5a2d46b7cc3c642eec23be726032a6790147b4acc3397b0d0
    elevation:
      paths:
      - url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/N49E011.hgt.zip
        sha256: c09227fb3284c4f22537e83690f6a91b62b7da754aee49dcb2e4f2bdbaa27724
        path: world/bayreuth_de/N49E011.hgt.zip
      - url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/N50E011hgt.zip
        sha256: 883c41af7856fe4b47db58a91d843511eecd0cc6ab30f6f19d689c85b34b393a
        path: world/bayreuth_de/N50E011.hgt.zip
        note: upstream name has no dot before hgt (the data README writes N50E011.hgt.zip)
  # Monaco: buildings and an SRTM DEM (steep)
  - name: monaco
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/monaco.osm.gz
      sha256: null
      path: world/monaco/monaco.osm.pbf
      path_sha256: d33692d75ba27cc39bbde88fa0b0a67f3427a83edd9d3f54309740ef648d37d1
    elevation:
      paths:
      - url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/N43E007.hgt.zip
        sha256: ba877c24063e98b0d73684b811c880ef89010258588c48ecabd1c0da739ce3cb
        path: world/monaco/N43E007.hgt.zip
  # Krems an der Donau, Austria: buildings
  - name: krems
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/krems.osm.gz
      sha256: null
      path: world/krems_at/krems.osm.pbf
      path_sha256: 32e45a0a5bd3eab214898b29fedfa7ae1faa4d902d9037b75187078ea89f7aca
  # Sao Paulo centre: census population on H3 hexagons
  - name: sao_paulo
    osm:
      url: https://raw.githubusercontent.com/r5py/r5py.sampledata.sao_paulo/4a09668a2225/data/spo_osm.pbf
      sha256: 5cb72c6df5428ca0b90d0646f9e9ebc32b6ac6b189b53f8afc7a239abfe4d2ef
      path: world/sao_paulo_br/spo_osm.pbf
    population:
      path:
        url: https://raw.githubusercontent.com/r5py/r5py.sampledata.sao_paulo/4a09668a2225/data/spo_hexgrid_EPSG32723.gpkg.zip
        sha256: 0c95ec2566627fae5dc049802cbba34effc2c01028dbd233f282957611f9aaca
        path: world/sao_paulo_br/spo_hexgrid_EPSG32723.gpkg.zip
      persons_column: population
  # Central Portland: streets and a DEM only (land use unmapped: see loader.min_landuse_mapped)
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
  # Harrisburg, Pennsylvania: streets only (land use unmapped)
  - name: harrisburg
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/harrisburg.osm.pbf
      sha256: 9d7dbd60b35708646bd239ac624268893c8f7b51ff88238512c4bcf162443bb6
      path: world/harrisburg_us/harrisburg.osm.pbf
  # validation: Holly Springs / Fuquay-Varina, North Carolina (suburban US)
  - name: holly_springs
    osm:
      url: https://raw.githubusercontent.com/asu-trans-ai-lab/osm_test_data_set/0db83f5e3f91/map.pbf
      sha256: a94a4ea9e3b4507e60d8cdd42df16c09e996a9a6471aaf5028bf1e8f78ceae27
      path: world/holly_springs_us/map.pbf
  # validation: Geneva centre (dense European centre, lake)
  - name: geneva
    osm:
      url: https://raw.githubusercontent.com/Universite-Gustave-Eiffel/NoiseModelling/833b1b7c8dda/noisemodelling-scripts/src/test/resources/org/noise_planet/noisemodelling/scripts/dataAssimilation/geneva.osm.pbf
      sha256: f0a902e51cc28ffa9b6cdb8aa6fefd7f69b78cb52c43c7771f2bdf3edd91655e
      path: world/geneva_ch/geneva.osm.pbf
  # test: Las Palmas de Gran Canaria (OSM land use, coastline and sea)
  - name: las_palmas
    osm:
      url: https://raw.githubusercontent.com/healthysustainablecities/global-indicators/4d4f218ea7c5/process/data/OpenStreetMap/Example/example_las_palmas_2023_osm_20230221.pbf
      sha256: 0cb51193ca02c081d083407870c8e340d8de4e3b875b8c64c52b74b222cb82f1
      path: world/las_palmas_es/las_palmas_2023-02-21.osm.pbf
  # test: Andorra (SRTM DEM: towns in steep valleys)
  - name: andorra
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/andorra.osm.pbf
      sha256: 70998b72b5eed4b6a8565837b3d72c3b592c4dc4f1a7d5e964367d20508f188b
      path: world/andorra/andorra.osm.pbf
    elevation:
      paths:
      - url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/N42E001.hgt.zip
        sha256: 82917c6523a613c8e87b0448794e14d7dffd3a3bef556c172592f0c20da515c0
        path: world/andorra/N42E001.hgt.zip
  # test: Porto Alegre (census population on H3 points, and a DEM)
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
      points:
        x_column: lon
        y_column: lat
