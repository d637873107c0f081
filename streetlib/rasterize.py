"""Streets, land use, population and elevation burned onto one tile grid.

Every function takes geometries already in the tile's CRS plus the tile's
affine ``transform`` and ``shape`` (rows, cols), and returns a new array on
exactly that grid, so the bands of a tile align pixel for pixel. Conventions
(docs/design.md, "Rasters"): streets uint8 255/0; land use uint8 codes of
:mod:`streetlib.legend`; population float32 persons per km²; elevation
float32 metres.
"""

from __future__ import annotations

from collections.abc import Iterable

import cv2
import geopandas as gpd
import numpy as np
import shapely
from rasterio.features import rasterize
from rasterio.transform import Affine
from scipy import ndimage

from streetlib import legend

STREET = 255


def rasterize_streets(
    lines: Iterable[shapely.Geometry], transform: Affine, shape: tuple[int, int], *, width_px: int = 3
) -> np.ndarray:
    """Burn street centre lines as strokes ``width_px`` pixels wide.

    The centre line is burned one pixel wide by GDAL's line rasteriser (the
    pixels the line passes through), then dilated by a ``width_px`` square, so
    a street along a row or column is exactly ``width_px`` pixels across,
    whatever its sub-pixel position (a buffered polygon would be 2 or 4 pixels
    wide depending on where the line falls between pixel centres).

    Parameters
    ----------
    lines : LineStrings in the tile CRS
    transform : the tile's affine transform (north up)
    shape : (rows, cols)
    width_px : odd stroke width in pixels (docs/design.md: 3 at 5 m/px)

    Returns
    -------
    ndarray of uint8, shape ``shape``: 255 on streets, 0 elsewhere.
    """
    geometries = [g for g in lines if g is not None and not g.is_empty]
    if not geometries:
        return np.zeros(shape, dtype=np.uint8)
    centre = rasterize(
        ((g, 1) for g in geometries), out_shape=shape, transform=transform, fill=0, dtype="uint8"
    )
    kernel = np.ones((width_px, width_px), dtype=np.uint8)
    return (cv2.dilate(centre, kernel) * STREET).astype(np.uint8)


def rasterize_land_use(
    polygons: gpd.GeoDataFrame,
    transform: Affine,
    shape: tuple[int, int],
    *,
    sea: Iterable[shapely.Geometry] = (),
) -> np.ndarray:
    """Burn land-use polygons (column ``code``) and sea polygons.

    Smaller polygons are drawn over larger ones (a park inside a residential
    zone stays a park), and water is drawn last, over everything. A pixel
    takes the polygon that contains its centre.

    Returns
    -------
    ndarray of uint8, shape ``shape``, codes of :mod:`streetlib.legend`;
    ``legend.OTHER`` (0) where no polygon lies.
    """
    out = np.zeros(shape, dtype=np.uint8)
    if len(polygons):
        frame = polygons.assign(_area=polygons.geometry.area, _water=polygons["code"] == legend.WATER)
        frame = frame.sort_values(["_water", "_area"], ascending=[True, False])
        shapes = [(g, int(c)) for g, c in zip(frame.geometry, frame["code"]) if not g.is_empty]
        if shapes:
            # rasterio burns in order, later shapes over earlier ones
            out = rasterize(shapes, out_shape=shape, transform=transform, fill=0, dtype="uint8")
    sea = [g for g in sea if not g.is_empty]
    if sea:
        water = rasterize(((g, 1) for g in sea), out_shape=shape, transform=transform, fill=0, dtype="uint8")
        out[water == 1] = legend.WATER
    return out


