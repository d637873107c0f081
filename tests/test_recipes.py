"""The paper-scale and world recipes, and the census sources they use (ABS Mesh Blocks, H3 points)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import geopandas as gpd
import numpy as np
import pytest
import shapely

from streetlib import legend
from streetlib.errors import StreetlibError
from streetlib.recipe import PAPER_HIGHWAY_TYPES, RemoteFile, load_recipe
from streetlib.sources.census import land_use_codes, read_counts, read_mesh_blocks
from streetlib.sources.download import FetchOptions, fetch, remote_files
from streetlib.sources.elevation import copernicus_glo30_url, copernicus_glo30_urls
from streetlib.sources.population import read_population_points
from tests.conftest import REPO, pyrosm_file

RECIPES = REPO / "data_recipes"
CITIES = ("sydney", "melbourne", "brisbane")


def shared_data_root() -> Path | None:
    """The local copy of the world files, when this machine has one (tests must pass without it)."""
    for candidate in (os.environ.get("STREETLIB_DATA_ROOT"), REPO.parent / "shared" / "data"):
        if candidate and (Path(candidate) / "world").is_dir():
            return Path(candidate)
    return None


@pytest.mark.parametrize("path", sorted([*RECIPES.glob("*.yaml"), *(REPO / "benchmarks" / "recipes").glob("*.yaml")]),
                         ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_recipe_loads(path):
    recipe = load_recipe(path)
    assert recipe.areas
    if path.parent == RECIPES:
        assert recipe.name == path.stem


def test_paper_recipes_follow_the_paper():
    paper = load_recipe(RECIPES / "paper.yaml")
    assert paper.tile_size_px == 512 and paper.resolution_m == 5.0 and paper.street_width_px == 3
    assert paper.crs == "web_mercator" and paper.stride == 512
    assert paper.highway_types == PAPER_HIGHWAY_TYPES
    assert paper.split.test_fraction == 0.3 and paper.split.method == "blocks"
    # "populated regions only", as explicit thresholds
    assert paper.min_population_density > 0 and paper.min_street_fraction > 0
    assert paper.target_tiles == 2586
    cities = [load_recipe(RECIPES / f"{name}.yaml") for name in CITIES]
    # paper.yaml is the three city recipes together: same settings, same areas
    ignore = {"name", "description", "areas", "target_tiles", "source_path"}
    for city in cities:
        for field in dataclasses.fields(paper):
            if field.name not in ignore:
                assert getattr(city, field.name) == getattr(paper, field.name), (city.name, field.name)
    assert tuple(a for city in cities for a in city.areas) == paper.areas
    assert sum(city.target_tiles for city in cities) == paper.target_tiles


@pytest.mark.parametrize("name", CITIES)
def test_australian_sources_are_the_documented_public_files(name):
    (area,) = load_recipe(RECIPES / f"{name}.yaml").areas
    assert area.osm.url == "https://download.geofabrik.de/australia-oceania/australia-latest.osm.pbf"
    population = area.population
    assert population.path.url.startswith(
        "https://www.abs.gov.au/statistics/standards/australian-statistical-geography-standard-asgs-edition-3/"
    ) and population.path.url.endswith("/MB_2021_AUST_SHP_GDA2020.zip")
    assert population.counts.url.startswith("https://www.abs.gov.au/census/guide-census-data/mesh-block-counts/2021/")
    assert (population.code_column, population.counts_code_column, population.persons_column) == (
        "MB_CODE21", "MB_CODE_2021", "Person")
    assert population.category_column == "MB_CAT21" and area.land_use == "census"
    assert [p.url for p in area.elevation.paths] == copernicus_glo30_urls(area.bbox)
    # where the hash cannot be known offline it is null, and the manifest records the file used
    assert all(f.sha256 is None for _, _, f in remote_files(load_recipe(RECIPES / f"{name}.yaml")))


def test_copernicus_tiles_are_named_by_their_south_west_corner():
    assert copernicus_glo30_url(-34, 151) == (
        "https://copernicus-dem-30m.s3.amazonaws.com/Copernicus_DSM_COG_10_S34_00_E151_00_DEM/"
        "Copernicus_DSM_COG_10_S34_00_E151_00_DEM.tif"
    )
    assert copernicus_glo30_url(45, -123).endswith("/Copernicus_DSM_COG_10_N45_00_W123_00_DEM.tif")
    # Brisbane, lat -27.75..-27.2: the tile whose south edge is -28
    assert [u.rsplit("/", 1)[1][22:36] for u in copernicus_glo30_urls((152.75, -27.75, 153.3, -27.2))] == [
        "S28_00_E152_00", "S28_00_E153_00"]


def test_world_recipe_names_every_file_by_upstream_url_and_hash():
    recipe = load_recipe(RECIPES / "world.yaml")
    files = remote_files(recipe)
    assert len(files) == sum(1 + (a.population is not None) + len(a.elevation.paths if a.elevation else ())
                             for a in recipe.areas)  # nothing is a bare local path
    for _, _, source in files:
        assert source.url.startswith("https://raw.githubusercontent.com/") and source.path.startswith("world/")
        if source.url.endswith(".osm.gz"):  # converted for the shared folder: its own hash
            assert source.sha256 is None and source.path_sha256 and source.path.endswith(".osm.pbf")
        else:
            assert source.sha256 and source.path_sha256 is None
    assert len({s.path for _, _, s in files}) == len(files)


def test_world_recipe_matches_the_local_data_root():
    root = shared_data_root()
    if root is None:
        pytest.skip("no local copy of the world files (set STREETLIB_DATA_ROOT)")
    for area, kind, source in remote_files(load_recipe(RECIPES / "world.yaml")):
        path = fetch(source, FetchOptions(data_root=root, offline=True, cache_dir="/nonexistent", progress=False))
        assert path == root / source.path, (area, kind)


def test_a_country_extract_is_streamed_with_the_same_streets(monkeypatch):
    # the paper recipes read Geofabrik's ~1 GB Australia extract: above PYROSM_MAX_BYTES it is
    # streamed by GDAL's OSM driver instead of loaded whole by pyrosm; here a small file stands in
    import streetlib.sources.osm as osm

    path = str(pyrosm_file("test.osm.pbf"))
    loaded = osm.read_streets(path=path, highway_types=PAPER_HIGHWAY_TYPES)
    monkeypatch.setattr(osm, "PYROSM_MAX_BYTES", 0)
    streamed = osm.read_streets(path=path, highway_types=PAPER_HIGHWAY_TYPES, bbox=(26.93, 60.52, 26.97, 60.54))
    assert streamed.crs == "EPSG:4326" and (streamed.geom_type == "LineString").all()
    assert set(streamed["highway"]) == set(loaded["highway"])
    utm = loaded.estimate_utm_crs()
    assert streamed.to_crs(utm).length.sum() == pytest.approx(loaded.to_crs(utm).length.sum(), rel=0.02)


# --------------------------------------------------------------------------- ABS Mesh Blocks


def write_xlsx(path: Path, sheets: list[list[list[object]]]) -> None:
    """A workbook with one worksheet per list of rows (openpyxl, as Excel would save it)."""
    import openpyxl

    book = openpyxl.Workbook()
    book.remove(book.active)
    for number, rows in enumerate(sheets, start=1):
        sheet = book.create_sheet(f"Sheet{number}")
        for r, row in enumerate(rows, start=1):
            for c, value in enumerate(row, start=1):
                sheet.cell(r, c, value)
    book.save(path)


def test_mesh_block_counts_workbook_is_read_like_the_abs_layout(tmp_path):
    header = ["MB_CODE_2021", "MB_CATEGORY_NAME_2021", "AREA_ALBERS_SQKM", "Dwelling", "Person", "State"]
    notes = [["Australian Bureau of Statistics"], [], ["Census of Population and Housing: Mesh Block Counts, 2021"],
             [], ["Table 1"], []]
    footer = [[], ["© Commonwealth of Australia 2022"]]
    write_xlsx(tmp_path / "counts.xlsx", [
        [["Contents"], ["Table 1", "New South Wales"]],
        notes + [header, ["10000010000", "Residential", 0.0209, 44, 63, 1], ["10000021000", "Commercial", 0.0829, 0, 0, 1]] + footer,
        notes + [header, [10000022000, "Commercial", 0.0388, 5, 6, 1], ["10000024000", "Residential", 0.0376, 15, 22, 1]] + footer,
    ])
    persons = read_counts(str(tmp_path / "counts.xlsx"), "MB_CODE_2021", "Person")
    assert persons.to_dict() == {"10000010000": 63.0, "10000021000": 0.0, "10000022000": 6.0, "10000024000": 22.0}
    with pytest.raises(StreetlibError, match="no header row with 'MB_CODE_2021' and 'Persons'"):
        read_counts(str(tmp_path / "counts.xlsx"), "MB_CODE_2021", "Persons")


def test_mesh_blocks_join_counts_and_categories(tmp_path):
    # two 500 m x 500 m blocks in UTM 56S (Sydney), written in GDA2020 like the ABS files
    x, y = 330_000.0, 6_250_000.0
    frame = gpd.GeoDataFrame(
        {"MB_CODE21": ["11205258900", "11205259000"], "MB_CAT21": ["Residential", "Parkland"]},
        geometry=[shapely.box(x, y, x + 500, y + 500), shapely.box(x + 500, y, x + 1000, y + 500)],
        crs="EPSG:32756",
    ).to_crs("EPSG:7844")
    frame.to_file(tmp_path / "mb.gpkg")
    (tmp_path / "counts.csv").write_text("MB_CODE_2021,Person\n11205258900,500\n11205259000,0\n99999999999,7\n")
    blocks = read_mesh_blocks(str(tmp_path / "mb.gpkg"), persons_column="Person", counts=str(tmp_path / "counts.csv"),
                              code_column="MB_CODE21", counts_code_column="MB_CODE_2021", category_column="MB_CAT21")
    np.testing.assert_allclose(blocks["density_per_km2"], [2000.0, 0.0], rtol=2e-3)  # 500 persons / 0.25 km²
    assert blocks["code"].tolist() == [legend.RESIDENTIAL, legend.PARKLAND]
    # a bbox reads only the blocks it meets (the national file is large)
    west, south, east, north = gpd.GeoSeries([shapely.box(x, y, x + 400, y + 400)], crs="EPSG:32756").to_crs(4326).total_bounds
    assert len(read_mesh_blocks(str(tmp_path / "mb.gpkg"), persons_column="Person", counts=str(tmp_path / "counts.csv"),
                                code_column="MB_CODE21", counts_code_column="MB_CODE_2021",
                                bbox=(west, south, east, north))) == 1
    (tmp_path / "other.csv").write_text("MB_CODE_2021,Person\n1,5\n")
    with pytest.raises(StreetlibError, match="no MB_CODE21 of .* matches a MB_CODE_2021"):
        read_mesh_blocks(str(tmp_path / "mb.gpkg"), persons_column="Person", counts=str(tmp_path / "other.csv"),
                         code_column="MB_CODE21", counts_code_column="MB_CODE_2021")
    with pytest.raises(StreetlibError, match="no column 'MB_CAT'.*MB_CAT21"):
        read_mesh_blocks(str(tmp_path / "mb.gpkg"), persons_column="Person", category_column="MB_CAT")


def test_mesh_block_categories_are_the_land_use_legend():
    names = ["Residential", "COMMERCIAL", "Hospital/Medical", "Primary Production", "Water", "NOUSUALRESIDENCE", None]
    assert land_use_codes(names).tolist() == [
        legend.RESIDENTIAL, legend.COMMERCIAL, legend.MEDICAL, legend.PRIMARY_PRODUCTION, legend.WATER,
        legend.OTHER, legend.OTHER]


@pytest.mark.parametrize(
    ("population", "message"),
    [
        ("{path: mb.gpkg, persons_column: Person}\n    land_use: census", "land_use: census needs population.category_column"),
        ("{path: mb.gpkg, persons_column: Person, counts: c.csv}", "needs code_column and counts_code_column"),
    ],
)
def test_census_recipe_mistakes_are_one_line(tmp_path, tiny_osm_xml, population, message):
    (tmp_path / "mb.gpkg").write_text("")
    (tmp_path / "c.csv").write_text("")
    (tmp_path / "r.yaml").write_text(f"name: t\nareas:\n  - name: a\n    osm: tiny.osm\n    population: {population}\n")
    with pytest.raises(StreetlibError, match=message):
        load_recipe(tmp_path / "r.yaml")


def test_population_points_become_cells_with_their_density(tmp_path):
    # a hexagonal lattice of points 300 m apart (each cell sqrt(3)/2 * 300² m²), in UTM 35N
    spacing = 300.0
    xy = [(500_000 + spacing * (c + 0.5 * (r % 2)), 6_670_000 + spacing * np.sqrt(3) / 2 * r)
          for r in range(8) for c in range(8)]
    lonlat = gpd.GeoSeries(gpd.points_from_xy(*zip(*xy)), crs="EPSG:32635").to_crs(4326)
    persons = np.arange(64) * 10
    (tmp_path / "hex.csv").write_text(
        "id,lon,lat,population\n" + "".join(f"{i},{p.x},{p.y},{n}\n" for i, (p, n) in enumerate(zip(lonlat, persons)))
    )
    cells = read_population_points(str(tmp_path / "hex.csv"), "population")
    hexagon_km2 = np.sqrt(3) / 2 * spacing**2 / 1e6
    interior = [r * 8 + c for r in range(1, 7) for c in range(1, 7)]
    np.testing.assert_allclose(cells.geometry.area.to_numpy()[interior] / 1e6, hexagon_km2, rtol=1e-3)
    np.testing.assert_allclose(cells["density_per_km2"] * cells.geometry.area / 1e6, persons, rtol=1e-9)
    assert cells.geometry.area.max() / 1e6 < 1.5 * hexagon_km2  # border cells are capped, not infinite
    assert not shapely.union_all(cells.geometry.values).is_empty and cells.geometry.is_valid.all()
    with pytest.raises(StreetlibError, match="no column 'people'"):
        read_population_points(str(tmp_path / "hex.csv"), "people")


def test_remote_sources_are_validated_when_the_recipe_loads(tmp_path):
    (tmp_path / "r.yaml").write_text("name: t\nareas:\n  - name: a\n    osm: {url: 'https://x.org/a.pbf', sha256: abc}\n")
    with pytest.raises(StreetlibError, match=r"areas\[0\]\.osm: sha256 must be 64 hexadecimal digits"):
        load_recipe(tmp_path / "r.yaml")
    (tmp_path / "r.yaml").write_text("name: t\nareas:\n  - name: a\n    osm: [a.pbf]\n")
    with pytest.raises(StreetlibError, match=r"'areas\[0\]\.osm' must be a path or a mapping"):
        load_recipe(tmp_path / "r.yaml")
    (tmp_path / "r.yaml").write_text("name: t\nareas:\n  - name: a\n    osm: {url: 'https://x.org/a.pbf', sha256: ''}\n")
    assert load_recipe(tmp_path / "r.yaml").areas[0].osm == RemoteFile(url="https://x.org/a.pbf")
