# Real OSM extracts from around the world (the files listed in ../shared/data/README.md,
# world/ part), with a DEM and population where the same source repository has them.
# Every file is named by its public upstream URL (raw.githubusercontent.com at the commit
# given in that README) and its SHA-256, so the same recipe
#   - downloads online:   streetlib data build data_recipes/world.yaml --out data/world
#   - reads a local copy: streetlib data build data_recipes/world.yaml --out data/world \
#                             --data-root ../shared/data        (offline; `path:` below)
# Commits are the README's 12-digit abbreviations (GitHub resolves them); the SHA-256 pins
# the bytes either way. All OSM content: (c) OpenStreetMap contributors, ODbL 1.0.
#
# Five extracts were *converted* for the shared folder (upstream .osm.gz XML -> .osm.pbf,
# same node/way/relation counts). Their `url` is the upstream .osm.gz, which streetlib reads
# with osmnx as it is (gzip XML); its hash was not available offline (sha256: null), while
# `path_sha256` pins the converted local copy that --data-root reads. The two readers (osmnx
# for XML, pyrosm for PBF) can differ in a few relation-built geometries; the manifest
# records which file (URL and SHA-256) each area was built from.
#
# Left out: the Australian MATSim car networks (no OSM highway tags, not OSM files),
# the Sydney random road sample (not a layout), South Brisbane (0.4 km², smaller than a
# tile) and the Helsinki population grid (the OSM extract that covers it, pyrosm's
# Helsinki.osm.pbf, is smaller than one 2.56 km tile; data_recipes/sample.yaml uses it).
#
# Tiles: the paper's 512 px at 5 m/px, in each area's UTM zone (true metres; the paper's
# Web Mercator would stretch scale by 1/cos(latitude), x2 in Oslo), with a half-tile stride:
# the extracts are small, and the blocked split's buffer keeps overlapping crops out of
# the test set. Areas smaller than one tile (Monaco, Paris, New York, Singapore) add no tiles.
name: world
description: Real OSM extracts worldwide (with DEM / population where available), for training and evaluation beyond the sample
crs: utm
tile_size_px: 512
resolution_m: 5.0
stride_px: 256
street_width_px: 3
# >= 3 % street pixels is about 13 km of 3-px streets per 2.56 km tile
min_street_fraction: 0.03
split:
  test_fraction: 0.3
  method: blocks
  seed: 0
