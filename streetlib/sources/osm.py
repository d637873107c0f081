"""OpenStreetMap features from local files or from Overpass.

Local ``.osm.pbf`` files are read with pyrosm (fast, C-backed protobuf
parsing); ``.osm`` and ``.osm.bz2`` XML files with osmnx, which reads XML
natively. Without a local file, osmnx queries Overpass for a place or a bbox
(``osmnx.settings.overpass_url`` selects the server). All readers return
EPSG:4326 GeoDataFrames with one column per requested tag key.
"""

from __future__ import annotations

import functools
import warnings
from pathlib import Path
from typing import Mapping, Sequence

import geopandas as gpd
import pandas as pd
import shapely

from streetlib.errors import StreetlibError

Tags = Mapping[str, "bool | Sequence[str]"]
BBox = tuple[float, float, float, float]  # west, south, east, north (degrees)

XML_SUFFIXES = (".osm", ".osm.bz2", ".xml", ".xml.bz2")


def read_features(
    *, path: str | None = None, place: str | None = None, bbox: BBox | None = None, tags: Tags
) -> gpd.GeoDataFrame:
    """Read OSM features matching any of ``tags`` (an OR over keys).

    Parameters
    ----------
    path : local ``.osm.pbf``, ``.osm`` or ``.osm.bz2`` file; takes precedence
    place : a place name for Overpass (geocoded by Nominatim), used without ``path``
    bbox : (west, south, east, north) in degrees; clips a local file, or is the
        Overpass query area without ``path`` and ``place``
    tags : ``{key: True}`` for any value, or ``{key: [values]}``

    Returns
    -------
    GeoDataFrame in EPSG:4326 with a ``geometry`` column and one column per tag key
    (missing tags are NaN). Empty when nothing matches.
    """
    if path is not None:
        frame = _read_pbf(path, tags, bbox) if str(path).endswith(".pbf") else _read_xml(path, tags, bbox)
    elif place is not None or bbox is not None:
        frame = _read_overpass(place, bbox, tags)
    else:
        raise StreetlibError("no OSM source: give a local file (osm:), a place or a bbox")
    columns = [key for key in tags]
    for key in columns:
        if key not in frame.columns:
            frame[key] = pd.NA
    keep = ["geometry", *columns, *(["area"] if "area" in frame.columns and "area" not in columns else [])]
    frame = gpd.GeoDataFrame(frame[keep].reset_index(drop=True), geometry="geometry", crs="EPSG:4326")
    frame = frame[~frame.geometry.is_empty & frame.geometry.notna()]
    if bbox is not None and len(frame):
        frame = frame[frame.intersects(shapely.box(*bbox))]
    return frame.reset_index(drop=True)


def read_streets(
    *, path: str | None = None, place: str | None = None, bbox: BBox | None = None, highway_types: Sequence[str]
) -> gpd.GeoDataFrame:
    """Street centre lines of the given highway types.

    Closed ways are kept as rings (roundabouts, loops), except pedestrian
    areas (``area=yes``), which are squares, not centre lines.

    Returns
    -------
    GeoDataFrame in EPSG:4326 with columns ``highway`` and ``geometry`` (LineString).
    """
    frame = read_features(path=path, place=place, bbox=bbox, tags={"highway": list(highway_types)})
    frame = frame[frame["highway"].isin(list(highway_types))]
    if "area" in frame.columns:
        frame = frame[frame["area"].astype("string").fillna("no") != "yes"]
    lines = frame.geometry.boundary.where(frame.geom_type.isin(["Polygon", "MultiPolygon"]), frame.geometry)
    frame = gpd.GeoDataFrame({"highway": frame["highway"].astype(str)}, geometry=lines.values, crs="EPSG:4326")
    frame = frame.explode(index_parts=False)
    return frame[frame.geom_type == "LineString"].reset_index(drop=True)


def _as_pyrosm_filter(tags: Tags) -> dict[str, bool | list[str]]:
    return {key: (True if value is True else list(value)) for key, value in tags.items()}


@functools.lru_cache(maxsize=8)
def _pyrosm_reader(path: str, bbox: BBox | None):
    import pyrosm

    try:
        return pyrosm.OSM(path, bounding_box=list(bbox) if bbox else None)
    except Exception as error:  # pyrosm raises bare ValueError/OSError for bad files
        raise StreetlibError(f"cannot read OSM file {path}: {error}") from None


def _read_pbf(path: str, tags: Tags, bbox: BBox | None) -> gpd.GeoDataFrame:
    if not Path(path).is_file():
        raise StreetlibError(f"OSM file not found: {path}")
    reader = _pyrosm_reader(str(path), tuple(bbox) if bbox else None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pyrosm's pandas/shapely deprecation chatter
        try:
            frame = reader.get_data_by_custom_criteria(
                custom_filter=_as_pyrosm_filter(tags), filter_type="keep", keep_nodes=False
            )
        except Exception as error:
            raise StreetlibError(f"cannot read OSM file {path}: {error}") from None
    if frame is None:
        return gpd.GeoDataFrame({"geometry": []}, geometry="geometry", crs="EPSG:4326")
    return frame


def _read_xml(path: str, tags: Tags, bbox: BBox | None) -> gpd.GeoDataFrame:
    import osmnx

    if not Path(path).is_file():
        raise StreetlibError(f"OSM file not found: {path}")
    polygon = shapely.box(*bbox) if bbox else None
    try:
        return osmnx.features_from_xml(path, polygon=polygon, tags=dict(tags))
    except osmnx._errors.InsufficientResponseError:
        return gpd.GeoDataFrame({"geometry": []}, geometry="geometry", crs="EPSG:4326")
    except Exception as error:  # XML parse errors, bz2 errors
        raise StreetlibError(f"cannot read OSM XML file {path}: {error}") from None


def _read_overpass(place: str | None, bbox: BBox | None, tags: Tags) -> gpd.GeoDataFrame:
    import osmnx
    import requests

    try:
        if place is not None:
            return osmnx.features_from_place(place, tags=dict(tags))
        return osmnx.features_from_bbox(bbox, tags=dict(tags))
    except osmnx._errors.InsufficientResponseError:
        return gpd.GeoDataFrame({"geometry": []}, geometry="geometry", crs="EPSG:4326")
    except (requests.RequestException, OSError, ValueError) as error:
        where = f"place {place!r}" if place else f"bbox {bbox}"
        raise StreetlibError(
            f"Overpass query for {where} at {osmnx.settings.overpass_url} failed ({type(error).__name__}: {error}); "
            "offline, download an .osm.pbf extract and name it with 'osm:' in the recipe"
        ) from None