def land_use_from_buildings(
    land_use: np.ndarray, buildings: gpd.GeoDataFrame, transform: Affine, *, reach_m: float = 25.0
) -> np.ndarray:
    """Built-up land that no land-use polygon covers, told apart from open land by its buildings.

    Most OSM extracts map buildings far more completely than land-use polygons: a
    dense block of houses without a ``landuse=residential`` polygon would read as
    "other", like a field. Here every ``legend.OTHER`` pixel within ``reach_m`` of a
    building footprint takes the land use that the nearest such building implies
    (column ``code``: homes and untyped buildings residential, shops and offices
    commercial, and so on; buildings that imply nothing are ignored). Mapped land
    use is never changed.

    Parameters
    ----------
    land_use : uint8 (rows, cols) codes of :mod:`streetlib.legend` (not modified)
    buildings : columns ``code`` (uint8) and geometry, in the tile CRS; buildings up to
        ``reach_m`` outside the tile count too
    transform : the tile's affine transform
    reach_m : how far from a footprint land counts as built up (0: no inference)

    Returns
    -------
    uint8 array like ``land_use``.
    """
    out = land_use.copy()
    telling = buildings[buildings["code"] != legend.OTHER] if len(buildings) else buildings
    if reach_m <= 0 or not len(telling) or not (land_use == legend.OTHER).any():
        return out
    resolution_m = abs(transform.a)
    margin = int(np.ceil(reach_m / resolution_m))
    rows, cols = land_use.shape
    # burned on a grid with a margin, so buildings just outside the tile reach into it
    grid = transform * Affine.translation(-margin, -margin)
    shapes = [(g, int(c)) for g, c in zip(telling.geometry, telling["code"]) if not g.is_empty]
    codes = rasterize(shapes, out_shape=(rows + 2 * margin, cols + 2 * margin), transform=grid, fill=0,
                      dtype="uint8", all_touched=True)
    if not codes.any():
        return out
    distance_px, (near_r, near_c) = ndimage.distance_transform_edt(codes == 0, return_indices=True)
    nearest = codes[near_r, near_c][margin : margin + rows, margin : margin + cols]
    built_up = distance_px[margin : margin + rows, margin : margin + cols] * resolution_m <= reach_m
    fill = (out == legend.OTHER) & built_up
    out[fill] = nearest[fill]
    return out


def rasterize_density(
    census: gpd.GeoDataFrame, transform: Affine, shape: tuple[int, int]
) -> np.ndarray:
    """Burn census polygons' ``density_per_km2`` (persons per km²).

    Returns
    -------
    ndarray of float32, shape ``shape``; 0 outside every polygon.
    """
    shapes = [(g, float(d)) for g, d in zip(census.geometry, census["density_per_km2"]) if not g.is_empty]
    if not shapes:
        return np.zeros(shape, dtype=np.float32)
    return rasterize(shapes, out_shape=shape, transform=transform, fill=0.0, dtype="float32")


def population_proxy(
    buildings: gpd.GeoDataFrame,
    land_use: np.ndarray,
    transform: Affine,
    *,
    floor_area_per_person_m2: float = 40.0,
    smoothing_m: float = 100.0,
) -> np.ndarray:
    """Population density estimated from residential floor area.

    Floor area is footprint x ``levels`` for residential buildings wherever
    they stand, and for generic ``building=yes`` footprints that stand on
    residential land use (mapped, or told from the buildings themselves by
    :func:`land_use_from_buildings`).
    Persons = floor area / ``floor_area_per_person_m2``; the density surface
    is smoothed with a Gaussian of ``smoothing_m`` (a neighbourhood, like a
    census block) and expressed in persons per km².

    Parameters
    ----------
    buildings : columns ``levels``, ``residential``, ``generic``, geometry in the tile CRS
    land_use : uint8 land-use raster of the tile (decides ``building=yes``)
    transform : the tile's affine transform

    Returns
    -------
    ndarray of float32, same shape as ``land_use``, persons per km², >= 0.
    """
    shape = land_use.shape
    resolution_m = transform.a
    homes = buildings[buildings["residential"] | buildings["generic"]]
    shapes = [(g, float(v)) for g, v in zip(homes.geometry, homes["levels"]) if not g.is_empty]
    if not shapes:
        return np.zeros(shape, dtype=np.float32)
    levels = rasterize(shapes, out_shape=shape, transform=transform, fill=0.0, dtype="float32")
    generic = rasterize(
        ((g, 1) for g, is_generic in zip(homes.geometry, homes["generic"]) if is_generic and not g.is_empty),
        out_shape=shape, transform=transform, fill=0, dtype="uint8",
    ) if homes["generic"].any() else np.zeros(shape, dtype=np.uint8)
    levels[(generic == 1) & (land_use != legend.RESIDENTIAL)] = 0.0
    floor_m2_per_m2 = ndimage.gaussian_filter(levels, sigma=smoothing_m / resolution_m, mode="reflect")
    return (floor_m2_per_m2 * 1e6 / floor_area_per_person_m2).astype(np.float32)
