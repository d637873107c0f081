"""How faithful an extracted street graph is to a true one.

* :func:`apls` -- Average Path Length Similarity (Van Etten et al. 2018,
  SpaceNet 3): control points every ``spacing_m`` along the edges of one
  graph are snapped onto the other within ``buffer_m``; for pairs of control
  points the shortest-path lengths in both graphs are compared, a pair
  scoring ``1 - min(1, |L - L'| / L)`` and 0 where the other graph has no
  route (or no snapped point). Symmetric: the harmonic mean of both
  directions. A graph scores 1.0 against itself.
* :func:`node_scores` -- precision, recall and F1 of intersections (degree >=
  3) or dead ends (degree 1) matched one to one within ``radius_m``.
* :func:`compare_graphs` -- all of the above plus the total length error, for
  one tile.
* :func:`raster_fidelity` -- without a truth graph: how much of a street raster
  the graph redrawn at the stroke width explains, how much of the graph lies
  off the streets, spurs and small loops per km (for synthesized rasters).

Graphs follow :mod:`streetlib.graph` (node ``x``, ``y``; edge ``length``,
``geometry``), both in the same metric CRS.
"""

from __future__ import annotations

import math
from typing import Any

import networkx as nx
import numpy as np
import shapely
from scipy import sparse
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

__all__ = ["apls", "apls_half", "compare_graphs", "length_share_near", "match_points", "node_scores", "node_xy", "point_scores", "raster_fidelity"]


# --------------------------------------------------------------------------- APLS


def _edges(G: nx.Graph) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    # (node ids, node xy, edge (i, j) index pairs oriented as the geometry runs, edge lines)
    nodes = list(G.nodes)
    index = {n: i for i, n in enumerate(nodes)}
    xy = np.array([(G.nodes[n]["x"], G.nodes[n]["y"]) for n in nodes], dtype=float).reshape(-1, 2)
    pairs = np.array([(index[u], index[v]) for u, v in G.edges()], dtype=int).reshape(-1, 2)
    lines = np.array([d.get("geometry") for *_, d in G.edges(data=True)], dtype=object)
    if len(lines):
        missing = np.array([line is None for line in lines])
        if missing.any():
            lines[missing] = shapely.linestrings(
                np.stack([xy[pairs[missing, 0]], xy[pairs[missing, 1]]], axis=1)
            )
        start = shapely.get_coordinates(shapely.get_point(lines, 0))
        # orient each pair as its geometry runs
        flip = np.hypot(*(start - xy[pairs[:, 0]]).T) > np.hypot(*(start - xy[pairs[:, 1]]).T)
        pairs[flip] = pairs[flip][:, ::-1]
    return np.array(nodes, dtype=object), xy, pairs, lines


def _split_graph(
    n_nodes: int, pairs: np.ndarray, lines: np.ndarray, edge: np.ndarray, at_m: np.ndarray
) -> tuple[sparse.csr_matrix, np.ndarray]:
    # The graph with extra nodes at distances ``at_m`` along edges ``edge``:
    # returns its length matrix and the new nodes' ids (in the input order).
    lengths = shapely.length(lines) if len(lines) else np.zeros(0)
    order = np.lexsort((at_m, edge))
    e_sorted, t_sorted = edge[order], np.clip(at_m[order], 0, lengths[edge[order]] if len(edge) else 0)
    new_ids = np.empty(len(edge), dtype=int)
    new_ids[order] = n_nodes + np.arange(len(edge))
    # per edge: its node chain u, inserted..., v with cumulative positions
    rows, cols, weights = [], [], []
    counts = np.bincount(e_sorted, minlength=len(pairs)) if len(pairs) else np.zeros(0, int)
    plain = counts == 0
    rows.append(pairs[plain, 0])
    cols.append(pairs[plain, 1])
    weights.append(lengths[plain])
    if len(edge):
        first = np.r_[True, e_sorted[1:] != e_sorted[:-1]]
        last = np.r_[e_sorted[1:] != e_sorted[:-1], True]
        ids_sorted = n_nodes + np.arange(len(edge))
        # u -> first inserted point of the edge
        rows.append(pairs[e_sorted[first], 0])
        cols.append(ids_sorted[first])
        weights.append(t_sorted[first])
        # consecutive inserted points on the same edge
        same = ~first
        rows.append(ids_sorted[np.flatnonzero(same) - 1])
        cols.append(ids_sorted[same])
        weights.append(t_sorted[same] - t_sorted[np.flatnonzero(same) - 1])
        # last inserted point -> v
        rows.append(ids_sorted[last])
        cols.append(pairs[e_sorted[last], 1])
        weights.append(lengths[e_sorted[last]] - t_sorted[last])
    n = n_nodes + len(edge)
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    # zero-length links are real links: csgraph drops explicit zeros, so nudge them
    w = np.maximum(w, 1e-9)
    sym = sparse.coo_matrix((np.r_[w, w], (np.r_[r, c], np.r_[c, r])), shape=(n, n))
    return _min_duplicates(sym), new_ids


