"""Rasterization on hand-made geometries with known pixel answers."""

from __future__ import annotations

import geopandas as gpd
import numpy as np
import shapely
from rasterio.transform import from_origin

from streetlib import legend
from streetlib.rasterize import (
    land_use_from_buildings,
    population_proxy,
    rasterize_density,
    rasterize_land_use,
    rasterize_streets,
)

RES = 5.0
WEST, NORTH = 500_000.0, 6_000_000.0
TRANSFORM = from_origin(WEST, NORTH, RES, RES)
SHAPE = (64, 64)


def y_of_row(row: int) -> float:
    """The CRS y of the centre of pixel row ``row``."""
    return NORTH - (row + 0.5) * RES


def x_of_col(col: int) -> float:
    return WEST + (col + 0.5) * RES


def test_street_along_known_row_lands_on_that_row_three_pixels_wide():
    line = shapely.LineString([(WEST - 50, y_of_row(20)), (WEST + 400, y_of_row(20))])
    image = rasterize_streets([line], TRANSFORM, SHAPE)
    assert image.dtype == np.uint8 and set(np.unique(image)) == {0, 255}
    rows = np.flatnonzero(image.any(axis=1))
    assert rows.tolist() == [19, 20, 21]
    assert (image[19:22] == 255).all()


def test_width_is_three_pixels_wherever_the_line_falls_within_a_pixel():
    for offset in (0.0, 1.2, 2.49, -2.4):
        line = shapely.LineString([(x_of_col(30) + offset, NORTH + 10), (x_of_col(30) + offset, NORTH - 400)])
        image = rasterize_streets([line], TRANSFORM, SHAPE)
        assert (image > 0).sum(axis=1).tolist() == [3] * SHAPE[0], offset
        assert np.flatnonzero(image[10]).tolist() == [29, 30, 31]


def test_width_parameter_and_empty_input():
    line = shapely.LineString([(WEST, y_of_row(10)), (WEST + 320, y_of_row(10))])
    assert np.flatnonzero(rasterize_streets([line], TRANSFORM, SHAPE, width_px=5).any(axis=1)).tolist() == [8, 9, 10, 11, 12]
    assert not rasterize_streets([], TRANSFORM, SHAPE).any()


def test_land_use_codes_land_inside_their_polygons_small_over_large_water_last():
    residential = shapely.box(WEST, NORTH - 320, WEST + 320, NORTH)  # whole tile
    park = shapely.box(x_of_col(10) - 2.5, y_of_row(20) - 2.5, x_of_col(19) + 2.5, y_of_row(11) + 2.5)
    lake = shapely.box(x_of_col(40) - 2.5, y_of_row(50) - 2.5, x_of_col(49) + 2.5, y_of_row(41) + 2.5)
    polygons = gpd.GeoDataFrame(
        {"code": [legend.PARKLAND, legend.WATER, legend.RESIDENTIAL]}, geometry=[park, lake, residential]
    )
    sea = [shapely.box(WEST, NORTH - 320, WEST + 20, NORTH - 300)]
    image = rasterize_land_use(polygons, TRANSFORM, SHAPE, sea=sea)
    assert image.dtype == np.uint8
    assert (image[11:21, 10:20] == legend.PARKLAND).all()
    assert (image[41:51, 40:50] == legend.WATER).all()
    assert (image[60:64, 0:4] == legend.WATER).all()  # sea drawn over residential
    assert image[30, 30] == legend.RESIDENTIAL
    assert (image == legend.PARKLAND).sum() == 100


def test_bands_align_pixel_for_pixel():
    square = shapely.box(x_of_col(5) - 2.5, y_of_row(8) - 2.5, x_of_col(8) + 2.5, y_of_row(5) + 2.5)
    census = gpd.GeoDataFrame({"density_per_km2": [1234.0]}, geometry=[square])
    landuse = rasterize_land_use(gpd.GeoDataFrame({"code": [legend.COMMERCIAL]}, geometry=[square]), TRANSFORM, SHAPE)
    density = rasterize_density(census, TRANSFORM, SHAPE)
    assert density.dtype == np.float32
    np.testing.assert_array_equal(density > 0, landuse == legend.COMMERCIAL)
    assert density[5, 5] == np.float32(1234.0)


