"""The tile grid: metric CRS, tile size, stride and per-tile transforms."""

from __future__ import annotations

import pytest

from streetlib.tiles import WEB_MERCATOR, local_crs, make_tiles, project_bounds

HELSINKI = (24.935, 60.164, 24.953, 60.179)


def test_utm_zone_and_web_mercator():
    assert local_crs(HELSINKI) == "EPSG:32635"
    assert local_crs((151.1, -33.9, 151.3, -33.8)) == "EPSG:32756"  # Sydney
    assert local_crs(HELSINKI, "web_mercator") == WEB_MERCATOR


def test_projected_bounds_are_metres_inside_the_lonlat_box():
    minx, miny, maxx, maxy = project_bounds(HELSINKI, "EPSG:32635")
    assert 900 < maxx - minx < 1000  # 0.018 degrees of longitude at 60 N
    assert 1600 < maxy - miny < 1700
    # web mercator stretches by about 1 / cos(60 deg) = 2 (the UTM box is a little
    # narrower than the lon/lat box: grid convergence tilts it)
    merc = project_bounds(HELSINKI, WEB_MERCATOR)
    assert (merc[2] - merc[0]) / (maxx - minx) == pytest.approx(2.0, rel=0.08)


def test_tiles_cover_the_bounds_with_stride_and_exact_transforms():
    tiles = make_tiles("a", (1000.0, 2000.0, 1000.0 + 1000.0, 2000.0 + 700.0), "EPSG:32635",
                       tile_size_px=64, resolution_m=5.0, stride_px=32)
    # 320 m tiles every 160 m: (1000 - 320) / 160 + 1 = 5 columns, (700 - 320) / 160 + 1 = 3 rows
    assert len(tiles) == 15
    first = tiles[0]
    assert first.bounds == (1000.0, 2000.0, 1320.0, 2320.0)
    assert first.transform.a == 5.0 and first.transform.e == -5.0
    assert first.transform * (0, 0) == (1000.0, 2320.0)
    assert tiles[1].bounds[0] == 1160.0
    assert len({t.id for t in tiles}) == 15
    assert all(t.bounds[2] <= 2000.0 and t.bounds[3] <= 2700.0 for t in tiles)


def test_area_smaller_than_a_tile_gives_no_tiles():
    assert make_tiles("a", (0.0, 0.0, 100.0, 100.0), "EPSG:32635", tile_size_px=64, resolution_m=5.0) == []