def _min_duplicates(coo: sparse.coo_matrix) -> sparse.csr_matrix:
    # parallel links: keep the shortest (csr sums duplicates, which would be wrong)
    key = coo.row.astype(np.int64) * coo.shape[1] + coo.col
    order = np.lexsort((coo.data, key))
    keep = order[np.r_[True, key[order][1:] != key[order][:-1]]] if len(key) else order
    return sparse.csr_matrix((coo.data[keep], (coo.row[keep], coo.col[keep])), shape=coo.shape)


def _control_points(lines: np.ndarray, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    # (edge index, distance along it) of points every spacing_m, strictly inside each edge
    lengths = shapely.length(lines) if len(lines) else np.zeros(0)
    counts = np.maximum(np.ceil(lengths / spacing_m).astype(int) - 1, 0)
    edge = np.repeat(np.arange(len(lines)), counts)
    k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 1
    # spread evenly: an edge of 120 m at 50 m spacing gets points at 40 m and 80 m
    at = k * lengths[edge] / (counts[edge] + 1)
    return edge, at


def apls_half(
    G_from: nx.Graph,
    G_to: nx.Graph,
    *,
    spacing_m: float = 50.0,
    buffer_m: float = 10.0,
    max_sources: int | None = 300,
    seed: int = 0,
) -> float:
    """One direction of APLS: routes of ``G_from`` looked for in ``G_to``.

    Parameters
    ----------
    G_from, G_to : street graphs in the same metric CRS
    spacing_m : control point spacing along ``G_from``'s edges (metres); the
        nodes of ``G_from`` are control points too
    buffer_m : a control point snaps to the nearest point of ``G_to`` within
        this distance (metres), else it is missing there
    max_sources : routes start from at most this many control points, drawn
        with ``seed`` (all control points are destinations); None: all
    seed : random seed of that draw

    Returns
    -------
    float in [0, 1]; NaN when ``G_from`` has no route of positive length.
    """
    _, xy_a, pairs_a, lines_a = _edges(G_from)
    if len(lines_a) == 0:
        return math.nan
    edge_a, at_a = _control_points(lines_a, spacing_m)
    matrix_a, ctrl_ids = _split_graph(len(xy_a), pairs_a, lines_a, edge_a, at_a)
    points = np.concatenate([xy_a, shapely.get_coordinates(shapely.line_interpolate_point(lines_a[edge_a], at_a))]) if len(edge_a) else xy_a
    control = np.r_[np.arange(len(xy_a)), ctrl_ids]

    _, xy_b, pairs_b, lines_b = _edges(G_to)
    snapped = np.full(len(points), -1)
    if len(lines_b):
        tree = shapely.STRtree(lines_b)
        geoms = shapely.points(points)
        (pi, ei), _ = tree.query_nearest(geoms, max_distance=buffer_m, return_distance=True, all_matches=False)
        t = shapely.line_locate_point(lines_b[ei], geoms[pi])
        matrix_b, new_ids = _split_graph(len(xy_b), pairs_b, lines_b, ei, t)
        snapped[pi] = new_ids
    else:
        matrix_b = sparse.csr_matrix((len(xy_b), len(xy_b)))

    rng = np.random.default_rng(seed)
    sources = np.arange(len(points))
    if max_sources is not None and len(sources) > max_sources:
        sources = np.sort(rng.choice(sources, size=max_sources, replace=False))
    dist_a = dijkstra(matrix_a, directed=False, indices=control[sources])[:, control]
    valid = np.isfinite(dist_a) & (dist_a > 0)
    if not valid.any():
        return math.nan
    dist_b = np.full(dist_a.shape, np.inf)
    has = snapped[sources] >= 0
    if has.any() and len(lines_b):
        reach = dijkstra(matrix_b, directed=False, indices=snapped[sources[has]])
        cols = snapped >= 0
        block = np.full((has.sum(), len(points)), np.inf)
        block[:, cols] = reach[:, snapped[cols]]
        dist_b[has] = block
    with np.errstate(invalid="ignore"):
        score = 1.0 - np.minimum(1.0, np.abs(dist_a - dist_b) / dist_a)
    score[~np.isfinite(dist_b)] = 0.0
    return float(score[valid].mean())


def apls(
    G_true: nx.Graph,
    G_pred: nx.Graph,
    *,
    spacing_m: float = 50.0,
    buffer_m: float = 10.0,
    max_sources: int | None = 300,
    seed: int = 0,
) -> float:
    """Symmetric APLS of two street graphs (see the module docstring).

    Returns
    -------
    float in [0, 1]: the harmonic mean of :func:`apls_half` both ways; 1.0
    when neither graph has a route, the defined half when only one has.
    """
    kw = dict(spacing_m=spacing_m, buffer_m=buffer_m, max_sources=max_sources, seed=seed)
    a, b = apls_half(G_true, G_pred, **kw), apls_half(G_pred, G_true, **kw)
    if math.isnan(a) and math.isnan(b):
        return 1.0
    if math.isnan(a) or math.isnan(b):
        return b if math.isnan(a) else a
    return 0.0 if a == 0 or b == 0 else 2 * a * b / (a + b)


# --------------------------------------------------------------------------- nodes


def node_xy(G: nx.Graph, kind: str) -> np.ndarray:
    """(N, 2) float x, y of the graph's intersections (degree >= 3) or dead ends (degree 1)."""
    if kind == "intersection":
        chosen = [n for n, d in G.degree() if d >= 3]
    elif kind == "dead_end":
        chosen = [n for n, d in G.degree() if d == 1]
    else:
        raise ValueError(f"kind must be 'intersection' or 'dead_end', not {kind!r}")
    return np.array([(G.nodes[n]["x"], G.nodes[n]["y"]) for n in chosen], dtype=float).reshape(-1, 2)


def node_scores(
    G_true: nx.Graph,
    G_pred: nx.Graph,
    *,
    kind: str = "intersection",
    radius_m: float = 10.0,
    exclude_within_m: float | None = None,
    bounds: tuple[float, float, float, float] | None = None,
) -> dict[str, float]:
    """Precision, recall and F1 of one kind of node, matched one to one.

    Parameters
    ----------
    G_true, G_pred : street graphs in the same metric CRS
    kind : "intersection" (degree >= 3) or "dead_end" (degree 1)
    radius_m : a predicted node matches a true one within this distance
        (metres); the matching maximises the number of matches
    exclude_within_m, bounds : ignore nodes closer than ``exclude_within_m``
        to the border of ``bounds`` (minx, miny, maxx, maxy), e.g. the dead
        ends a tile's edge makes

    Returns
    -------
    dict with ``precision``, ``recall``, ``f1`` (1.0 when both sets are empty),
    ``n_true``, ``n_pred``, ``matched``.
    """
    a, b = node_xy(G_true, kind), node_xy(G_pred, kind)
    if exclude_within_m is not None and bounds is not None:
        a, b = _inside(a, bounds, exclude_within_m), _inside(b, bounds, exclude_within_m)
    return point_scores(a, b, radius_m)


def point_scores(a: np.ndarray, b: np.ndarray, radius_m: float) -> dict[str, float]:
    """:func:`node_scores` of two point sets: true ``a`` and predicted ``b``, (N, 2) metres."""
    matched = len(match_points(a, b, radius_m)[0])
    precision = matched / len(b) if len(b) else (1.0 if len(a) == 0 else 0.0)
    recall = matched / len(a) if len(a) else (1.0 if len(b) == 0 else 0.0)
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return dict(precision=precision, recall=recall, f1=f1, n_true=len(a), n_pred=len(b), matched=matched)


def _inside(xy: np.ndarray, bounds: tuple[float, float, float, float], margin: float) -> np.ndarray:
    minx, miny, maxx, maxy = bounds
    keep = (xy[:, 0] > minx + margin) & (xy[:, 0] < maxx - margin) & (xy[:, 1] > miny + margin) & (xy[:, 1] < maxy - margin)
    return xy[keep]


def match_points(a: np.ndarray, b: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The one-to-one matching of points ``a`` to ``b`` within ``radius_m`` with the most pairs.

    Returns
    -------
    (indices into a, indices into b) of the matched pairs, int arrays of equal length.
    """
    none = (np.zeros(0, int), np.zeros(0, int))
    if len(a) == 0 or len(b) == 0:
        return none
    near = cKDTree(a).sparse_distance_matrix(cKDTree(b), radius_m, output_type="coo_matrix")
    if near.nnz == 0:
        return none
    # only nodes with a neighbour in range take part; an infeasible pair costs
    # more than all feasible ones together, so the assignment maximises matches
    ra, rb = np.unique(near.row), np.unique(near.col)
    cost = np.full((len(ra), len(rb)), 1e9)
    cost[np.searchsorted(ra, near.row), np.searchsorted(rb, near.col)] = near.data
    rows, cols = linear_sum_assignment(cost)
    ok = cost[rows, cols] <= radius_m
    return ra[rows[ok]], rb[cols[ok]]


# --------------------------------------------------------------------------- all


def _lines(G: nx.Graph) -> np.ndarray:
    return np.array([d["geometry"] for *_, d in G.edges(data=True) if d.get("geometry") is not None], dtype=object)


def _share_near(lines: np.ndarray, others: np.ndarray, distance_m: float, step_m: float = 2.0) -> float:
    # share of the length of ``lines`` within ``distance_m`` of ``others``,
    # from points every ``step_m`` along them
    lengths = shapely.length(lines) if len(lines) else np.zeros(0)
    total = float(lengths.sum())
    if total == 0:
        return math.nan
    if len(others) == 0:
        return 0.0
    counts = np.maximum(np.ceil(lengths / step_m).astype(int), 1)
    line = np.repeat(np.arange(len(lines)), counts)
    fraction = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 0.5) / counts[line]
    points = shapely.line_interpolate_point(lines[line], fraction, normalized=True)
    hit = np.zeros(len(points), bool)
    hit[shapely.STRtree(others).query(points, predicate="dwithin", distance=distance_m)[0]] = True
    return float((hit * (lengths / counts)[line]).sum() / total)


def length_share_near(G: nx.Graph, other: nx.Graph, distance_m: float) -> float:
    """Share of the street length of ``G`` that lies within ``distance_m`` (metres) of a street of ``other``.

    With ``G`` the truth it is how much of the true network an extraction found; with ``G`` the
    extraction, how much of it is real. NaN for a graph without length, 0.0 against an empty one.

    Examples
    --------
    A 100 m street against one that covers its first 60 m (a 2 m offset is within 5 m):

    >>> import networkx as nx, shapely
    >>> from streetlib.graph import add_street
    >>> true, found = nx.Graph(), nx.Graph()
    >>> add_street(true, 0, 1, shapely.LineString([(0, 0), (100, 0)]))
    >>> add_street(found, 0, 1, shapely.LineString([(0, 2), (60, 2)]))
    >>> round(length_share_near(true, found, 5.0), 2), length_share_near(found, true, 5.0)
    (0.64, 1.0)
    """
    return _share_near(_lines(G), _lines(other), distance_m)


def compare_graphs(
    G_true: nx.Graph,
    G_pred: nx.Graph,
    *,
    bounds: tuple[float, float, float, float] | None = None,
    radii_m: tuple[float, ...] = (10.0, 20.0),
    border_m: float = 10.0,
    **apls_params: Any,
) -> dict[str, float]:
    """Every round-trip score of one tile.

    Parameters
    ----------
    G_true, G_pred : street graphs in the same metric CRS
    bounds : the tile's (minx, miny, maxx, maxy); dead ends closer than
        ``border_m`` to its border are not scored (the border cuts streets)
    radii_m : intersection matching radii (metres)
    **apls_params : passed to :func:`apls`

    Returns
    -------
    dict: ``apls``; ``intersection_f1_<r>m``, ``intersection_precision_<r>m``,
    ``intersection_recall_<r>m`` per radius; ``dead_end_f1`` (at the largest
    radius); ``length_true_m``, ``length_pred_m``, ``length_error``
    (relative, signed); ``length_recall`` / ``length_precision``: the share
    of the true (extracted) length within the first radius of an extracted
    (true) street; ``n_intersections_true``, ``n_intersections_pred``.
    """
    out: dict[str, float] = {"apls": apls(G_true, G_pred, **apls_params)}
    for r in radii_m:
        s = node_scores(G_true, G_pred, kind="intersection", radius_m=r)
        tag = f"{r:g}m"
        out[f"intersection_f1_{tag}"] = s["f1"]
        out[f"intersection_precision_{tag}"] = s["precision"]
        out[f"intersection_recall_{tag}"] = s["recall"]
        out["n_intersections_true"], out["n_intersections_pred"] = s["n_true"], s["n_pred"]
    d = node_scores(G_true, G_pred, kind="dead_end", radius_m=max(radii_m), exclude_within_m=border_m if bounds else None, bounds=bounds)
    out["dead_end_f1"] = d["f1"]
    length_true = sum(float(d["length"]) for *_, d in G_true.edges(data=True))
    length_pred = sum(float(d["length"]) for *_, d in G_pred.edges(data=True))
    out["length_true_m"], out["length_pred_m"] = length_true, length_pred
    # where the length goes: true streets with an extracted one near them, and vice versa
    near = max(radii_m[0], 0.0) if radii_m else 10.0
    out["length_recall"] = length_share_near(G_true, G_pred, near)
    out["length_precision"] = length_share_near(G_pred, G_true, near)
    out["length_error"] = (length_pred - length_true) / length_true if length_true else (0.0 if length_pred == 0 else math.inf)
    return out


# --------------------------------------------------------------------------- without a truth graph


def raster_fidelity(
    raster: np.ndarray,
    G: nx.Graph,
    *,
    transform: Any,
    stroke_px: int = 3,
    tolerance_px: int = 1,
    threshold: float = 127,
    spur_m: float = 20.0,
    loop_m2: float = 400.0,
) -> dict[str, float]:
    """How well a graph explains the street raster it was extracted from, with no truth graph.

    What a synthesized raster gives: its strokes are ragged and uneven in width, with specks
    and holes, and nothing says where its streets truly run. The graph is drawn again at the
    stroke width (:func:`streetlib.rasterize.rasterize_streets`) and compared with the
    binarized raster, ``tolerance_px`` either way.

    Parameters
    ----------
    raster : street raster (H, W), street above ``threshold``
    G : the graph extracted from it, in the CRS of ``transform``
    transform : the raster's affine transform
    stroke_px : stroke width the graph is drawn at
    spur_m, loop_m2 : a dead-end edge shorter than ``spur_m`` counts as a spur; a face of the
        graph smaller than ``loop_m2`` as a small loop

    Returns
    -------
    dict: ``explained_share`` (share of street pixels within ``tolerance_px`` of the redrawn
    graph; 1 = every street pixel is accounted for), ``off_street_share`` (share of the graph's
    length more than ``tolerance_px`` from a street pixel; 0 = the graph stays on the streets),
    ``spurs_per_km`` and ``small_loops_per_km`` (per km of graph), ``length_km``, and
    ``street_px``, the number of street pixels (to pool ``explained_share`` over rasters by
    pixel: a plain mean over rasters weighs a raster with ten street pixels like one with ten
    thousand).
    """
    import cv2

    from streetlib.rasterize import rasterize_streets

    street = np.asarray(raster) > threshold
    lines = _lines(G)
    length_m = float(shapely.length(lines).sum()) if len(lines) else 0.0
    kernel = np.ones((2 * tolerance_px + 1, 2 * tolerance_px + 1), np.uint8)
    drawn = rasterize_streets(lines, transform, street.shape, width_px=stroke_px) > 0
    near_drawn = cv2.dilate(drawn.astype(np.uint8), kernel) > 0
    explained = float((street & near_drawn).sum() / street.sum()) if street.any() else math.nan
    off = math.nan
    if length_m > 0:
        near_street = cv2.dilate(street.astype(np.uint8), kernel) > 0
        pixel_m = abs(transform.a)
        counts = np.maximum(np.ceil(shapely.length(lines) / (pixel_m / 2)).astype(int), 1)
        which = np.repeat(np.arange(len(lines)), counts)
        fraction = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 0.5) / counts[which]
        points = shapely.line_interpolate_point(lines[which], fraction, normalized=True)
        cols, rows = ~transform * (shapely.get_x(points), shapely.get_y(points))
        rows = np.clip(np.floor(rows).astype(int), 0, street.shape[0] - 1)
        cols = np.clip(np.floor(cols).astype(int), 0, street.shape[1] - 1)
        weights = (shapely.length(lines) / counts)[which]
        off = float((weights * ~near_street[rows, cols]).sum() / weights.sum())
    km = length_m / 1000.0
    spurs = sum(1 for u, v, d in G.edges(data=True)
                if (G.degree(u) == 1) != (G.degree(v) == 1) and float(d["length"]) < spur_m)
    loops = 0
    if len(lines):
        faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.union_all(lines))))
        loops = int((shapely.area(faces) < loop_m2).sum()) if len(faces) else 0
    return {
        "explained_share": explained,
        "off_street_share": off,
        "spurs_per_km": spurs / km if km else math.nan,
        "small_loops_per_km": loops / km if km else math.nan,
        "length_km": km,
        "street_px": int(street.sum()),
    }
