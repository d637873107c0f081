"""Connectivity repair: join dead ends that point at a street, bridge cut-off pieces.

The paper notes that its synthesized layouts sometimes fall apart into pieces
with no bridge between them. Repair is off in the paper-fidelity path and on in
``streetlib design``. It works on a street graph in the conventions of docs/design.md
(undirected, node ``x``/``y`` in a metric CRS, edge ``length`` in metres and
``geometry``) and returns a new graph; new edges carry ``repair`` = "dead_end"
or "bridge", and ``over_water`` = True where no dry link existed.

Two passes:

1. **Dead ends.** From each degree-1 vertex a ray is cast along the direction
   its street arrives in; if it meets another street within
   ``dead_end_join_m``, the dead end is extended to that point (the street
   hit is split there), unless the extension would cross water.
2. **Components.** While the largest connected component holds less than
   ``target_share`` of the street length (links included), pieces are joined
   in Borůvka rounds: every component but the largest proposes its best
   straight link from one of its vertices to another component's street, at
   most ``max_link_m`` long, preferring links that cross no water and no other
   street; only where no dry link exists is the shortest link over water used
   (a bridge), if ``allow_water_bridges``. Proposals are applied shortest
   first, so a layout in hundreds of pieces is joined in a few rounds rather
   than one piece at a time.
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import shapely
from rasterio.features import shapes as raster_shapes
from rasterio.transform import Affine
from shapely.geometry import LineString, Point
from shapely.ops import nearest_points, substring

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
            for part in shapely.get_parts(hit):
                if part.is_empty:  # a ray that only grazes the street (or a zero-length street)
                    continue
                point = part if part.geom_type == "Point" else nearest_points(Point(tip), part)[1]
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


def _bridge_components(H: nx.Graph, water, target_share: float, max_link_m: float, allow_water: bool) -> None:
    """Borůvka rounds: every component but the largest proposes its best link to another
    component; proposals are applied shortest first (merging components as in Kruskal)
    until the largest component holds ``target_share`` of the street length."""
    while True:
        labels, lengths = _components(H)
        total = float(lengths.sum())  # links count as streets: the share is of the repaired total
        if total <= 0 or len(lengths) < 2 or lengths.max() >= target_share * total:
            return
        proposals = _proposals(H, labels, lengths, water, max_link_m, allow_water)
        if not proposals:
            return
        parent = list(range(len(lengths)))

        def find(i: int, parent: list[int] = parent) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        merged = lengths.astype(float).copy()
        for _, a, b, node, edge, point, wet in sorted(proposals, key=lambda p: p[0]):
            ra, rb = find(a), find(b)
            if ra == rb or not H.has_edge(*edge):  # already joined, or the edge was split this round
                continue
            target = _attach(H, edge, point)
            _add_link(H, node, target, "bridge", over_water=wet)
            parent[rb] = ra
            merged[ra] += merged[rb] + Point(_xy(H, node)).distance(point)
            if merged[ra] >= target_share * (total + 0.0):
                break


def _components(H: nx.Graph) -> tuple[dict, np.ndarray]:
    """Component label per node and street length per component."""
    labels, lengths = {}, []
    for index, nodes in enumerate(nx.connected_components(H)):
        for node in nodes:
            labels[node] = index
        lengths.append(sum(d.get("length", 0.0) for _, _, d in H.edges(nodes, data=True)))
    return labels, np.asarray(lengths, dtype=float)


def _proposals(H, labels, lengths, water, max_link_m, allow_water) -> list[tuple]:
    """Per component (the largest excluded), its best link to a street of another component.

    Best: shortest among links that cross neither water nor another street;
    else the shortest that crosses a street; else, if allowed, the shortest over
    water. Returns (length, component, other component, vertex, edge, point, wet).
    """
    edges = [(u, v) for u, v in H.edges if u != v]
    if not edges:
        return []
    geometries = np.array([_geometry(H, u, v) for u, v in edges], dtype=object)
    edge_label = np.array([labels[u] for u, _ in edges])
    tree = shapely.STRtree(geometries)
    largest = int(np.argmax(lengths))
    # isolated vertices carry no street: they are not worth a link
    nodes = [n for n in H.nodes if labels[n] != largest and lengths[labels[n]] > 0]
    if not nodes:
        return []
    points = shapely.points([_xy(H, n) for n in nodes])
    node_index, edge_index = tree.query(points, predicate="dwithin", distance=max_link_m)
    node_label = np.array([labels[n] for n in nodes])
    other = edge_label[edge_index] != node_label[node_index]
    node_index, edge_index = node_index[other], edge_index[other]
    if not len(node_index):
        return []
    distance = shapely.distance(points[node_index], geometries[edge_index])
    order = np.lexsort((distance, node_label[node_index]))
    proposals = []
    for component, group in itertools.groupby(order, key=lambda i: node_label[node_index[i]]):
        crossing_street = over_water = None
        for i in itertools.islice(group, 64):  # the 64 shortest candidates of this component
            node, edge = nodes[node_index[i]], edges[edge_index[i]]
            line = geometries[edge_index[i]]
            origin = points[node_index[i]]
            point = line.interpolate(line.project(origin))
            link = LineString([origin, point])
            candidate = (float(distance[i]), int(component), int(edge_label[edge_index[i]]), node, edge, point)
            if _crosses(link, water):
                over_water = over_water or (*candidate, True)
                continue
            interior = link.difference(origin.buffer(0.5)).difference(point.buffer(0.5))
            crossed = tree.query(interior, predicate="intersects") if not interior.is_empty else []
            if len(crossed) == 0:
                proposals.append((*candidate, False))
                break
            crossing_street = crossing_street or (*candidate, False)
        else:
            fallback = crossing_street or (over_water if allow_water else None)
            if fallback is not None:
                proposals.append(fallback)
    return proposals