areas:
  # Porto Alegre, Brazil: OSM + 1" DEM + population at H3 res-9 centroids (~18 tiles of >= 20 km)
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

  # Sao Paulo centre, Brazil: OSM + population on the H3 res-9 hexagons (polygons)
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

  # Central Portland, Oregon: OSM + USGS NED 1/3" DEM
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

  # Andorra: OSM + SRTM3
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

  # Monaco: OSM (upstream .osm.gz, read by osmnx when downloaded) + SRTM3; smaller than one 2.56 km tile
  - name: monaco
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/monaco.osm.gz
      sha256: null  # upstream .osm.gz not hashed: only the converted copy was at hand
      path: world/monaco/monaco.osm.pbf
      path_sha256: d33692d75ba27cc39bbde88fa0b0a67f3427a83edd9d3f54309740ef648d37d1  # converted to PBF (pyosmium; same node/way/relation counts)
    elevation:
      paths:
        - url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/N43E007.hgt.zip
          sha256: ba877c24063e98b0d73684b811c880ef89010258588c48ecabd1c0da739ce3cb
          path: world/monaco/N43E007.hgt.zip

  # Bayreuth (north), Germany: OSM with land use (upstream .osm.gz) + two SRTM3 tiles
  - name: bayreuth
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/north-bayreuth.osm.gz
      sha256: null  # upstream .osm.gz not hashed: only the converted copy was at hand
      path: world/bayreuth_de/north_bayreuth.osm.pbf
      path_sha256: 023b64a18f5dd6c5a2d46b7cc3c642eec23be726032a6790147b4acc3397b0d0  # converted to PBF (pyosmium; same node/way/relation counts)
    elevation:
      paths:
        - url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/N49E011.hgt.zip
          sha256: c09227fb3284c4f22537e83690f6a91b62b7da754aee49dcb2e4f2bdbaa27724
          path: world/bayreuth_de/N49E011.hgt.zip
        - url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/N50E011hgt.zip
          sha256: 883c41af7856fe4b47db58a91d843511eecd0cc6ab30f6f19d689c85b34b393a
          path: world/bayreuth_de/N50E011.hgt.zip
          note: upstream name has no dot before hgt (the data README writes N50E011.hgt.zip)

  # Krems an der Donau, Austria (upstream .osm.gz)
  - name: krems
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/krems.osm.gz
      sha256: null  # upstream .osm.gz not hashed: only the converted copy was at hand
      path: world/krems_at/krems.osm.pbf
      path_sha256: 32e45a0a5bd3eab214898b29fedfa7ae1faa4d902d9037b75187078ea89f7aca  # converted to PBF (pyosmium; same node/way/relation counts)

  # Moscow north of the centre (upstream .osm.gz)
  - name: moscow
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/moscow.osm.gz
      sha256: null  # upstream .osm.gz not hashed: only the converted copy was at hand
      path: world/moscow_ru/moscow_centre_north.osm.pbf
      path_sha256: 332637a9947ada9ea12e12b5b06770376b6da442852685eb83d67007f6695293  # converted to PBF (pyosmium; same node/way/relation counts)

  # Campo Grande, Brazil (upstream .osm.gz); ~20 tiles of >= 20 km
  - name: campo_grande
    osm:
      url: https://raw.githubusercontent.com/graphhopper/graphhopper/c058139f1043/core/files/campo-grande.osm.gz
      sha256: null  # upstream .osm.gz not hashed: only the converted copy was at hand
      path: world/campo_grande_br/campo_grande.osm.pbf
      path_sha256: caaee11efb7dd66fdc0eba1784d67a6a65103ccfd5573440da9eaeab3f7ade46  # converted to PBF (pyosmium; same node/way/relation counts)

  # Porto metropolitan area, Portugal: the largest extract (~137 tiles of >= 20 km)
  - name: porto
    osm:
      url: https://raw.githubusercontent.com/conveyal/r5/6f3554291d6e/src/test/resources/porto_portugal.osm.pbf
      sha256: b7837d7fc28e34e05bb1add10ccd9ef8e590049c01f9915bb4bcd3066311cd7f
      path: world/porto_pt/porto_portugal.osm.pbf

  # Boston / Cambridge / Somerville
  - name: boston
    osm:
      url: https://raw.githubusercontent.com/conveyal/r5/6f3554291d6e/src/test/resources/com/conveyal/r5/streets/subgraph.pbf
      sha256: 933f2a96edb90127a5e04c5a42c4401b29dacdfbf16f41fbd9e3d58c72e14ac6
      path: world/boston_us/boston_cambridge_somerville.osm.pbf

  # NW Washington DC
  - name: washington_dc
    osm:
      url: https://raw.githubusercontent.com/conveyal/r5/6f3554291d6e/src/test/resources/com/conveyal/r5/streets/cathedral-no-left.pbf
      sha256: 201d625d21140a88cc8bac3966fd09b86d23e1e525a183634d5d73bb5597a40e
      path: world/washington_dc_us/washington_dc_nw.osm.pbf

  # Baltimore County (Owings Mills / Reisterstown), suburban
  - name: baltimore_county
    osm:
      url: https://raw.githubusercontent.com/conveyal/r5/6f3554291d6e/src/test/resources/com/conveyal/r5/streets/reisterstown-via-restriction.pbf
      sha256: d9408e6d6f5f0b9e108d94ef890e807a3371cf876f1d035fed96ac8d572833d0
      path: world/baltimore_us/baltimore_county_reisterstown.osm.pbf

  # Bangor, Maine
  - name: bangor
    osm:
      url: https://raw.githubusercontent.com/conveyal/r5/6f3554291d6e/src/test/resources/bangor_maine.osm.pbf
      sha256: 4a2c0a765f0c61cb3b0568f7f328b1f92a51acf9c9bd104dd5f47b04b05a8fc7
      path: world/bangor_us/bangor_maine.osm.pbf

  # Columbus, Ohio: dense residential (~58 tiles of >= 20 km)
  - name: columbus
    osm:
      url: https://raw.githubusercontent.com/opentripplanner/OpenTripPlanner/fa993ddda8c8/application/src/test/resources/org/opentripplanner/graph_builder/module/linking/columbus.osm.pbf
      sha256: bd003c77e10d2b91b7e58ce034fc91512f026250bd11849230a564566ea69221
      path: world/columbus_us/columbus.osm.pbf

  # Oslo east
  - name: oslo
    osm:
      url: https://raw.githubusercontent.com/opentripplanner/OpenTripPlanner/fa993ddda8c8/application/src/test/resources/org/opentripplanner/oslo-east-filtered.osm.pbf
      sha256: 307cd2df75d2bb54cec6cb20ac2deddf89b222ac5cff33d51790e46770b2b85b
      path: world/oslo_no/oslo-east-filtered.osm.pbf

  # Herrenberg, Germany (about one tile)
  - name: herrenberg
    osm:
      url: https://raw.githubusercontent.com/opentripplanner/OpenTripPlanner/fa993ddda8c8/application/src/test/resources/org/opentripplanner/graph_builder/module/herrenberg-minimal.osm.pbf
      sha256: d0d1c06380b469a86f7808a1728f800802f5a06768c08ba5bea7701e9906c8c4
      path: world/herrenberg_de/herrenberg-minimal.osm.pbf

  # Baltimore city, with land use and buildings
  - name: baltimore
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/baltimore.osm.pbf
      sha256: cd68a7279cf160c10267b96eea42c4f7a6a9ba90593a70e780dd66e905e5e710
      path: world/baltimore_us/baltimore.osm.pbf

  # Harrisburg, Pennsylvania
  - name: harrisburg
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/harrisburg.osm.pbf
      sha256: 9d7dbd60b35708646bd239ac624268893c8f7b51ff88238512c4bcf162443bb6
      path: world/harrisburg_us/harrisburg.osm.pbf

  # Liechtenstein: full Geofabrik extract with land use and buildings
  - name: liechtenstein
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/liechtenstein-latest.osm.pbf
      sha256: b8b6c7f2122bd46a65b1d1c669b47c20df4f784a501ace3221d5ea6053121ecc
      path: world/liechtenstein/liechtenstein-latest.osm.pbf

  # Paris 3e/4e/11e; smaller than one tile
  - name: paris
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/paris_bss.osm.pbf
      sha256: 74792aa963e038176e0397e12a22686e0b62a3248086ed340c12a365520b7f7d
      path: world/paris_fr/paris_bss.osm.pbf

  # Lower East Side, Manhattan; smaller than one tile
  - name: new_york
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/ny-access-restriction.osm.pbf
      sha256: efe7718683de93b88446ad528c69158455172e0f6d6bb9f356481d492cd35c72
      path: world/new_york_us/lower_east_side_ny.osm.pbf

  # Marina Bayfront, Singapore; smaller than one tile
  - name: singapore
    osm:
      url: https://raw.githubusercontent.com/valhalla/valhalla/14582d257ca4/test/data/bayfront_singapore.osm.pbf
      sha256: 30f5aa5d983145aa05f0e135807aa55366612ba7fa1382e745ab6a1cbb23f2f0
      path: world/singapore_sg/bayfront_singapore.osm.pbf

  # Las Palmas de Gran Canaria: full extract with land use and buildings
  - name: las_palmas
    osm:
      url: https://raw.githubusercontent.com/healthysustainablecities/global-indicators/4d4f218ea7c5/process/data/OpenStreetMap/Example/example_las_palmas_2023_osm_20230221.pbf
      sha256: 0cb51193ca02c081d083407870c8e340d8de4e3b875b8c64c52b74b222cb82f1
      path: world/las_palmas_es/las_palmas_2023-02-21.osm.pbf
