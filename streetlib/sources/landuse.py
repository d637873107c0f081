"""Land use from OSM tags, mapped onto the shared table of :mod:`streetlib.legend`.

The mapping follows the ABS Mesh Block categories: what a Mesh Block called
"Parkland" is parks, reserves and natural open space in OSM; "Primary
production" is farmland; and so on. A polygon matching several rules takes the
first (most specific) one in :data:`OSM_RULES`. Sea comes from coastline ways,
which OSM draws with land on the left and water on the right.
"""

from __future__ import annotations

from collections.abc import Sequence

import geopandas as gpd
import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from streetlib import legend
from streetlib.sources.osm import BBox, read_features

#: (tag key, tag values, land-use code); the first matching rule wins
OSM_RULES: tuple[tuple[str, tuple[str, ...], int], ...] = (
    ("natural", ("water", "bay", "strait", "wetland"), legend.WATER),
    ("water", ("*",), legend.WATER),
    ("waterway", ("riverbank", "dock"), legend.WATER),
    ("landuse", ("reservoir", "basin", "salt_pond"), legend.WATER),
    ("amenity", ("hospital", "clinic", "doctors"), legend.MEDICAL),
    ("healthcare", ("*",), legend.MEDICAL),
    ("amenity", ("school", "university", "college", "kindergarten"), legend.EDUCATION),
    ("landuse", ("education",), legend.EDUCATION),
    ("landuse", ("railway", "port"), legend.TRANSPORT),
    ("aeroway", ("aerodrome",), legend.TRANSPORT),
    ("leisure", ("park", "garden", "pitch", "playground", "nature_reserve", "golf_course",
                 "sports_centre", "common", "recreation_ground", "dog_park"), legend.PARKLAND),
    ("landuse", ("grass", "recreation_ground", "village_green", "forest", "cemetery",
                 "meadow", "greenfield"), legend.PARKLAND),
    ("natural", ("wood", "scrub", "heath", "grassland", "beach"), legend.PARKLAND),
    ("landuse", ("commercial", "retail"), legend.COMMERCIAL),
    ("landuse", ("industrial", "construction", "brownfield"), legend.INDUSTRIAL),
    ("landuse", ("residential",), legend.RESIDENTIAL),
    ("landuse", ("farmland", "farmyard", "orchard", "vineyard", "greenhouse_horticulture",
                 "plant_nursery", "allotments", "aquaculture"), legend.PRIMARY_PRODUCTION),
)

#: the OSM query that fetches every polygon a rule can match
LAND_USE_TAGS: dict[str, bool | list[str]] = {}
for _key, _values, _ in OSM_RULES:
    if "*" in _values:
        LAND_USE_TAGS[_key] = True
    elif LAND_USE_TAGS.get(_key) is not True:
        LAND_USE_TAGS[_key] = sorted({*LAND_USE_TAGS.get(_key, []), *_values})


def classify_land_use(features: gpd.GeoDataFrame) -> np.ndarray:
    """Land-use code of each OSM feature (first matching rule of :data:`OSM_RULES`).

    Returns
    -------
    ndarray of uint8, one code per row; ``legend.OTHER`` where no rule matches.
    """
    codes = np.full(len(features), legend.OTHER, dtype=np.uint8)
    unset = np.ones(len(features), dtype=bool)
    for key, values, code in OSM_RULES:
        if key not in features.columns:
            continue
        column = features[key].astype("string")
        matches = column.notna() if "*" in values else column.isin(values).fillna(False)
        hit = matches.to_numpy(dtype=bool) & unset
        codes[hit] = code
        unset &= ~hit
    return codes


def read_land_use(*, path: str | None = None, place: str | None = None, bbox: BBox | None = None) -> gpd.GeoDataFrame:
    """Land-use polygons of an area.

    Returns
    -------
    GeoDataFrame in EPSG:4326 with columns ``code`` (uint8, see
    :mod:`streetlib.legend`) and ``geometry`` (Polygon/MultiPolygon); polygons
    matching no rule are dropped.
    """
    features = read_features(path=path, place=place, bbox=bbox, tags=LAND_USE_TAGS)
    features = features[features.geom_type.isin(["Polygon", "MultiPolygon"])]
    codes = classify_land_use(features)
    frame = gpd.GeoDataFrame({"code": codes}, geometry=features.geometry.values, crs="EPSG:4326")
    return frame[frame["code"] != legend.OTHER].reset_index(drop=True)


def read_coastline(*, path: str | None = None, place: str | None = None, bbox: BBox | None = None) -> gpd.GeoDataFrame:
    """``natural=coastline`` ways as LineStrings in EPSG:4326 (possibly empty)."""
    features = read_features(path=path, place=place, bbox=bbox, tags={"natural": ["coastline"]})
    features = features[features["natural"].astype("string") == "coastline"].explode(index_parts=False)
    lines = features.geometry.boundary.where(features.geom_type == "Polygon", features.geometry)
    lines = gpd.GeoSeries(lines.values, crs="EPSG:4326").explode(index_parts=False)
    return gpd.GeoDataFrame(geometry=lines[lines.geom_type == "LineString"].values, crs="EPSG:4326")


def sea_polygons(coastline: Sequence[LineString], box: Polygon) -> list[Polygon]:
    """The parts of ``box`` that lie on the sea side of the coastline.

    Parameters
    ----------
    coastline : coastline ways in a projected CRS, in OSM's direction (land on
        the left, water on the right)
    box : the area to split, same CRS

    Returns
    -------
    list of Polygon, the faces of ``box`` cut by the coastline that lie to the
    right of their nearest coastline way. Empty when no coastline crosses ``box``.
    """
    lines = [line for line in coastline if line.intersects(box)]
    if not lines:
        return []
    noded = shapely.node(shapely.union_all([box.boundary, *[line.intersection(box) for line in lines]]))
    faces = [face for face in shapely.get_parts(shapely.polygonize(shapely.get_parts(noded))) if face.area > 0]
    return [face for face in faces if _right_of_coastline(face.representative_point(), lines)]


def _right_of_coastline(point: shapely.Point, lines: Sequence[LineString]) -> bool:
    line = min(lines, key=point.distance)
    along = line.project(point)
    step = min(1.0, line.length / 2)
    start, end = (along - step, along) if along >= step else (along, along + step)
    a, b = line.interpolate(start), line.interpolate(end)
    cross = (b.x - a.x) * (point.y - a.y) - (b.y - a.y) * (point.x - a.x)
    return cross < 0
