"""Connectivity repair: join dead ends that point at a street, bridge cut-off pieces.

The paper notes that its synthesized layouts sometimes fall apart into pieces
with no bridge between them. Repair is off in the paper-fidelity path and on in
``streetlib design``. It works on a street graph in the DESIGN conventions
(undirected, node ``x``/``y`` in a metric CRS, edge ``length`` in metres and
``geometry``) and returns a new graph; new edges carry ``repair`` = "dead_end"
or "bridge", and ``over_water`` = True where no dry link existed.

Two passes:

1. **Dead ends.** From each degree-1 vertex a ray is cast along the direction
   its street arrives in; if it meets another street within
   ``dead_end_join_m``, the dead end is extended to that point (the street
   hit is split there), unless the extension would cross water.
2. **Components.** While the largest connected component holds less than
   ``target_share`` of the street length, the next largest other component is
   joined to it by the shortest straight link from one of its vertices to the
   main component's streets, at most ``max_link_m`` long, preferring links
   that cross no water and no other street; only where no dry link exists is
   the shortest link over water used (a bridge), if ``allow_water_bridges``.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import shapely
from rasterio.features import shapes as raster_shapes
from rasterio.transform import Affine
from shapely.geometry import LineString, Point
from shapely.ops import substring

from streetlib import legend


def water_geometry(landuse: np.ndarray, transform: Affine) -> shapely.Geometry:
    """The water of a land-use raster as one (Multi)Polygon in the raster's CRS (possibly empty)."""
    mask = (np.asarray(landuse) == legend.WATER).astype(np.uint8)
    if not mask.any():
        return shapely.Polygon()
    polygons = [shapely.geometry.shape(g) for g, value in raster_shapes(mask, mask=mask == 1, transform=transform)]
    return shapely.union_all(polygons)


def repair_connectivity(
    G: nx.Graph,
    *,
    water: shapely.Geometry | None = None,
    dead_end_join_m: float = 40.0,
    target_share: float = 0.95,
    max_link_m: float = 400.0,
    allow_water_bridges: bool = True,
) -> nx.Graph:
    """Join dead ends and bridge components (see the module docstring).

    Parameters
    ----------
    G : street graph, metric CRS (not modified)
    water : polygons links should not cross, in the graph's CRS
    dead_end_join_m : longest extension of a dead end, metres
    target_share : stop bridging once the largest component holds this share of street length
    max_link_m : longest bridging link, metres
    allow_water_bridges : use a link over water where no dry one exists

    Returns
    -------
    nx.Graph, a repaired copy.
    """
    H = G.copy()
    water = None if water is None or water.is_empty else shapely.prepared.prep(water)
    _join_dead_ends(H, water, dead_end_join_m)
    _bridge_components(H, water, target_share, max_link_m, allow_water_bridges)
    return H


# --------------------------------------------------------------------------- helpers


def _geometry(H: nx.Graph, u, v) -> LineString:
    data = H.edges[u, v]
    geometry = data.get("geometry")
    if geometry is None:
        geometry = LineString([_xy(H, u), _xy(H, v)])
    return geometry


def _xy(H: nx.Graph, node) -> tuple[float, float]:
    return (float(H.nodes[node]["x"]), float(H.nodes[node]["y"]))


def _new_node(H: nx.Graph, point: Point):
    node = max((n for n in H.nodes if isinstance(n, (int, np.integer))), default=-1) + 1
    H.add_node(node, x=float(point.x), y=float(point.y))
    return node


def _attach(H: nx.Graph, edge: tuple, point: Point, snap_m: float = 1.0):
    """The vertex at ``point`` on ``edge``: an end vertex if within ``snap_m``, else a new vertex splitting it."""
    u, v = edge
    for end in (u, v):
        if Point(_xy(H, end)).distance(point) <= snap_m:
            return end
    line = _oriented(H, u, v)
    at = line.project(point)
    attributes = {k: val for k, val in H.edges[u, v].items() if k not in ("geometry", "length")}
    node = _new_node(H, line.interpolate(at))
    H.remove_edge(u, v)
    for a, b, piece in ((u, node, substring(line, 0, at)), (node, v, substring(line, at, line.length))):
        piece = LineString([_xy(H, a), *list(piece.coords)[1:-1], _xy(H, b)])
        H.add_edge(a, b, geometry=piece, length=piece.length, **attributes)
    return node


def _oriented(H: nx.Graph, u, v) -> LineString:
    """Edge geometry running from ``u`` to ``v``."""
    line = _geometry(H, u, v)
    start = Point(line.coords[0])
    if start.distance(Point(_xy(H, u))) > start.distance(Point(_xy(H, v))):
        line = LineString(line.coords[::-1])
    return line


