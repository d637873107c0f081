"""Street graph conventions, conversions and files.

The convention (docs/design.md "Conventions"): an undirected :class:`networkx.Graph`;
node attributes ``x``, ``y`` in CRS units; edge attributes ``length`` (metres)
and ``geometry`` (shapely LineString) whose first point is the node with the
smaller id; ``G.graph["crs"]`` (anything pyproj reads, or None when unknown).
A closed street with no junction is one node with a self-loop; a second
street between two nodes that already share one is split at its middle by a
degree-2 node, because a simple graph holds one edge per pair.

Files, chosen by extension (:func:`save_graph`, :func:`load_graph`):

===============  ==========================================================
``.gpkg``        GeoPackage, layers ``edges`` and ``nodes`` (QGIS)
``.shp``         Shapefile of edges, plus ``<stem>_nodes.shp`` (CityEngine)
``.geojson``     GeoJSON of edges, plus ``<stem>_nodes.geojson``
``.graphml``     GraphML; geometry as WKT, numbers keep their types (osmnx, Gephi)
===============  ==========================================================

Every file is written in the graph's CRS, atomically (a temporary name, then
a rename), and :func:`load_graph` rebuilds the same graph from it.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import geopandas as gpd
import networkx as nx
import numpy as np
import pandas as pd
import shapely
import shapely.ops

from streetlib.atomic import atomic_folder, atomic_path
from streetlib.errors import StreetlibError

__all__ = [
    "FORMATS",
    "LOCAL_CRS",
    "add_street",
    "graph_from_lines",
    "load_graph",
    "save_graph",
    "to_geodataframes",
    "to_osmnx",
]

#: file extension -> format name
FORMATS = {".gpkg": "GPKG", ".shp": "ESRI Shapefile", ".geojson": "GeoJSON", ".json": "GeoJSON", ".graphml": "GraphML"}

#: stand-in CRS that :func:`to_osmnx` gives a graph without one: metres on a
#: transverse Mercator at (0 deg, 0 deg), so that osmnx draws it unstretched
LOCAL_CRS = "+proj=tmerc +lat_0=0 +lon_0=0 +k=1 +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"


# --------------------------------------------------------------------------- building


def add_street(G: nx.Graph, u: int, v: int, line: shapely.LineString, **attrs: Any) -> None:
    """Add the street ``line`` between nodes ``u`` and ``v`` to ``G`` in place.

    ``line`` must run from ``u`` to ``v``. It is stored oriented from the
    smaller node id to the larger, with ``length`` = its length. When ``u`` and
    ``v`` already share an edge, the new street is cut by new nodes (ids above
    the largest integer node id), so nothing is lost: in two at its middle, or,
    a second loop at one node, in three (two pieces between the same two nodes
    would again be one edge).
    """
    if not G.has_edge(u, v):
        if u > v:
            u, v, line = v, u, shapely.reverse(line)
        G.add_edge(u, v, geometry=line, length=float(line.length), **attrs)
        return
    cuts = [0.0, 1 / 3, 2 / 3, 1.0] if u == v else [0.0, 0.5, 1.0]
    first = max((n for n in G.nodes if isinstance(n, (int, np.integer))), default=-1) + 1
    ends = [u, *range(first, first + len(cuts) - 2), v]
    for node, fraction in zip(ends[1:-1], cuts[1:-1]):
        point = shapely.line_interpolate_point(line, fraction, normalized=True)
        G.add_node(node, x=float(point.x), y=float(point.y))
    for a, b, start, stop in zip(ends[:-1], ends[1:], cuts[:-1], cuts[1:]):
        add_street(G, a, b, shapely.ops.substring(line, start, stop, normalized=True), **attrs)


def graph_from_lines(
    lines: Iterable[shapely.Geometry] | gpd.GeoSeries | gpd.GeoDataFrame,
    *,
    crs: Any = None,
    clip_box: tuple[float, float, float, float] | None = None,
    grid_size: float = 1e-6,
) -> nx.Graph:
    """The street graph of centre lines, as a raster of them would draw it.

    Lines are clipped to ``clip_box``, split at every point where they meet
    or cross (a bridge crosses a street in a raster too), and chains through
    points where exactly two pieces meet are merged, so nodes are the
    junctions (degree >= 3), dead ends and clip points (degree 1), plus one
    node on each isolated ring.

    Parameters
    ----------
    lines : LineStrings / MultiLineStrings, or a GeoSeries/GeoDataFrame (its
        CRS is used when ``crs`` is None)
    crs : CRS of the coordinates (metric)
    clip_box : (minx, miny, maxx, maxy) in CRS units, optional
    grid_size : coordinates are snapped to this grid (CRS units) before
        noding, so that nearly equal points become one node

    Returns
    -------
    networkx.Graph following the module's convention.
    """
    if isinstance(lines, gpd.GeoDataFrame):
        lines = lines.geometry
    if isinstance(lines, gpd.GeoSeries):
        crs = lines.crs if crs is None else crs
        geoms = lines.values._data if hasattr(lines.values, "_data") else np.asarray(lines.values)
    else:
        geoms = np.asarray(list(lines), dtype=object)
    geoms = geoms[~shapely.is_missing(geoms)] if len(geoms) else geoms
    G = nx.Graph(crs=crs)
    if len(geoms) == 0:
        return G
    if clip_box is not None:
        geoms = shapely.clip_by_rect(geoms, *clip_box)
    parts = shapely.get_parts(geoms)
    kind = shapely.get_type_id(parts)
    rings = np.flatnonzero(kind == 2)  # a LinearRing is a closed street
    parts[rings] = [shapely.LineString(r.coords) for r in parts[rings]]
    parts = parts[((kind == 1) | (kind == 2)) & ~shapely.is_empty(parts)]
    if len(parts) == 0:
        return G
    noded = shapely.union_all(shapely.set_precision(parts, grid_size))
    merged = shapely.get_parts(shapely.line_merge(noded))
    merged = merged[shapely.length(merged) > 0]
    if len(merged) == 0:
        return G
    ends = np.concatenate([shapely.get_coordinates(shapely.get_point(merged, 0)),
                           shapely.get_coordinates(shapely.get_point(merged, -1))])
    keys, node = np.unique(np.round(ends / grid_size).astype(np.int64), axis=0, return_inverse=True)
    node = node.ravel()
    xy = np.zeros((len(keys), 2))
    xy[node] = ends
    G.add_nodes_from((i, {"x": float(x), "y": float(y)}) for i, (x, y) in enumerate(xy.tolist()))
    m = len(merged)
    for line, u, v in zip(merged, node[:m].tolist(), node[m:].tolist()):
        add_street(G, u, v, line)
    return G


# --------------------------------------------------------------------------- conversions


def to_geodataframes(G: nx.Graph) -> tuple[gpd.GeoDataFrame, gpd.GeoDataFrame]:
    """Nodes and edges of a street graph as GeoDataFrames in its CRS.

    Returns
    -------
    nodes : index ``node`` (node id), columns ``x``, ``y``, other node
        attributes, Point ``geometry``
    edges : columns ``u``, ``v`` (``u <= v``), ``length``, other edge
        attributes, LineString ``geometry`` (a straight segment where an edge
        has none)
    """
    crs = G.graph.get("crs")
    ids = list(G.nodes)
    node_rows = [dict(data) for _, data in G.nodes(data=True)]
    nodes = pd.DataFrame(node_rows or {"x": [], "y": []}, index=pd.Index(ids, name="node"))
    for column in ("x", "y"):
        if column not in nodes:
            raise StreetlibError(f"graph nodes lack the {column!r} attribute; it does not follow the street graph convention")
    nodes = gpd.GeoDataFrame(nodes, geometry=shapely.points(nodes["x"].to_numpy(float), nodes["y"].to_numpy(float)), crs=crs)
    rows = []
    for u, v, data in G.edges(data=True):
        if _key(u) > _key(v):
            u, v = v, u
        row = {"u": u, "v": v, **data}
        if row.get("geometry") is None:
            row["geometry"] = shapely.LineString([(G.nodes[u]["x"], G.nodes[u]["y"]), (G.nodes[v]["x"], G.nodes[v]["y"])])
        if "length" not in row:
            row["length"] = float(row["geometry"].length)
        rows.append(row)
    columns = ["u", "v", "length", "geometry"]
    edges = pd.DataFrame(rows, columns=columns + sorted({k for r in rows for k in r} - set(columns)))
    edges = gpd.GeoDataFrame(edges, geometry="geometry", crs=crs)
    return nodes, edges


def _key(node: Any) -> tuple[int, Any]:
    return (0, node) if isinstance(node, (int, np.integer, float)) else (1, str(node))


def to_osmnx(G: nx.Graph) -> nx.MultiDiGraph:
    """An osmnx-style MultiDiGraph of a street graph.

    Every street becomes two directed edges (key 0), each with its geometry
    running from its tail to its head, ``length`` and ``oneway=False``; a
    self-loop appears once. Nodes get ``street_count`` (their degree, a loop
    counting twice, as osmnx counts). There are no ``osmid`` attributes.
    ``osmnx.plot_graph`` and ``osmnx.stats.basic_stats`` run on the result.
    A graph without a CRS gets :data:`LOCAL_CRS` (metres, unstretched).

    Returns
    -------
    networkx.MultiDiGraph, a new graph; ``G`` is not modified.
    """
    crs = G.graph.get("crs") or LOCAL_CRS
    D = nx.MultiDiGraph(**{**G.graph, "crs": crs})
    for node, data in G.nodes(data=True):
        D.add_node(node, **data, street_count=int(G.degree(node)))
    for u, v, data in G.edges(data=True):
        line = data.get("geometry")
        if line is None:
            line = shapely.LineString([(G.nodes[u]["x"], G.nodes[u]["y"]), (G.nodes[v]["x"], G.nodes[v]["y"])])
        start = shapely.Point(line.coords[0])
        if start.distance(shapely.Point(G.nodes[u]["x"], G.nodes[u]["y"])) > start.distance(
            shapely.Point(G.nodes[v]["x"], G.nodes[v]["y"])
        ):
            u, v = v, u
        length = float(data.get("length", line.length))
        common = {k: val for k, val in data.items() if k not in ("geometry", "length")}
        D.add_edge(u, v, 0, **common, geometry=line, length=length, oneway=False, reversed=False)
        if u != v:
            D.add_edge(v, u, 0, **common, geometry=shapely.reverse(line), length=length, oneway=False, reversed=True)
    return D


# --------------------------------------------------------------------------- files


def save_graph(G: nx.Graph, path: str | Path) -> list[Path]:
    """Write a street graph to ``path``; the format follows the extension.

    See the module docstring for the formats. Writes are atomic.

    Returns
    -------
    list of Path, every file written (edges first).

    Raises
    ------
    StreetlibError
        For an unknown extension or a graph that does not follow the convention.
    """
    path = Path(path)
    fmt = _format(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "GraphML":
        with atomic_path(path) as tmp:
            nx.write_graphml(_graphml_ready(G), tmp)
        return [path]
    nodes, edges = to_geodataframes(G)
    nodes = _file_ready(nodes.reset_index())
    edges = _file_ready(edges)
    with warnings.catch_warnings():
        # a graph without a CRS is written without one, on purpose
        warnings.filterwarnings("ignore", message="'crs' was not provided", category=UserWarning)
        if fmt == "GPKG":
            with atomic_path(path) as tmp:
                edges.to_file(tmp, layer="edges", driver="GPKG", engine="pyogrio")
                nodes.to_file(tmp, layer="nodes", driver="GPKG", engine="pyogrio", append=False)
            return [path]
        nodes_path = path.with_name(f"{path.stem}_nodes{path.suffix}")
        written = []
        for frame, target in ((edges, path), (nodes, nodes_path)):
            if fmt == "ESRI Shapefile":
                written += _write_shapefile(frame, target)
            else:
                with atomic_path(target) as tmp:  # the layer is named after the file, not its temporary name
                    frame.to_file(tmp, driver="GeoJSON", engine="pyogrio", layer=target.stem)
                written.append(target)
        return written


def load_graph(path: str | Path) -> nx.Graph:
    """Read a street graph written by :func:`save_graph` (or any edge layer
    with ``u``, ``v`` and line geometries).

    Returns
    -------
    networkx.Graph following the convention; node ids are integers where the
    file's are.

    Raises
    ------
    StreetlibError
        For a missing file, an unknown extension or a file that is not a
        street graph.
    """
    path = Path(path)
    fmt = _format(path)
    if not path.is_file():
        raise StreetlibError(f"graph file not found: {path}")
    if fmt == "GraphML":
        return _load_graphml(path)
    try:
        if fmt == "GPKG":
            import pyogrio

            layers = [name for name, _ in pyogrio.list_layers(path)]
            edges = gpd.read_file(path, layer="edges" if "edges" in layers else layers[0], engine="pyogrio")
            nodes = gpd.read_file(path, layer="nodes", engine="pyogrio") if "nodes" in layers else None
        else:
            edges = gpd.read_file(path, engine="pyogrio")
            nodes_path = path.with_name(f"{path.stem}_nodes{path.suffix}")
            nodes = gpd.read_file(nodes_path, engine="pyogrio") if nodes_path.is_file() else None
    except Exception as error:  # pyogrio's DataSourceError and friends
        raise StreetlibError(f"cannot read graph file {path}: {error}") from None
    return _from_frames(nodes, edges, path)


def _format(path: Path) -> str:
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise StreetlibError(
            f"unknown graph file extension {path.suffix!r} of {path}; use one of {', '.join(sorted(FORMATS))}"
        )
    return fmt


def _write_shapefile(frame: gpd.GeoDataFrame, target: Path) -> list[Path]:
    # a Shapefile is several files, which GDAL names itself
    import pyogrio

    with atomic_folder(target.parent) as folder:
        frame.to_file(folder / target.name, driver="ESRI Shapefile", engine="pyogrio")
        # GDAL's driver can fill the disk while closing the file and not say so: read it back first
        try:
            features = pyogrio.read_info(folder / target.name)["features"]
        except Exception:  # noqa: BLE001 - unreadable is the finding
            features = None
        if features != len(frame):
            raise StreetlibError(f"the Shapefile {target} did not read back whole ({features} of {len(frame)} "
                                 "features); nothing was written under its name")
        parts = [target.with_suffix(part.suffix) for part in folder.iterdir()]
    return sorted(parts, key=lambda p: p.suffix != ".shp")


def _file_ready(frame: gpd.GeoDataFrame) -> gpd.GeoDataFrame:
    # vector formats hold scalars only: anything else is written as text
    frame = frame.copy()
    for column in frame.columns:
        if column == frame.geometry.name:
            continue
        values = frame[column]
        if values.dtype == object and not values.map(lambda x: x is None or isinstance(x, (str, int, float, bool, np.generic))).all():
            frame[column] = values.map(lambda x: None if x is None else str(x))
    return frame


def _graphml_ready(G: nx.Graph) -> nx.Graph:
    H = nx.Graph()
    H.graph.update({k: _graphml_value(v) for k, v in G.graph.items() if v is not None})
    if G.graph.get("crs") is not None:
        H.graph["crs"] = _crs_string(G.graph["crs"])
    for node, data in G.nodes(data=True):
        H.add_node(node, **{k: _graphml_value(v) for k, v in data.items() if v is not None})
    for u, v, data in G.edges(data=True):
        H.add_edge(u, v, **{k: _graphml_value(v) for k, v in data.items() if v is not None})
    return H


def _graphml_value(value: Any) -> Any:
    if isinstance(value, shapely.Geometry):
        return value.wkt
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def _crs_string(crs: Any) -> str:
    if isinstance(crs, str):
        return crs
    try:
        import pyproj

        return pyproj.CRS.from_user_input(crs).to_string()
    except Exception:
        return str(crs)


def _load_graphml(path: Path) -> nx.Graph:
    try:
        raw = nx.read_graphml(path)
    except Exception as error:
        raise StreetlibError(f"cannot read GraphML file {path}: {error}") from None
    G = nx.Graph(**raw.graph)
    G.graph.setdefault("crs", None)
    ids = {node: _maybe_int(node) for node in raw.nodes}
    for node, data in raw.nodes(data=True):
        G.add_node(ids[node], **data)
    for u, v, data in raw.edges(data=True):
        data = dict(data)
        if isinstance(data.get("geometry"), str):
            try:
                data["geometry"] = shapely.from_wkt(data["geometry"])
            except Exception:
                raise StreetlibError(f"edge {u}-{v} of {path} has a geometry that is not WKT") from None
        G.add_edge(ids[u], ids[v], **data)
    return G


def _maybe_int(value: str) -> Any:
    try:
        return int(value)
    except (TypeError, ValueError):
        return value


def _from_frames(nodes: gpd.GeoDataFrame | None, edges: gpd.GeoDataFrame, path: Path) -> nx.Graph:
    if edges.empty and (nodes is None or nodes.empty):  # GeoJSON keeps no columns for an empty layer
        return nx.Graph(crs=edges.crs.to_string() if edges.crs is not None else None)
    if not {"u", "v"} <= set(edges.columns):
        raise StreetlibError(f"{path} is not a street graph: its edge layer lacks the 'u' and 'v' columns")
    crs = edges.crs.to_string() if edges.crs is not None else None
    G = nx.Graph(crs=crs)
    if nodes is not None and len(nodes):
        id_column = "node" if "node" in nodes.columns else nodes.columns[0]
        attrs = [c for c in nodes.columns if c not in (id_column, nodes.geometry.name)]
        for row in nodes[[id_column, *attrs]].itertuples(index=False):
            G.add_node(_native(row[0]), **{k: _native(v) for k, v in zip(attrs, row[1:]) if not _missing(v)})
    attrs = [c for c in edges.columns if c not in ("u", "v", edges.geometry.name)]
    for row, geometry in zip(edges[["u", "v", *attrs]].itertuples(index=False), edges.geometry):
        u, v = _native(row[0]), _native(row[1])
        data = {k: _native(val) for k, val in zip(attrs, row[2:]) if not _missing(val)}
        for end, coord in ((u, 0), (v, -1)):
            if end not in G.nodes or "x" not in G.nodes[end]:
                x, y = geometry.coords[coord]
                G.add_node(end, x=float(x), y=float(y))
        G.add_edge(u, v, **data, geometry=geometry)
    return G


def _native(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def _missing(value: Any) -> bool:
    try:
        return value is None or bool(pd.isna(value))
    except (TypeError, ValueError):
        return False