def test_population_proxy_counts_residential_floor_area():
    # one 100 x 100 m residential block of 4 levels: 40 000 m² floor area / 40 m² per person = 1000 persons
    block = shapely.box(WEST + 100, NORTH - 200, WEST + 200, NORTH - 100)
    buildings = gpd.GeoDataFrame(
        {"levels": [4.0], "residential": [True], "generic": [False]}, geometry=[block]
    )
    landuse = np.full((128, 128), legend.RESIDENTIAL, dtype=np.uint8)
    density = population_proxy(buildings, landuse, from_origin(WEST, NORTH, RES, RES), floor_area_per_person_m2=40.0)
    persons = density.sum() * (RES * RES) / 1e6
    assert density.dtype == np.float32 and (density >= 0).all()
    assert abs(persons - 1000.0) / 1000.0 < 0.02
    # generic building=yes counts only on residential land
    generic = buildings.assign(residential=[False], generic=[True])
    commercial = np.full_like(landuse, legend.COMMERCIAL)
    assert population_proxy(generic, commercial, TRANSFORM).sum() == 0


def _footprint(col: int, row: int, size_px: int = 2) -> shapely.Polygon:
    """A building footprint covering pixels [row, row + size) x [col, col + size)."""
    return shapely.box(WEST + col * RES, NORTH - (row + size_px) * RES, WEST + (col + size_px) * RES, NORTH - row * RES)


def test_unmapped_land_near_buildings_takes_the_land_use_they_imply():
    park = shapely.box(WEST, NORTH - 320, WEST + 50, NORTH)  # columns 0-9, all rows
    landuse = rasterize_land_use(gpd.GeoDataFrame({"code": [legend.PARKLAND]}, geometry=[park]), TRANSFORM, SHAPE)
    buildings = gpd.GeoDataFrame(
        {"code": [legend.RESIDENTIAL, legend.COMMERCIAL, legend.OTHER]},
        geometry=[_footprint(12, 10), _footprint(40, 40), _footprint(40, 5)],  # a house, an office, a shed
    )
    before = landuse.copy()
    out = land_use_from_buildings(landuse, buildings, TRANSFORM, reach_m=25.0)
    np.testing.assert_array_equal(landuse, before)  # input not modified
    assert out[10, 12] == legend.RESIDENTIAL and out[10, 16] == legend.RESIDENTIAL  # footprint, 15 m away
    assert out[10, 20] == legend.OTHER  # 35 m from the house: open land stays open
    assert out[41, 41] == legend.COMMERCIAL and out[46, 41] == legend.COMMERCIAL
    assert out[6, 41] == legend.OTHER  # a shed implies nothing
    assert (out[:, :10] == legend.PARKLAND).all()  # mapped land use is never changed
    assert (land_use_from_buildings(landuse, buildings, TRANSFORM, reach_m=0) == landuse).all()


def test_buildings_just_outside_the_tile_reach_into_it():
    outside = gpd.GeoDataFrame({"code": [legend.INDUSTRIAL]}, geometry=[_footprint(-3, 30)])  # 3 px west of the tile
    out = land_use_from_buildings(np.zeros(SHAPE, np.uint8), outside, TRANSFORM, reach_m=25.0)
    assert out[30, 0] == legend.INDUSTRIAL and out[30, 3] == legend.INDUSTRIAL and out[30, 10] == legend.OTHER


def test_generic_buildings_count_on_residential_land_told_from_buildings():
    # a block of untyped building=yes houses with no land-use polygon: before, it read 0 people
    houses = [_footprint(20 + 4 * i, 20 + 4 * j) for i in range(5) for j in range(5)]
    buildings = gpd.GeoDataFrame(
        {"levels": [2.0] * 25, "residential": [False] * 25, "generic": [True] * 25, "code": [legend.RESIDENTIAL] * 25},
        geometry=houses,
    )
    unmapped = np.zeros(SHAPE, np.uint8)
    assert population_proxy(buildings, unmapped, TRANSFORM).sum() == 0
    told = land_use_from_buildings(unmapped, buildings, TRANSFORM)
    assert population_proxy(buildings, told, TRANSFORM).sum() > 0
