"""Population density: census polygons with person counts, or a documented proxy.

With census polygons (ABS Mesh Blocks, any OGR-readable file), density is the
person count divided by the polygon's area, in persons per km². Without them
the proxy is residential floor area: residential buildings' footprint times
their number of levels, divided by an assumed floor area per person, smoothed
over the neighbourhood. The proxy is recorded as such in the dataset manifest.
"""

from __future__ import annotations

import warnings

import geopandas as gpd
import numpy as np
import pandas as pd

from streetlib import legend
from streetlib.errors import StreetlibError
from streetlib.sources.osm import BBox, read_features

#: building values that are homes; ``building=yes`` counts where land use is residential
RESIDENTIAL_BUILDINGS = (
    "residential", "apartments", "house", "detached", "semidetached_house", "terrace",
    "dormitory", "bungalow", "semi", "flats",
)

#: building values -> the land use they imply where no land-use polygon is mapped
#: (:func:`streetlib.rasterize.land_use_from_buildings`); homes and untyped ``building=yes``
#: imply residential land, as the ABS would class a block of houses; sheds, garages,
#: churches and the like imply nothing
BUILDING_LAND_USE: dict[int, tuple[str, ...]] = {
    legend.RESIDENTIAL: (*RESIDENTIAL_BUILDINGS, "yes"),
    legend.COMMERCIAL: ("commercial", "retail", "office", "hotel", "supermarket", "kiosk", "mall"),
    legend.INDUSTRIAL: ("industrial", "warehouse", "factory", "manufacture", "storage_tank", "hangar"),
    legend.EDUCATION: ("school", "university", "college", "kindergarten"),
    legend.MEDICAL: ("hospital", "clinic"),
    legend.TRANSPORT: ("train_station", "transportation"),
}


def read_census(path: str, persons_column: str, *, layer: str | None = None) -> gpd.GeoDataFrame:
    """Census polygons with their population density.

    Parameters
    ----------
    path : vector file (GeoPackage, Shapefile, GeoJSON, zip)
    persons_column : column with the person count of each polygon
    layer : layer name for multi-layer files

    Returns
    -------
    GeoDataFrame in the file's CRS with columns ``persons``, ``density_per_km2``
    (persons / polygon area in km², computed in the polygon's local UTM zone) and ``geometry``.
    """
    try:
        frame = gpd.read_file(path, layer=layer)
    except Exception as error:
        raise StreetlibError(f"cannot read census polygons {path}: {error}") from None
    if persons_column not in frame.columns:
        raise StreetlibError(
            f"census file {path} has no column {persons_column!r} (columns: {', '.join(map(str, frame.columns))})"
        )
    if frame.crs is None:
        raise StreetlibError(f"census file {path} has no CRS; save it with one (e.g. EPSG:7844 for ABS data)")
    persons = pd.to_numeric(frame[persons_column], errors="coerce").fillna(0.0).to_numpy(dtype=float)
    area_km2 = frame.geometry.to_crs(frame.estimate_utm_crs()).area.to_numpy() / 1e6
    with np.errstate(divide="ignore", invalid="ignore"):
        density = np.where(area_km2 > 0, persons / area_km2, 0.0)
    return gpd.GeoDataFrame(
        {"persons": persons, "density_per_km2": density}, geometry=frame.geometry.values, crs=frame.crs
    )


