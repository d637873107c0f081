"""OpenStreetMap features from local files or from Overpass.

Local ``.osm.pbf`` files are read with pyrosm (fast, C-backed protobuf
parsing); ``.osm``, ``.osm.bz2`` and ``.osm.gz`` XML files with osmnx, which
reads XML natively. A ``bbox`` clips a large extract (a country from
Geofabrik) to the region while reading. pyrosm holds a whole file in memory
(some 20-30 times its size: tens of GB for Australia), so a ``.osm.pbf``
larger than :data:`PYROSM_MAX_BYTES` is streamed through GDAL's OSM driver
instead (pyogrio), which keeps its node index on disk; its ``lines`` and
``multipolygons`` layers give the same ways and areas, with the tags GDAL
does not give a column of parsed from ``other_tags``. Without a local file, osmnx queries Overpass for a place or a bbox
(``osmnx.settings.overpass_url`` selects the server). All readers return
EPSG:4326 GeoDataFrames with one column per requested tag key.
"""

from __future__ import annotations

import functools
import os
import re
import tempfile
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

import geopandas as gpd
import pandas as pd
import shapely

from streetlib.errors import StreetlibError

Tags = Mapping[str, "bool | Sequence[str]"]
BBox = tuple[float, float, float, float]  # west, south, east, north (degrees)

XML_SUFFIXES = (".osm", ".osm.bz2", ".osm.gz", ".xml", ".xml.bz2", ".xml.gz")

#: ``.osm.pbf`` files above this size are streamed by GDAL instead of loaded whole by pyrosm
PYROSM_MAX_BYTES = 256 * 2**20


def read_features(
    *, path: str | None = None, place: str | None = None, bbox: BBox | None = None, tags: Tags
) -> gpd.GeoDataFrame:
    """Read OSM features matching any of ``tags`` (an OR over keys).

    Parameters
    ----------
    path : local ``.osm.pbf``, ``.osm``, ``.osm.bz2`` or ``.osm.gz`` file; takes precedence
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


def extract_bounds(path: str | Path) -> BBox | None:
    """(west, south, east, north) in degrees that a local OSM file covers: the bbox in its header
    (what osmium and Geofabrik write), else the extent of its nodes, as GDAL's OSM driver reports
    it without reading the file; ``None`` when GDAL cannot tell."""
    import pyogrio

    try:
        bounds = pyogrio.read_info(str(path), layer="points").get("total_bounds")
    except Exception:  # noqa: BLE001 - any GDAL failure means "unknown", never an error of its own
        return None
    if bounds is None:
        return None
    west, south, east, north = (float(v) for v in bounds)
    return (west, south, east, north) if -180 <= west < east <= 180 and -90 <= south < north <= 90 else None


def geocode_bbox(place: str) -> BBox:
    """(west, south, east, north) in degrees of a place name, from Nominatim via ``osmnx.geocode_to_gdf``
    (``osmnx.settings.nominatim_url`` selects the server); a one-line :class:`StreetlibError` when it fails."""
    import osmnx
    import requests

    try:
        frame = osmnx.geocode_to_gdf(place)
    except (requests.RequestException, OSError, ValueError, TypeError, osmnx._errors.InsufficientResponseError) as error:
        raise StreetlibError(
            f"cannot geocode {place!r} at {osmnx.settings.nominatim_url} ({type(error).__name__}: {error}); "
            "give --bbox west,south,east,north instead"
        ) from None
    return tuple(float(v) for v in frame.total_bounds)


def _as_pyrosm_filter(tags: Tags) -> dict[str, bool | list[str]]:
    return {key: (True if value is True else list(value)) for key, value in tags.items()}


@functools.lru_cache(maxsize=8)
def _pyrosm_reader(path: str, bbox: BBox | None):
    import pyrosm

    try:
        return pyrosm.OSM(path, bounding_box=list(bbox) if bbox else None)
    except Exception as error:  # pyrosm raises bare ValueError/OSError for bad files
        raise StreetlibError(f"cannot read OSM file {path}: {error}") from None


def clear_cache() -> None:
    """Forget the parsed ``.osm.pbf`` files kept for repeated queries (a country extract holds gigabytes)."""
    _pyrosm_reader.cache_clear()


def _read_pbf(path: str, tags: Tags, bbox: BBox | None) -> gpd.GeoDataFrame:
    if not Path(path).is_file():
        raise StreetlibError(f"OSM file not found: {path}")
    if Path(path).stat().st_size > PYROSM_MAX_BYTES:
        return _read_pbf_streaming(path, tags, bbox)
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


def _read_pbf_streaming(path: str, tags: Tags, bbox: BBox | None) -> gpd.GeoDataFrame:
    """Ways (``lines``) and areas (``multipolygons``) matching ``tags``, one pass of GDAL's OSM driver per layer."""
    import pyogrio

    if not os.environ.get("CPL_TMPDIR"):
        # GDAL's node index spills to disk beyond 100 MB, by default into the working directory
        pyogrio.set_gdal_config_options({"CPL_TMPDIR": tempfile.gettempdir()})
    keys = [*tags, *(["area"] if "area" not in tags else [])]
    frames = []
    for layer in ("lines", "multipolygons"):
        try:
            fields = list(pyogrio.read_info(path, layer=layer)["fields"])
            columns = [c for c in fields if c in keys or c == "other_tags"]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # GDAL's notes on unclosed rings
                meta, _, wkb, values = pyogrio.raw.read(path, layer=layer, bbox=bbox, columns=columns)
        except Exception as error:
            raise StreetlibError(f"cannot read OSM file {path}: {error}") from None
        # broken areas (a ring of two points) become None here, as pyrosm drops them
        geometry = shapely.from_wkb(wkb, on_invalid="ignore")
        frame = pd.DataFrame(dict(zip(meta["fields"], values)))
        frame["geometry"] = geometry
        for key in keys:
            if key not in frame.columns:
                frame[key] = _other_tag(frame["other_tags"], key) if "other_tags" in frame.columns else None
        if layer == "multipolygons":
            # GDAL makes a polygon only of an area (area=yes, an area tag, a multipolygon relation)
            # and does not always keep the area tag: say so, so that read_streets skips squares
            frame["area"] = frame["area"].astype("object").where(frame["area"].notna(), "yes")
        match = pd.Series(False, index=frame.index)
        for key, values in tags.items():
            column = frame[key].astype("string")
            match |= (column.notna() if values is True else column.isin(list(values))).fillna(False).to_numpy(dtype=bool)
        frames.append(frame.loc[match, ["geometry", *keys]])
    frame = pd.concat(frames, ignore_index=True)
    frame = frame[frame["geometry"].notna()]
    return gpd.GeoDataFrame(frame, geometry="geometry", crs="EPSG:4326")


def _other_tag(other_tags: pd.Series, key: str) -> pd.Series:
    """The value of ``key`` in GDAL's hstore-style ``other_tags`` ('"k"=>"v","k2"=>"v2"'), or NA."""
    pattern = r'(?:^|,)"' + re.escape(key) + r'"=>"((?:[^"\\]|\\.)*)"'
    return other_tags.astype("string").str.extract(pattern, expand=False)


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
