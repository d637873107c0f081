"""Elevation from GeoTIFF and SRTM .hgt (plain and zipped); population from census polygons."""

from __future__ import annotations

import zipfile

import geopandas as gpd
import numpy as np
import pytest
import rasterio
import shapely
from rasterio.transform import from_origin

from streetlib.errors import StreetlibError
from streetlib.sources.elevation import elevation_on_grid
from streetlib.sources.population import read_census
from streetlib.tiles import local_crs, project_bounds

BBOX = (24.935, 60.164, 24.953, 60.179)


def _tile_grid():
    crs = local_crs(BBOX)
    minx, miny, _, _ = project_bounds(BBOX, crs)
    return from_origin(minx, miny + 320, 5.0, 5.0), (64, 64), crs


def _ramp_geotiff(path, crs="EPSG:4326"):
    # elevation = 1000 * (lon - 24.9): a ramp rising to the east
    lons = np.linspace(24.9, 25.0, 200, endpoint=False) + 0.0005 / 2
    data = np.tile(((lons - 24.9) * 1000).astype(np.float32), (100, 1))
    with rasterio.open(path, "w", driver="GTiff", width=200, height=100, count=1, dtype="float32",
                       crs=crs, transform=from_origin(24.9, 60.2, 0.0005, 0.0005)) as dst:
        dst.write(data, 1)


def test_geotiff_dem_is_resampled_onto_the_tile_grid(tmp_path):
    _ramp_geotiff(tmp_path / "dem.tif")
    transform, shape, crs = _tile_grid()
    elevation = elevation_on_grid((str(tmp_path / "dem.tif"),), transform, shape, crs)
    assert elevation.dtype == np.float32 and elevation.shape == shape
    assert not np.isnan(elevation).any()
    assert 35 < elevation.mean() < 55  # the tile sits at about lon 24.94
    assert (np.diff(elevation.mean(axis=0)) > 0).all()  # rising to the east


def test_srtm_hgt_plain_and_zipped(tmp_path):
    # an SRTM3 tile is 1201 x 1201 big-endian int16, named by its south-west corner
    rows = np.arange(1201, dtype=np.int16)[:, None].repeat(1201, axis=1)  # 0 m at the north edge
    hgt = tmp_path / "N60E024.hgt"
    rows.astype(">i2").tofile(hgt)
    with zipfile.ZipFile(tmp_path / "N60E024.hgt.zip", "w") as archive:
        archive.write(hgt, "N60E024.hgt")
    transform, shape, crs = _tile_grid()
    plain = elevation_on_grid((str(hgt),), transform, shape, crs)
    zipped = elevation_on_grid((str(tmp_path / "N60E024.hgt.zip"),), transform, shape, crs)
    np.testing.assert_array_equal(plain, zipped)
    # lat 60.165-60.17 lies about (61 - 60.17) * 1200 = 1000 rows below the north edge
    assert 980 < plain.mean() < 1020


def test_unreadable_dem_is_one_clear_error(tmp_path):
    (tmp_path / "bad.tif").write_bytes(b"nope")
    transform, shape, crs = _tile_grid()
    with pytest.raises(StreetlibError, match="cannot read DEM"):
        elevation_on_grid((str(tmp_path / "bad.tif"),), transform, shape, crs)


def test_census_density_is_persons_per_square_kilometre(tmp_path):
    crs = local_crs(BBOX)
    minx, miny, _, _ = project_bounds(BBOX, crs)
    blocks = gpd.GeoDataFrame(
        {"Person": [500, 0]},
        geometry=[shapely.box(minx, miny, minx + 500, miny + 500), shapely.box(minx + 500, miny, minx + 1000, miny + 500)],
        crs=crs,
    ).to_crs("EPSG:4326")
    blocks.to_file(tmp_path / "mb.gpkg")
    census = read_census(str(tmp_path / "mb.gpkg"), "Person")
    np.testing.assert_allclose(census["density_per_km2"], [2000.0, 0.0], rtol=1e-3)  # 500 / 0.25 km²
    with pytest.raises(StreetlibError, match="no column 'Persons'.*Person"):
        read_census(str(tmp_path / "mb.gpkg"), "Persons")


def test_recipe_with_census_and_dem_records_them_in_the_manifest(tmp_path, tiny_osm_xml):
    from streetlib.dataset import build_dataset
    from streetlib.recipe import load_recipe
    from streetlib.tileset import read_tile

    _ramp_geotiff(tmp_path / "dem.tif")
    gpd.GeoDataFrame({"Person": [1000]}, geometry=[shapely.box(24.93, 60.16, 24.97, 60.18)], crs="EPSG:4326").to_file(
        tmp_path / "mb.gpkg"
    )
    (tmp_path / "r.yaml").write_text(
        "name: t\ntile_size_px: 64\nareas:\n  - name: a\n    osm: tiny.osm\n"
        "    population: {path: mb.gpkg, persons_column: Person}\n    elevation: {paths: [dem.tif]}\n"
    )
    manifest = build_dataset(load_recipe(tmp_path / "r.yaml"), tmp_path / "out", progress=False)
    assert manifest["areas"][0]["flags"] == {"population": "census", "elevation": "dem"}
    assert {s["kind"] for s in manifest["sources"]} == {"osm", "population", "elevation"}
    tile = read_tile(tmp_path / "out", manifest["tiles"][0]["id"])
    area_km2 = gpd.GeoSeries([shapely.box(24.93, 60.16, 24.97, 60.18)], crs="EPSG:4326").to_crs(tile.crs).area[0] / 1e6
    np.testing.assert_allclose(tile.population, 1000 / area_km2, rtol=1e-3)
    assert tile.elevation.min() > 20 and manifest["tiles"][0]["flags"] == []