def read_residential_buildings(
    *, path: str | None = None, place: str | None = None, bbox: BBox | None = None
) -> gpd.GeoDataFrame:
    """Building footprints with their number of levels, for the population proxy and built-up land.

    Returns
    -------
    GeoDataFrame in EPSG:4326 with columns ``levels`` (float, ``building:levels``
    where tagged, else 1), ``residential`` (bool: a home by its building tag),
    ``generic`` (bool: ``building=yes``, decided later against the land-use raster),
    ``code`` (uint8: the land use the building implies, :data:`BUILDING_LAND_USE`;
    ``legend.OTHER`` for none) and ``geometry``.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        features = read_features(path=path, place=place, bbox=bbox, tags={"building": True, "building:levels": True})
    features = features[features["building"].notna() & features.geom_type.isin(["Polygon", "MultiPolygon"])]
    levels = pd.to_numeric(features["building:levels"].astype("string").str.extract(r"(\d+\.?\d*)")[0], errors="coerce")
    kind = features["building"].astype("string")
    code = np.full(len(features), legend.OTHER, dtype=np.uint8)
    for land_use, values in BUILDING_LAND_USE.items():
        code[kind.isin(values).fillna(False).to_numpy(dtype=bool)] = land_use
    return gpd.GeoDataFrame(
        {
            "levels": levels.fillna(1.0).clip(1.0, 80.0).to_numpy(dtype=float),
            "residential": kind.isin(RESIDENTIAL_BUILDINGS).fillna(False).to_numpy(dtype=bool),
            "generic": (kind == "yes").fillna(False).to_numpy(dtype=bool),
            "code": code,
        },
        geometry=features.geometry.values,
        crs="EPSG:4326",
    )


def read_population_points(
    path: str,
    persons_column: str,
    *,
    x_column: str = "lon",
    y_column: str = "lat",
    crs: str = "EPSG:4326",
    cell_area_km2: float | None = None,
) -> gpd.GeoDataFrame:
    """Population counts at points (e.g. H3 hexagon centroids) as cells with a density.

    Each point stands for the cell around it: its Voronoi cell among the
    points, capped by a disc whose radius is 1.1 times the circumradius of a
    regular hexagon of ``cell_area_km2``, so that border points get a cell of about
    the grid's size instead of reaching to infinity. For a regular hexagon
    grid (H3) the interior Voronoi cells are the hexagons themselves; cells
    next to a gap in the grid reach into it, up to the disc.

    Parameters
    ----------
    path : CSV table with one row per point
    persons_column : column with the person count of each point's cell
    x_column, y_column : coordinate columns, in ``crs``
    cell_area_km2 : area of one grid cell; default: the median Voronoi cell
        area (the grid's own cell area, as long as most points are interior)

    Returns
    -------
    GeoDataFrame in the points' local UTM zone with columns ``persons``,
    ``density_per_km2`` (persons / cell area in km²) and ``geometry`` (Polygon).
    """
    import shapely

    try:
        table = pd.read_csv(path)
    except Exception as error:
        raise StreetlibError(f"cannot read population points {path}: {error}") from None
    for column in (persons_column, x_column, y_column):
        if column not in table.columns:
            raise StreetlibError(
                f"population points {path} have no column {column!r} (columns: {', '.join(map(str, table.columns))})"
            )
    points = gpd.GeoSeries(gpd.points_from_xy(table[x_column], table[y_column]), crs=crs)
    points = points.to_crs(points.estimate_utm_crs())
    persons = pd.to_numeric(table[persons_column], errors="coerce").fillna(0.0).to_numpy(dtype=float)
    if len(points) < 3:
        raise StreetlibError(f"population points {path}: need at least 3 points to form cells, got {len(points)}")
    envelope = shapely.box(*points.total_bounds).buffer(10_000)
    cells = shapely.get_parts(
        shapely.voronoi_polygons(shapely.MultiPoint(points.values), extend_to=envelope, ordered=True)
    )
    if cell_area_km2 is None:
        # interior cells are the grid's cells and outnumber border ones
        cell_area_km2 = float(np.median(shapely.area(cells))) / 1e6
    # H3 hexagons are slightly irregular in a plane: 10 % slack keeps the disc off interior cells
    radius_m = 1.1 * np.sqrt(2 * cell_area_km2 * 1e6 / (3 * np.sqrt(3)))
    cells = shapely.intersection(cells, shapely.buffer(points.values, radius_m, quad_segs=16))
    area_km2 = shapely.area(cells) / 1e6
    with np.errstate(divide="ignore", invalid="ignore"):
        density = np.where(area_km2 > 0, persons / area_km2, 0.0)
    return gpd.GeoDataFrame({"persons": persons, "density_per_km2": density}, geometry=cells, crs=points.crs)
