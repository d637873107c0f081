"""Condition adherence: do the streets follow their condition tiles?

The paper claims, by eye ("Visual Evaluation"), that synthesized layouts put
no streets on water, sparse streets in parks and dense streets where people
live. These functions turn those claims into numbers that can be compared
between real and synthesized sets (e.g. with :func:`streetlib.metrics.compare_sets`).

Every function takes the streets either as a **raster** (uint8, 255 street /
0 background, docs/design.md "Conventions") or as a **graph** (docs/design.md "Conventions") with
the tile's affine ``transform`` (``G.graph["transform"]`` is used when the
argument is omitted), plus condition rasters aligned pixel for pixel: land use
(uint8 codes of :mod:`streetlib.legend`), population (float32 persons/km²),
elevation (float32 metres). Both forms are first turned into *street metres
per pixel* (:func:`street_length_per_pixel`):

* raster: every street pixel stands for ``resolution_m / street_width_px``
  metres of centre line (a stroke ``street_width_px`` wide covers that many
  pixels per ``resolution_m`` of street along a row or column; diagonal
  strokes are overestimated by up to ~40 %, equally for real and synthesized);
* graph: the edge geometries are cut into pieces of at most a quarter pixel
  and each piece's length is added to the pixel holding its midpoint (exact
  up to those quarter pixels).

Street density is km of street per km² of area. Undefined values are NaN with
a :class:`streetlib.metrics.MetricWarning`; mismatched shapes are a
:class:`streetlib.errors.StreetlibError`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import networkx as nx
import numpy as np
import shapely
from scipy import stats

from streetlib.errors import StreetlibError, warn_undefined
from streetlib.legend import LAND_USE, WATER

__all__ = [
    "DEFAULT_SLOPE_BINS_DEG",
    "condition_adherence",
    "population_street_correlation",
    "slope_street_correlation",
    "street_density_by_land_use",
    "street_density_by_slope",
    "street_length_per_pixel",
    "street_share_on_water",
]

#: slope classes (degrees) for :func:`street_density_by_slope`
DEFAULT_SLOPE_BINS_DEG: tuple[float, ...] = (0.0, 2.0, 5.0, 10.0, 20.0, 90.0)
#: cell size of the coarse grid for correlations: 32 px = 160 m at 5 m/px, 16 x 16 cells per tile
DEFAULT_CELL_PX = 32

Streets = np.ndarray | nx.Graph


def _key(name: str) -> str:
    return name.replace("/", "_").replace(" ", "_")


def _affine(transform: Any) -> tuple[float, float, float, float, float, float]:
    # rasterio/affine order: x = a*col + b*row + c, y = d*col + e*row + f
    try:
        a, b, c, d, e, f = (float(t) for t in tuple(transform)[:6])
    except (TypeError, ValueError) as error:
        raise StreetlibError(f"not an affine transform: {transform!r}") from error
    if a * e - b * d == 0:
        raise StreetlibError(f"singular affine transform: {transform!r}")
    return a, b, c, d, e, f


def street_length_per_pixel(
    streets: Streets,
    *,
    shape: tuple[int, int] | None = None,
    transform: Any = None,
    resolution_m: float = 5.0,
    street_width_px: int = 3,
    threshold: int = 127,
) -> np.ndarray:
    """Street centre-line metres in each pixel.

    Parameters
    ----------
    streets : ndarray (H, W) or networkx graph
        Street raster (a pixel is street when its value exceeds ``threshold``)
        or street graph in the tile's CRS.
    shape : (rows, cols), keyword-only
        Grid of the result; required for a graph, checked for a raster.
    transform : affine transform, keyword-only
        The tile's transform (rasterio ``Affine`` or its first six numbers);
        used for a graph only, default ``G.graph["transform"]``.
    resolution_m : float, keyword-only
        Metres per pixel of a raster (default 5, docs/design.md).
    street_width_px : int, keyword-only
        Stroke width of a raster's streets (docs/design.md: 3 at 5 m/px).
    threshold : int, keyword-only
        Street pixels are those above it (the extraction threshold, 127).

    Returns
    -------
    ndarray of float64, shape (rows, cols)
        Metres of street per pixel. Parts of a graph outside the grid are dropped.
    """
    if isinstance(streets, nx.Graph):
        if shape is None:
            raise StreetlibError("a street graph needs the shape of the condition rasters")
        return _graph_length_per_pixel(streets, shape, transform)
    raster = np.asarray(streets)
    if raster.ndim != 2 or (shape is not None and raster.shape != tuple(shape)):
        raise StreetlibError(
            f"street raster of shape {raster.shape} does not match the conditions' {tuple(shape or ())}"
        )
    return (raster > threshold) * (float(resolution_m) / float(street_width_px))


def _graph_length_per_pixel(G: nx.Graph, shape: tuple[int, int], transform: Any) -> np.ndarray:
    if transform is None:
        transform = G.graph.get("transform")
    if transform is None:
        raise StreetlibError("a street graph needs the tile's affine transform (transform=...)")
    a, b, c, d, e, f = _affine(transform)
    rows, cols = int(shape[0]), int(shape[1])
    out = np.zeros(rows * cols, dtype=np.float64)
    lines = []
    for u, v, data in G.edges(data=True):
        geometry = data.get("geometry")
        if isinstance(geometry, str):
            geometry = shapely.from_wkt(geometry)
        if geometry is None:
            try:
                geometry = shapely.LineString(
                    [(G.nodes[u]["x"], G.nodes[u]["y"]), (G.nodes[v]["x"], G.nodes[v]["y"])]
                )
            except KeyError:
                continue
        lines.append(geometry)
    if not lines:
        return out.reshape(rows, cols)
    pixel_m = min(math.hypot(a, d), math.hypot(b, e))
    pieces = shapely.segmentize(np.array(lines, dtype=object), max_segment_length=pixel_m / 4)
    xy, which = shapely.get_coordinates(pieces, return_index=True)
    same = which[1:] == which[:-1]  # consecutive vertices of the same line form a piece
    start, end = xy[:-1][same], xy[1:][same]
    length = np.hypot(*(end - start).T)
    mid = (start + end) / 2
    # invert x = a col + b row + c, y = d col + e row + f
    det = a * e - b * d
    dx, dy = mid[:, 0] - c, mid[:, 1] - f
    col = np.floor((e * dx - b * dy) / det).astype(np.int64)
    row = np.floor((a * dy - d * dx) / det).astype(np.int64)
    inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
    np.add.at(out, row[inside] * cols + col[inside], length[inside])
    return out.reshape(rows, cols)


def _lengths(streets: Streets, shape: tuple[int, int], transform: Any, resolution_m: float,
             street_width_px: int) -> np.ndarray:
    return street_length_per_pixel(
        streets, shape=shape, transform=transform, resolution_m=resolution_m,
        street_width_px=street_width_px,
    )


def _pixel_m(streets: Streets, transform: Any, resolution_m: float) -> float:
    """Pixel size in metres: from the transform for a graph, else ``resolution_m``."""
    if isinstance(streets, nx.Graph):
        transform = transform if transform is not None else streets.graph.get("transform")
        if transform is not None:
            a, b, _, d, e, _ = _affine(transform)
            return math.sqrt(abs(a * e - b * d))
    return float(resolution_m)


def street_share_on_water(
    streets: Streets,
    landuse: np.ndarray,
    *,
    transform: Any = None,
    resolution_m: float = 5.0,
    street_width_px: int = 3,
    water_codes: Sequence[int] = (WATER,),
) -> float:
    """Share of the street length that lies on water.

    For a raster this is the share of street pixels on water pixels. The
    paper's claim ("no streets are placed over the water", Case 3) means 0;
    real tiles are not quite 0 (bridges, and 3-px strokes along shores).

    Parameters
    ----------
    streets : street raster or graph (see module docstring)
    landuse : ndarray of uint8, (H, W)
        Land-use codes (:data:`streetlib.legend.LAND_USE`).
    transform, resolution_m, street_width_px : keyword-only
        See :func:`street_length_per_pixel`.
    water_codes : sequence of int, keyword-only
        Codes counted as water (default: 8).

    Returns
    -------
    float
        In [0, 1]; NaN with a warning when there are no streets.
    """
    landuse = np.asarray(landuse)
    length = _lengths(streets, landuse.shape, transform, resolution_m, street_width_px)
    return _water_share(length, landuse, water_codes)


def _water_share(length: np.ndarray, landuse: np.ndarray, water_codes: Sequence[int]) -> float:
    total = length.sum()
    if total <= 0:
        warn_undefined("street share on water undefined: no streets; returning NaN")
        return math.nan
    return float(length[np.isin(landuse, list(water_codes))].sum() / total)


def street_density_by_land_use(
    streets: Streets,
    landuse: np.ndarray,
    *,
    transform: Any = None,
    resolution_m: float = 5.0,
    street_width_px: int = 3,
) -> dict[str, float]:
    """Street density (km/km²) on each land-use class.

    Parameters
    ----------
    streets : street raster or graph (see module docstring)
    landuse : ndarray of uint8, (H, W)
    transform, resolution_m, street_width_px : keyword-only
        See :func:`street_length_per_pixel`.

    Returns
    -------
    dict of str to float
        Land-use name (:data:`streetlib.legend.LAND_USE`) -> km of street per
        km² of that class in the tile; NaN (no warning) for a class absent from the tile.
    """
    landuse = np.asarray(landuse)
    length = _lengths(streets, landuse.shape, transform, resolution_m, street_width_px)
    return _density_by_land_use(length, landuse, _pixel_m(streets, transform, resolution_m))


def _density_by_land_use(length: np.ndarray, landuse: np.ndarray, pixel_m: float) -> dict[str, float]:
    pixel_km2 = (pixel_m / 1000.0) ** 2
    codes = landuse.astype(np.int64).ravel()
    known = (codes >= 0) & (codes < 256)
    km = np.bincount(codes[known], weights=length.ravel()[known], minlength=256) / 1000.0
    pixels = np.bincount(codes[known], minlength=256)
    return {
        name: (float(km[code] / (pixels[code] * pixel_km2)) if pixels[code] else math.nan)
        for code, name in LAND_USE.items()
    }


def _cells(values: np.ndarray, cell_px: int, reduce: str) -> np.ndarray:
    """Aggregate to cell_px x cell_px cells; partial cells at the bottom/right are left out."""
    rows, cols = values.shape[0] // cell_px, values.shape[1] // cell_px
    blocks = values[: rows * cell_px, : cols * cell_px].reshape(rows, cell_px, cols, cell_px)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN cells -> NaN, dropped later
        if reduce == "sum":
            return blocks.sum(axis=(1, 3)).ravel()
        return np.nanmean(blocks, axis=(1, 3)).ravel()


def _spearman(x: np.ndarray, y: np.ndarray, what: str) -> float:
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if x.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        warn_undefined(f"{what} undefined: fewer than 3 cells or a constant variable; returning NaN")
        return math.nan
    return float(stats.spearmanr(x, y).statistic)


def _cell_density(length: np.ndarray, cell_px: int, pixel_m: float) -> np.ndarray:
    cell_km2 = (cell_px * pixel_m / 1000.0) ** 2
    return _cells(length, cell_px, "sum") / 1000.0 / cell_km2


def population_street_correlation(
    streets: Streets,
    population: np.ndarray,
    *,
    cell_px: int = DEFAULT_CELL_PX,
    transform: Any = None,
    resolution_m: float = 5.0,
    street_width_px: int = 3,
) -> float:
    """Spearman correlation between street density and population density over coarse cells.

    The tile is cut into ``cell_px`` x ``cell_px`` cells (partial cells at the
    bottom and right edges are left out); per cell, street density (km/km²)
    is paired with the mean population density (persons/km², NaN pixels
    ignored). The paper's "dense where people live" means a positive value.

    Parameters
    ----------
    streets : street raster or graph (see module docstring)
    population : ndarray of float, (H, W)
        Persons per km².
    cell_px : int, keyword-only
        Cell size in pixels (default 32: 160 m at 5 m/px).
    transform, resolution_m, street_width_px : keyword-only
        See :func:`street_length_per_pixel`.

    Returns
    -------
    float
        Spearman's rho in [-1, 1]; NaN with a warning when fewer than 3 cells
        have data or either variable is constant over the cells.
    """
    population = np.asarray(population, dtype=np.float64)
    length = _lengths(streets, population.shape, transform, resolution_m, street_width_px)
    return _population_correlation(length, population, cell_px, _pixel_m(streets, transform, resolution_m))


def _population_correlation(length: np.ndarray, population: np.ndarray, cell_px: int, pixel_m: float) -> float:
    density = _cell_density(length, cell_px, pixel_m)
    return _spearman(density, _cells(population, cell_px, "mean"), "population-street correlation")


def _slope_deg(elevation: np.ndarray, pixel_m: float) -> np.ndarray:
    dz_drow, dz_dcol = np.gradient(np.asarray(elevation, dtype=np.float64), pixel_m)
    return np.degrees(np.arctan(np.hypot(dz_drow, dz_dcol)))


def slope_street_correlation(
    streets: Streets,
    elevation: np.ndarray,
    *,
    cell_px: int = DEFAULT_CELL_PX,
    transform: Any = None,
    resolution_m: float = 5.0,
    street_width_px: int = 3,
) -> float:
    """Spearman correlation between street density and mean slope over coarse cells.

    Slope is computed per pixel from the elevation raster with central
    differences (:func:`numpy.gradient`) in degrees, then averaged per cell.
    Streets avoid steep ground, so real layouts give a negative value in hilly tiles.

    Parameters
    ----------
    streets : street raster or graph (see module docstring)
    elevation : ndarray of float, (H, W)
        Metres.
    cell_px, transform, resolution_m, street_width_px : keyword-only
        See :func:`population_street_correlation`.

    Returns
    -------
    float
        Spearman's rho; NaN with a warning on flat ground (constant slope) or too few cells.
    """
    elevation = np.asarray(elevation, dtype=np.float64)
    pixel_m = _pixel_m(streets, transform, resolution_m)
    length = _lengths(streets, elevation.shape, transform, resolution_m, street_width_px)
    return _slope_correlation(length, elevation, cell_px, pixel_m)


def _slope_correlation(length: np.ndarray, elevation: np.ndarray, cell_px: int, pixel_m: float) -> float:
    density = _cell_density(length, cell_px, pixel_m)
    slope = _cells(_slope_deg(elevation, pixel_m), cell_px, "mean")
    return _spearman(density, slope, "slope-street correlation")


def street_density_by_slope(
    streets: Streets,
    elevation: np.ndarray,
    *,
    bins_deg: Sequence[float] = DEFAULT_SLOPE_BINS_DEG,
    transform: Any = None,
    resolution_m: float = 5.0,
    street_width_px: int = 3,
) -> dict[str, float]:
    """Street density (km/km²) on each slope class.

    Parameters
    ----------
    streets : street raster or graph (see module docstring)
    elevation : ndarray of float, (H, W)
        Metres.
    bins_deg : sequence of float, keyword-only
        Class edges in degrees; a pixel with slope s is in class i when
        ``bins_deg[i] <= s < bins_deg[i + 1]`` (the last class includes its upper edge).
    transform, resolution_m, street_width_px : keyword-only
        See :func:`street_length_per_pixel`.

    Returns
    -------
    dict of str to float
        ``"slope_<lo>_<hi>deg"`` -> km of street per km² of that class; NaN
        (no warning) for a class absent from the tile.
    """
    elevation = np.asarray(elevation, dtype=np.float64)
    pixel_m = _pixel_m(streets, transform, resolution_m)
    length = _lengths(streets, elevation.shape, transform, resolution_m, street_width_px)
    return _density_by_slope(length, elevation, bins_deg, pixel_m)


def _density_by_slope(
    length: np.ndarray, elevation: np.ndarray, bins_deg: Sequence[float], pixel_m: float
) -> dict[str, float]:
    length = length.ravel()
    slope = _slope_deg(elevation, pixel_m).ravel()
    edges = np.asarray(bins_deg, dtype=np.float64)
    pixel_km2 = (pixel_m / 1000.0) ** 2
    result = {}
    for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        last = i == edges.size - 2
        inside = (slope >= lo) & ((slope <= hi) if last else (slope < hi))
        pixels = np.count_nonzero(inside)
        key = f"slope_{lo:g}_{hi:g}deg"
        result[key] = float(length[inside].sum() / 1000.0 / (pixels * pixel_km2)) if pixels else math.nan
    return result


def condition_adherence(
    streets: Streets,
    *,
    landuse: np.ndarray | None = None,
    population: np.ndarray | None = None,
    elevation: np.ndarray | None = None,
    transform: Any = None,
    resolution_m: float = 5.0,
    street_width_px: int = 3,
    cell_px: int = DEFAULT_CELL_PX,
) -> dict[str, float]:
    """All adherence numbers of one tile as a flat dict (one row for :func:`compare_sets`).

    Parameters
    ----------
    streets : street raster or graph (see module docstring)
    landuse, population, elevation : ndarray, keyword-only, optional
        Condition rasters of the tile; the numbers that need a missing one are left out.
    transform, resolution_m, street_width_px, cell_px : keyword-only
        See :func:`street_length_per_pixel` and :func:`population_street_correlation`.

    Returns
    -------
    dict of str to float
        ``water_street_share``; ``street_density_<land use>_km_per_km2`` per
        land-use class (names with ``/`` and spaces as ``_``);
        ``population_street_spearman``; ``slope_street_spearman`` and
        ``street_density_slope_<lo>_<hi>deg_km_per_km2``.
    """
    conditions = [r for r in (landuse, population, elevation) if r is not None]
    if not conditions:
        return {}
    shape = np.asarray(conditions[0]).shape
    for raster in conditions:
        if np.asarray(raster).shape != shape:
            raise StreetlibError(f"condition rasters differ in shape: {np.asarray(raster).shape} vs {shape}")
    # one street-length grid shared by all numbers (a graph is sampled once)
    length = _lengths(streets, shape, transform, resolution_m, street_width_px)
    pixel_m = _pixel_m(streets, transform, resolution_m)
    result: dict[str, float] = {}
    if landuse is not None:
        landuse = np.asarray(landuse)
        result["water_street_share"] = _water_share(length, landuse, (WATER,))
        for name, value in _density_by_land_use(length, landuse, pixel_m).items():
            result[f"street_density_{_key(name)}_km_per_km2"] = value
    if population is not None:
        population = np.asarray(population, dtype=np.float64)
        result["population_street_spearman"] = _population_correlation(length, population, cell_px, pixel_m)
    if elevation is not None:
        elevation = np.asarray(elevation, dtype=np.float64)
        result["slope_street_spearman"] = _slope_correlation(length, elevation, cell_px, pixel_m)
        for key, value in _density_by_slope(length, elevation, DEFAULT_SLOPE_BINS_DEG, pixel_m).items():
            result[f"street_density_{key}_km_per_km2"] = value
    return result