def _add_link(H: nx.Graph, a, b, kind: str, over_water: bool) -> None:
    line = LineString([_xy(H, a), _xy(H, b)])
    H.add_edge(a, b, geometry=line, length=line.length, repair=kind, over_water=over_water)


def _crosses(link: LineString, water) -> bool:
    return water is not None and water.intersects(link)


def _edge_index(H: nx.Graph) -> tuple[list[tuple], shapely.STRtree]:
    edges = [(u, v) for u, v in H.edges if u != v]
    return edges, shapely.STRtree([_geometry(H, u, v) for u, v in edges])


def _join_dead_ends(H: nx.Graph, water, reach_m: float) -> None:
    dead_ends = [n for n in H.nodes if H.degree(n) == 1]
    edges, tree = _edge_index(H)
    for node in dead_ends:
        if H.degree(node) != 1:  # joined by an earlier extension
            continue
        (neighbour,) = H.neighbors(node)
        line = _oriented(H, neighbour, node)
        coords = np.asarray(line.coords)
        tip, before = coords[-1], coords[-2] if len(coords) > 1 else coords[0]
        step = tip - before
        norm = math.hypot(*step)
        if norm == 0:
            continue
        ray = LineString([tip + step / norm * 0.5, tip + step / norm * reach_m])
        best = None
        for index in tree.query(ray, predicate="intersects"):
            u, v = edges[index]
            if not H.has_edge(u, v) or node in (u, v):
                continue
            hit = ray.intersection(_geometry(H, u, v))
            for point in shapely.get_parts(hit):
                if point.geom_type != "Point":
                    point = Point(point.coords[0])
                distance = Point(tip).distance(point)
                if best is None or distance < best[0]:
                    best = (distance, (u, v), point)
        if best is None:
            continue
        _, edge, point = best
        if _crosses(LineString([tip, (point.x, point.y)]), water):
            continue
        target = _attach(H, edge, point)
        _add_link(H, node, target, "dead_end", over_water=False)
        edges, tree = _edge_index(H)


def _length(H: nx.Graph, nodes) -> float:
    return float(sum(d.get("length", 0.0) for _, _, d in H.subgraph(nodes).edges(data=True)))


def _bridge_components(H: nx.Graph, water, target_share: float, max_link_m: float, allow_water: bool) -> None:
    while True:
        total = _length(H, H.nodes)  # links count as streets: the share is of the repaired total
        components = sorted(nx.connected_components(H), key=lambda c: _length(H, c), reverse=True)
        if total <= 0 or len(components) < 2 or _length(H, components[0]) >= target_share * total:
            return
        main = components[0]
        main_edges = [(u, v) for u, v in H.subgraph(main).edges if u != v]
        if not main_edges:
            return
        tree = shapely.STRtree([_geometry(H, u, v) for u, v in main_edges])
        main_geometry = shapely.union_all([_geometry(H, u, v) for u, v in H.edges if u != v])
        joined = False
        for component in components[1:]:
            link = _best_link(H, component, main_edges, tree, main_geometry, water, max_link_m, allow_water)
            if link is None:
                continue
            node, edge, point, wet = link
            target = _attach(H, edge, point)
            _add_link(H, node, target, "bridge", over_water=wet)
            joined = True
            break
        if not joined:
            return


def _best_link(H, component, main_edges, tree, streets, water, max_link_m, allow_water):
    """The best link from a vertex of ``component`` to the main component's streets.

    Among links at most ``max_link_m`` long, shortest first: one that crosses
    neither water nor another street; else one that crosses a street (not
    water); else, if allowed, one over water. ``None`` when there is none.
    Returns (vertex, main edge, point on it, crosses water).
    """
    candidates = []
    for node in component:
        origin = Point(_xy(H, node))
        for index in tree.query(origin.buffer(max_link_m)):
            line = tree.geometries[index]
            point = line.interpolate(line.project(origin))
            distance = origin.distance(point)
            if distance <= max_link_m:
                candidates.append((distance, node, main_edges[index], point))
    candidates.sort(key=lambda c: c[0])
    crossing_street = over_water = None
    for _, node, edge, point in candidates:
        origin = Point(_xy(H, node))
        link = LineString([origin, point])
        if _crosses(link, water):
            over_water = over_water or (node, edge, point, True)
            continue
        interior = link.difference(origin.buffer(0.5)).difference(point.buffer(0.5))
        if interior.is_empty or not streets.intersects(interior):
            return node, edge, point, False
        crossing_street = crossing_street or (node, edge, point, False)
    return crossing_street or (over_water if allow_water else None)
