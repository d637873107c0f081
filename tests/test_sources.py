"""OSM readers: .osm.pbf (pyrosm), .osm and .osm.bz2 (osmnx), Overpass on loopback."""

from __future__ import annotations

import bz2

import numpy as np
import pytest
import shapely

from streetlib import legend
from streetlib.errors import StreetlibError
from streetlib.recipe import PAPER_HIGHWAY_TYPES
from streetlib.sources.landuse import classify_land_use, read_coastline, read_land_use, sea_polygons
from streetlib.sources.osm import read_streets


def test_pbf_streets_are_filtered_to_the_paper_types(helsinki_pbf):
    streets = read_streets(path=str(helsinki_pbf), highway_types=PAPER_HIGHWAY_TYPES)
    assert len(streets) > 300
    assert set(streets["highway"]) <= set(PAPER_HIGHWAY_TYPES)
    assert "footway" not in set(streets["highway"])
    assert (streets.geom_type == "LineString").all() and streets.crs == "EPSG:4326"


def test_recipe_can_change_the_highway_list(helsinki_pbf):
    streets = read_streets(path=str(helsinki_pbf), highway_types=["primary"])
    assert set(streets["highway"]) == {"primary"}


@pytest.mark.parametrize("compress", [False, True])
def test_xml_and_bz2_files_read_the_same_streets(tiny_osm_xml, compress):
    path = tiny_osm_xml
    if compress:
        path = tiny_osm_xml.with_suffix(".osm.bz2")
        path.write_bytes(bz2.compress(tiny_osm_xml.read_bytes()))
    streets = read_streets(path=str(path), highway_types=PAPER_HIGHWAY_TYPES)
    assert sorted(streets["highway"]) == ["primary", "residential"]  # the footway is dropped
    land_use = read_land_use(path=str(path))
    assert land_use["code"].tolist() == [legend.PARKLAND]


def test_unreadable_osm_file_is_one_clear_error(tmp_path):
    bad = tmp_path / "broken.osm.pbf"
    bad.write_bytes(b"not a protobuf")
    with pytest.raises(StreetlibError, match="cannot read OSM file"):
        read_streets(path=str(bad), highway_types=PAPER_HIGHWAY_TYPES)


def test_land_use_rules_map_osm_tags_to_the_shared_table():
    import geopandas as gpd

    features = gpd.GeoDataFrame(
        {
            "landuse": ["residential", "retail", "industrial", None, "farmland", "residential", None],
            "leisure": [None, None, None, "park", None, None, None],
            "amenity": [None, None, None, None, None, "school", None],
            "natural": [None, None, None, None, None, None, "water"],
        },
        geometry=[shapely.box(0, 0, 1, 1)] * 7,
    )
    assert classify_land_use(features).tolist() == [
        legend.RESIDENTIAL, legend.COMMERCIAL, legend.INDUSTRIAL, legend.PARKLAND,
        legend.PRIMARY_PRODUCTION, legend.EDUCATION, legend.WATER,
    ]


def test_sea_lies_right_of_the_coastline():
    box = shapely.box(0, 0, 100, 100)
    # coastline running north along x = 60: land on the left (west), sea on the right (east)
    coast = shapely.LineString([(60, -10), (60, 110)])
    sea = sea_polygons([coast], box)
    assert len(sea) == 1 and sea[0].bounds == (60.0, 0.0, 100.0, 100.0)
    assert sea_polygons([shapely.LineString([(200, 0), (200, 10)])], box) == []


def test_helsinki_has_coastline_and_water(helsinki_pbf):
    assert len(read_coastline(path=str(helsinki_pbf))) > 0
    codes = read_land_use(path=str(helsinki_pbf))["code"].to_numpy()
    assert (codes == legend.WATER).any() and (codes == legend.RESIDENTIAL).any()


def test_bbox_without_file_queries_overpass_via_osmnx(overpass):
    streets = read_streets(bbox=(24.93, 60.16, 24.97, 60.19), highway_types=PAPER_HIGHWAY_TYPES)
    assert streets["highway"].tolist() == ["residential"]
    assert overpass.RequestHandlerClass.requests and "highway" in overpass.RequestHandlerClass.requests[-1]
    np.testing.assert_allclose(streets.geometry.iloc[0].coords[0], (24.94, 60.17))


def test_unreachable_overpass_names_the_url_and_the_offline_way():
    import osmnx

    saved = osmnx.settings.overpass_url, osmnx.settings.overpass_rate_limit, osmnx.settings.use_cache
    osmnx.settings.overpass_url = "http://127.0.0.1:9/api"  # discard port: nothing listens
    osmnx.settings.overpass_rate_limit, osmnx.settings.use_cache = False, False
    try:
        with pytest.raises(StreetlibError, match=r"127\.0\.0\.1:9/api.*download an \.osm\.pbf"):
            read_streets(bbox=(24.93, 60.16, 24.97, 60.19), highway_types=PAPER_HIGHWAY_TYPES)
    finally:
        osmnx.settings.overpass_url, osmnx.settings.overpass_rate_limit, osmnx.settings.use_cache = saved


@pytest.mark.parametrize("where", [["--bbox", "24.935,60.165,24.965,60.185"], ["--place", "Testplace"]])
def test_design_without_a_recipe_reads_the_region_online(overpass, nominatim, tmp_path, monkeypatch, where):
    import pandas as pd

    from streetlib.cli import main

    monkeypatch.delenv("STREETLIB_OFFLINE", raising=False)
    assert main(["design", *where, "-n", "1", "--out", str(tmp_path), "--quiet"]) == 0
    table = pd.read_csv(tmp_path / "metrics.csv", index_col="layout")
    assert list(table.index) == ["real", "design_00"]
    # the real streets are the stand-in's one residential way (the footway is not a street type): 1.1 km
    assert table.at["real", "total_street_length_m"] == pytest.approx(1110, rel=0.1)
    assert any("highway" in query for query in overpass.RequestHandlerClass.requests)


def test_design_without_a_recipe_offline_is_one_line(monkeypatch, capsys):
    from streetlib.cli import main

    monkeypatch.setenv("STREETLIB_OFFLINE", "1")
    assert main(["design", "--place", "Kouvola, Finland", "--out", "unused"]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "offline" in error and "--recipe" in error


def test_an_unknown_place_is_one_line(monkeypatch):
    import osmnx

    from streetlib.sources.osm import geocode_bbox

    saved = osmnx.settings.nominatim_url
    osmnx.settings.nominatim_url = "http://127.0.0.1:9/"  # nothing listens
    try:
        with pytest.raises(StreetlibError, match=r"cannot geocode 'Nowhere'.*--bbox"):
            geocode_bbox("Nowhere")
    finally:
        osmnx.settings.nominatim_url = saved
