"""Condition adherence (streetlib.adherence): streets vs water, land use, population, slope."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
import shapely
from rasterio.transform import from_origin

from streetlib import adherence as A
from streetlib.errors import StreetlibError
from streetlib.legend import PARKLAND, RESIDENTIAL, WATER
from streetlib.metrics import MetricWarning

RES_M = 5.0
SIZE = 64  # 320 m x 320 m tiles keep the tests fast
TRANSFORM = from_origin(1000.0, 1000.0 + SIZE * RES_M, RES_M, RES_M)  # north-up, origin at (1000, 1000)


def raster_with_rows(rows: list[int], size: int = SIZE) -> np.ndarray:
    """Horizontal 3-px streets centred on the given rows."""
    streets = np.zeros((size, size), dtype=np.uint8)
    for r in rows:
        streets[r - 1 : r + 2, :] = 255
    return streets


def graph_with_lines(lines: list[list[tuple[float, float]]], transform=None) -> nx.Graph:
    G = nx.Graph(crs="EPSG:32633")
    if transform is not None:
        G.graph["transform"] = transform
    for k, coords in enumerate(lines):
        line = shapely.LineString(coords)
        G.add_node((k, 0), x=coords[0][0], y=coords[0][1])
        G.add_node((k, 1), x=coords[-1][0], y=coords[-1][1])
        G.add_edge((k, 0), (k, 1), length=line.length, geometry=line)
    return G


def test_raster_length_per_pixel():
    length = A.street_length_per_pixel(raster_with_rows([10]), resolution_m=RES_M)
    # one 3-px stroke across 64 px stands for 64 x 5 m = 320 m of centre line
    assert length.sum() == pytest.approx(SIZE * RES_M)


def test_graph_length_per_pixel_is_exact_and_matches_its_raster():
    y = 1000.0 + (SIZE - 10.5) * RES_M  # centre of row 10
    G = graph_with_lines([[(1000.0, y), (1000.0 + SIZE * RES_M, y)], [(1100.0, 1010.0), (1200.0, 1110.0)]])
    length = A.street_length_per_pixel(G, shape=(SIZE, SIZE), transform=TRANSFORM)
    assert length.sum() == pytest.approx(SIZE * RES_M + 100 * math.sqrt(2))
    assert length[10].sum() == pytest.approx(SIZE * RES_M)  # the horizontal street lies in row 10
    # outside parts are dropped
    outside = graph_with_lines([[(0.0, 0.0), (500.0, 0.0)]])
    assert A.street_length_per_pixel(outside, shape=(SIZE, SIZE), transform=TRANSFORM).sum() == 0


def test_graph_needs_a_transform():
    G = graph_with_lines([[(1000.0, 1100.0), (1300.0, 1100.0)]])
    with pytest.raises(StreetlibError, match="transform"):
        A.street_share_on_water(G, np.zeros((SIZE, SIZE), np.uint8))
    G.graph["transform"] = TRANSFORM  # taken from the graph when not passed
    assert A.street_share_on_water(G, np.zeros((SIZE, SIZE), np.uint8)) == 0.0


def test_share_on_water():
    landuse = np.full((SIZE, SIZE), RESIDENTIAL, dtype=np.uint8)
    landuse[:, :16] = WATER  # a quarter of every street row runs over water
    assert A.street_share_on_water(raster_with_rows([10, 40]), landuse) == pytest.approx(0.25)
    landuse[:] = RESIDENTIAL
    assert A.street_share_on_water(raster_with_rows([10]), landuse) == 0.0
    with pytest.warns(MetricWarning):
        assert math.isnan(A.street_share_on_water(np.zeros((SIZE, SIZE), np.uint8), landuse))


def test_share_on_water_graph_and_raster_agree():
    landuse = np.full((SIZE, SIZE), RESIDENTIAL, dtype=np.uint8)
    landuse[:, :16] = WATER
    y = 1000.0 + (SIZE - 10.5) * RES_M
    G = graph_with_lines([[(1000.0, y), (1000.0 + SIZE * RES_M, y)]])
    assert A.street_share_on_water(G, landuse, transform=TRANSFORM) == pytest.approx(0.25)


def test_density_by_land_use():
    landuse = np.full((SIZE, SIZE), RESIDENTIAL, dtype=np.uint8)
    landuse[32:, :] = PARKLAND
    density = A.street_density_by_land_use(raster_with_rows([10, 20]), landuse)
    # residential half: 2 x 320 m on 320 m x 160 m = 0.64 km / 0.0512 km²
    assert density["residential"] == pytest.approx(0.64 / 0.0512)
    assert density["parkland"] == 0.0
    assert math.isnan(density["water"])  # absent class
    assert set(density) == {"other", "residential", "commercial", "industrial", "parkland", "education",
                            "hospital/medical", "transport", "water", "primary production"}


def test_population_correlation():
    size = 128
    population = np.repeat(np.linspace(0, 10_000, size, dtype=np.float32)[:, None], size, axis=1)
    # streets denser where population is higher (rows further down)
    rows = [r for r in range(2, size - 2) if (r % 16) < 1 + (r * 12) // size]
    streets = raster_with_rows(rows, size)
    rho = A.population_street_correlation(streets, population, cell_px=16)
    assert rho > 0.8
    assert A.population_street_correlation(streets, population[::-1].copy(), cell_px=16) < -0.8
    with pytest.warns(MetricWarning):
        assert math.isnan(A.population_street_correlation(streets, np.ones((size, size)), cell_px=16))


def test_slope_correlation_and_density_by_slope():
    size = 128
    cols = np.arange(size, dtype=np.float64)
    # flat in the left half, 20 % grade (11.3°) in the right half
    elevation = np.repeat(np.where(cols < 64, 0.0, (cols - 64) * RES_M * 0.2)[None, :], size, axis=0)
    streets = np.zeros((size, size), dtype=np.uint8)
    for r in range(4, size, 12):
        streets[r - 1 : r + 2, :60] = 255  # streets only on the flat half
    assert A.slope_street_correlation(streets, elevation, cell_px=16) < -0.5
    by_slope = A.street_density_by_slope(streets, elevation)
    assert by_slope["slope_0_2deg"] > 0 and by_slope["slope_10_20deg"] == 0.0
    assert math.isnan(by_slope["slope_20_90deg"])
    with pytest.warns(MetricWarning):
        assert math.isnan(A.slope_street_correlation(streets, np.zeros((size, size)), cell_px=16))


def test_condition_adherence_row():
    landuse = np.full((SIZE, SIZE), RESIDENTIAL, dtype=np.uint8)
    landuse[:, :8] = WATER
    population = np.random.default_rng(0).uniform(0, 5000, (SIZE, SIZE)).astype(np.float32)
    elevation = np.random.default_rng(1).uniform(0, 5, (SIZE, SIZE)).astype(np.float32)
    row = A.condition_adherence(raster_with_rows([10, 30, 50]), landuse=landuse, population=population,
                                elevation=elevation, cell_px=16)
    assert row["water_street_share"] == pytest.approx(0.125)
    assert "street_density_hospital_medical_km_per_km2" in row
    assert -1 <= row["population_street_spearman"] <= 1 and -1 <= row["slope_street_spearman"] <= 1
    assert all(isinstance(v, float) for v in row.values())
    only_land_use = A.condition_adherence(raster_with_rows([10]), landuse=landuse)
    assert "population_street_spearman" not in only_land_use
    with pytest.raises(StreetlibError, match="shape"):
        A.condition_adherence(raster_with_rows([10]), landuse=landuse, population=population[:32])
