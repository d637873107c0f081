"""Street layout statistics: the paper's five metrics, extras, set comparisons.

The contract is docs/statistics.md and the paper's
"Statistical Evaluation" section (Yang et al. 2023, after Sawsan 2014). All
metrics work on the *undirected simple* street graph: a ``MultiGraph`` or
``MultiDiGraph`` (osmnx) is reduced first, keeping the shorter of parallel
edges (:func:`to_simple_graph`). Lengths are metres, areas km².

Paper metrics (keys of :func:`layout_metrics`, :data:`PAPER_METRICS`)
    ``connectivity_index`` (t_ci), ``intersection_count`` (t_id; also
    ``intersection_density_per_km2``), ``total_street_length_m`` (g_sl),
    ``transportation_convenience`` (g_tc), ``metric_reach_m`` (g_mr).

Extras (:func:`layout_extras`), because five numbers cannot tell a good layout
from a bad one
    ``dead_end_share``, ``degree_3_share``, ``degree_4plus_share``,
    ``orientation_entropy``, ``largest_component_length_share``,
    ``block_count``, ``vertex_count``, ``edge_count``.

Edge cases never raise. A metric that is undefined for the input (no vertex
pair far enough apart, no vertex of degree other than 2, an empty graph)
returns NaN and emits a :class:`MetricWarning`; counts and lengths of an empty
graph are 0. Filter with ``warnings.simplefilter("ignore", MetricWarning)``
when scoring thousands of tiles.

Conventions used throughout
    * degree: networkx's, on the simple undirected graph; a self-loop adds 2
      (a loop street leaves and re-enters its vertex);
    * edge length: the ``length`` attribute; when it is missing, negative or
      not a number it is computed from ``geometry`` (a shapely geometry or WKT),
      else from the node coordinates ``x``, ``y``, else it is NaN and every
      metric that needs lengths returns NaN with a warning;
    * shortest paths: :func:`scipy.sparse.csgraph.dijkstra` on the edge-length
      matrix; self-loops never shorten a path, zero-length edges are edges.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import networkx as nx
import numpy as np
import pandas as pd
import scipy.sparse as sp
import shapely
from scipy import stats
from scipy.sparse.csgraph import connected_components, dijkstra

from streetlib.errors import MetricWarning, warn_undefined

__all__ = [
    "EXTRA_METRICS",
    "METRIC_LABELS",
    "PAPER_METRICS",
    "MetricWarning",
    "block_count",
    "compare_sets",
    "connectivity_index",
    "dead_end_share",
    "degree_distribution",
    "intersection_count",
    "intersection_density",
    "largest_component_length_share",
    "layout_extras",
    "layout_metrics",
    "metric_reach",
    "metric_table",
    "orientation_entropy",
    "axis_aligned_share",
    "to_simple_graph",
    "total_street_length",
    "transportation_convenience",
    "vertex_metric_reach",
]

#: the paper's five statistics, in the order of its figure (t_ci, t_id, g_sl, g_tc, g_mr)
PAPER_METRICS: tuple[str, ...] = (
    "connectivity_index",
    "intersection_count",
    "total_street_length_m",
    "transportation_convenience",
    "metric_reach_m",
)

#: the paper's short names for them (t_ci, t_id, g_sl, g_tc, g_mr), for tables and legends
PAPER_SYMBOLS: dict[str, str] = dict(zip(PAPER_METRICS, ("t_ci", "t_id", "g_sl", "g_tc", "g_mr"), strict=True))

#: the statistics of :func:`layout_extras` that describe quality beyond the paper
EXTRA_METRICS: tuple[str, ...] = (
    "dead_end_share",
    "degree_3_share",
    "degree_4plus_share",
    "orientation_entropy",
    "largest_component_length_share",
    "block_count",
    "city_block_count",
    "circuity",
)

#: axis labels with units, for tables and figures
METRIC_LABELS: dict[str, str] = {
    "connectivity_index": "connectivity index $t_{ci}$ (mean degree)",
    "intersection_count": "intersections $t_{id}$ (count per tile)",
    "intersection_density_per_km2": "intersection density (1/km²)",
    "total_street_length_m": "total street length $g_{sl}$ (m)",
    "transportation_convenience": "transportation convenience $g_{tc}$ ($d_E/d_D$)",
    "metric_reach_m": "metric reach $g_{mr}$ (m within 500 m)",
    "dead_end_share": "dead-end share",
    "degree_3_share": "share of 3-way junctions",
    "degree_4plus_share": "share of 4+-way junctions",
    "orientation_entropy": "orientation entropy (nats)",
    "largest_component_length_share": "largest component (share of length)",
    "block_count": "blocks (count per tile)",
    "city_block_count": "city blocks of 0.4 ha or more (count per tile)",
    "circuity": "circuity (street length / straight distance)",
    "vertex_count": "vertices (count)",
    "edge_count": "edges (count)",
}

#: the paper's defaults ("Statistical Evaluation")
DEFAULT_N_PAIRS = 100
DEFAULT_MIN_EUCLIDEAN_M = 250.0
DEFAULT_RADIUS_M = 500.0
#: smallest face counted as a block; drops traffic islands and the sliver
#: faces that raster extraction leaves at corners (a 20 m x 25 m block is kept)
DEFAULT_MIN_BLOCK_AREA_M2 = 500.0
#: smallest face counted as a city block (0.4 ha, a 50 m x 80 m block): the 40-60 m round loops a
#: model may draw are not blocks a designer would keep (the layouts issue's target)
CITY_BLOCK_AREA_M2 = 4000.0

# Convenience samples pairs by rejection (8 x n_pairs draws a round); when
# eligible pairs are too rare for that, it enumerates all pairs, up to this
# many (16 MB of distances).
_SAMPLING_ROUNDS = 8
_ENUMERATE_MAX_PAIRS = 2_000_000
# Metric reach runs Dijkstra on blocks of sources so that its dense distance
# matrix stays ~ this many floats (32 MB).
_REACH_BLOCK_FLOATS = 4_000_000


# --------------------------------------------------------------------------- graph arrays


@dataclass(frozen=True, eq=False)
class _StreetArrays:
    """The simple undirected graph as arrays; built once, shared by all metrics."""

    nodes: list[Any]
    xy: np.ndarray  # (n, 2) float64, NaN where a coordinate is missing
    u: np.ndarray  # (m,) int64, u <= v
    v: np.ndarray
    length_m: np.ndarray  # (m,) float64, NaN where undeterminable
    geometry: list[Any]  # (m,) the raw ``geometry`` attribute (shapely, WKT or None)
    crs: Any

    @property
    def n(self) -> int:
        return len(self.nodes)

    @property
    def m(self) -> int:
        return int(self.u.size)

    @cached_property
    def degree(self) -> np.ndarray:
        # a self-loop has u == v and so adds 2, as in networkx
        return np.bincount(self.u, minlength=self.n) + np.bincount(self.v, minlength=self.n)

    @cached_property
    def lengths_known(self) -> bool:
        return bool(np.all(np.isfinite(self.length_m)))

    @cached_property
    def csgraph(self) -> sp.csr_array:
        """Symmetric edge-length matrix without self-loops (they never shorten a path)."""
        keep = self.u != self.v
        return _length_matrix(self.u[keep], self.v[keep], self.length_m[keep], self.n)


def _length_matrix(u: np.ndarray, v: np.ndarray, length_m: np.ndarray, n: int) -> sp.csr_array:
    """Symmetric (n, n) edge-length matrix of unique, non-loop (u, v) pairs."""
    # pairs are unique, so no duplicate gets summed; explicit zeros stay
    # explicit and scipy treats them as zero-length edges
    return sp.csr_array(
        (np.concatenate([length_m, length_m]), (np.concatenate([u, v]), np.concatenate([v, u]))),
        shape=(n, n),
    )


def _edge_length(data: Mapping[str, Any], xy_u: np.ndarray, xy_v: np.ndarray) -> tuple[float, Any]:
    """Length in metres and geometry of one edge, following the module's fallbacks."""
    geometry = _as_geometry(data.get("geometry"))
    try:
        length = float(data["length"])
    except (KeyError, TypeError, ValueError):
        length = math.nan
    if math.isfinite(length) and length >= 0:
        return length, geometry
    if geometry is not None:
        return float(geometry.length), geometry
    return float(np.hypot(*(xy_v - xy_u))), geometry  # NaN if a coordinate is missing


def _as_geometry(value: Any) -> Any:
    if value is None:
        return None
    if isinstance(value, shapely.Geometry):
        return None if value.is_empty else value
    if isinstance(value, str):  # GraphML stores geometry as WKT
        try:
            geometry = shapely.from_wkt(value)
        except shapely.errors.ShapelyError:
            return None
        return None if geometry.is_empty else geometry
    return None


def _float_array(values: list[Any]) -> np.ndarray:
    """Floats of a list of attribute values; None or unparsable entries become NaN."""
    try:
        return np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):  # the slow path only when some value is odd
        out = np.empty(len(values), dtype=np.float64)
        for k, value in enumerate(values):
            try:
                out[k] = float(value)
            except (TypeError, ValueError):
                out[k] = math.nan
        return out


def _edge_list(G: nx.Graph, index: Mapping[Any, int]) -> list[tuple[int, int, Mapping[str, Any]]]:
    """(i, j, data) of every edge, by node position; each undirected edge once."""
    # G.adjacency() hands out the raw adjacency dicts: 3-4x faster than G.edges(data=True)
    directed, multi = G.is_directed(), G.is_multigraph()
    edges = []
    for a, neighbours in G.adjacency():
        i = index[a]
        for b, data in neighbours.items():
            j = index[b]
            if not directed and j < i:
                continue  # the same edge seen from its other end
            if multi:
                edges.extend((i, j, d) for d in data.values())
            else:
                edges.append((i, j, data))
    return edges


def _street_arrays(G: nx.Graph | _StreetArrays) -> _StreetArrays:
    """Reduce any networkx graph to :class:`_StreetArrays` (never mutates ``G``)."""
    if isinstance(G, _StreetArrays):
        return G
    nodes = list(G.nodes)
    index = {node: i for i, node in enumerate(nodes)}
    xy = np.column_stack(
        [_float_array([x for _, x in G.nodes(data="x")]), _float_array([y for _, y in G.nodes(data="y")])]
    ).reshape(-1, 2)
    edges = _edge_list(G, index)
    i = np.fromiter((a for a, _, _ in edges), dtype=np.int64, count=len(edges))
    j = np.fromiter((b for _, b, _ in edges), dtype=np.int64, count=len(edges))
    u, v = np.minimum(i, j), np.maximum(i, j)
    length_m = _float_array([d.get("length") for _, _, d in edges])
    geometries = [d.get("geometry") for _, _, d in edges]
    for k in np.flatnonzero(~(length_m >= 0) | ~np.isfinite(length_m)):
        length_m[k], geometries[k] = _edge_length(edges[k][2], xy[i[k]], xy[j[k]])
    if u.size:
        # parallel edges (multigraphs, both directions of a digraph): keep the
        # shortest; NaN sorts last so a known length wins over an unknown one
        order = np.lexsort((length_m, v, u))
        u, v, length_m = u[order], v[order], length_m[order]
        first = np.ones(u.size, dtype=bool)
        first[1:] = (u[1:] != u[:-1]) | (v[1:] != v[:-1])
        keep = order[first]
        u, v, length_m = u[first], v[first], length_m[first]
        geometries = [geometries[k] for k in keep]
    return _StreetArrays(
        nodes=nodes, xy=xy, u=u, v=v, length_m=length_m, geometry=geometries, crs=G.graph.get("crs")
    )


def to_simple_graph(G: nx.Graph) -> nx.Graph:
    """The undirected simple street graph every metric works on.

    Parameters
    ----------
    G : networkx.Graph, DiGraph, MultiGraph or MultiDiGraph
        Street graph following docs/design.md "Conventions" (node ``x``, ``y`` in metres,
        edge ``length`` in metres, optional ``geometry``).

    Returns
    -------
    networkx.Graph
        A new graph with the same nodes (and node attributes); of parallel
        edges (including both directions of a directed street) the shortest
        is kept with its attributes; ``length`` is filled in where it was
        missing (see the module docstring). ``G`` is not modified.
    """
    arrays = _street_arrays(G)
    H = nx.Graph()
    H.graph.update(G.graph)
    H.add_nodes_from(G.nodes(data=True))
    # look up the kept edge's attributes: the shortest parallel edge
    best: dict[tuple[int, int], dict[str, Any]] = {}
    index = {node: i for i, node in enumerate(arrays.nodes)}
    for a, b, data in G.edges(data=True):
        i, j = sorted((index[a], index[b]))
        length, _ = _edge_length(data, arrays.xy[i], arrays.xy[j])
        kept = best.get((i, j))
        if kept is None or (length < kept["length"]) or (math.isnan(kept["length"]) and not math.isnan(length)):
            best[(i, j)] = {**data, "length": length}
    for (i, j), data in best.items():
        H.add_edge(arrays.nodes[i], arrays.nodes[j], **data)
    return H


# --------------------------------------------------------------------------- paper metrics


def connectivity_index(G: nx.Graph) -> float:
    """Connectivity index t_ci: mean degree over vertices whose degree is not 2.

    Source: paper "Statistical Evaluation", Eq. for t_ci; docs/statistics.md.
    Isolated vertices (degree 0) count, as the definition says; a self-loop
    adds 2 to its vertex's degree.

    Parameters
    ----------
    G : networkx graph
        Street graph (any networkx type; reduced by :func:`to_simple_graph`).

    Returns
    -------
    float
        Mean degree (dimensionless). NaN with a :class:`MetricWarning` when no
        vertex has a degree other than 2 (empty graph, a single ring).
    """
    return _connectivity_index(_street_arrays(G))


def _connectivity_index(a: _StreetArrays) -> float:
    degree = a.degree[a.degree != 2]
    if degree.size == 0:
        warn_undefined("connectivity index undefined: no vertex with degree other than 2; returning NaN")
        return math.nan
    return float(degree.mean())


def intersection_count(G: nx.Graph) -> int:
    """Intersection count t_id: number of vertices of degree greater than 2.

    Source: paper "Statistical Evaluation" (the paper calls this count, per
    512 x 512 patch, the intersection density); docs/statistics.md.

    Parameters
    ----------
    G : networkx graph

    Returns
    -------
    int
        Count of vertices with degree > 2; 0 for an empty graph.
    """
    return int(np.count_nonzero(_street_arrays(G).degree > 2))


def intersection_density(G: nx.Graph, *, area_km2: float | None = None) -> float:
    """Intersection density: vertices of degree > 2 per km².

    Source: docs/statistics.md (t_id per km²).

    Parameters
    ----------
    G : networkx graph
    area_km2 : float, optional
        Area of the patch in km² (a 512 x 512 tile at 5 m/px is 6.5536 km²).
        If omitted, ``G.graph["area_km2"]`` is used when present, else the
        axis-aligned bounding box of the node coordinates (which underestimates
        the tile area of a sparse layout: pass the area when you know it).

    Returns
    -------
    float
        Intersections per km²; NaN with a warning when the area is zero or unknown.
    """
    a = _street_arrays(G)
    return _intersection_density(a, _area_km2(a, area_km2, G.graph))


def _area_km2(a: _StreetArrays, area_km2: float | None, graph_attrs: Mapping[str, Any]) -> float:
    if area_km2 is None:
        area_km2 = graph_attrs.get("area_km2")
    if area_km2 is not None:
        try:
            return float(area_km2)
        except (TypeError, ValueError):
            return math.nan
    xy = a.xy[np.all(np.isfinite(a.xy), axis=1)]
    if xy.shape[0] == 0:
        return math.nan
    extent = xy.max(axis=0) - xy.min(axis=0)
    return float(extent[0] * extent[1]) / 1e6


def _intersection_density(a: _StreetArrays, area_km2: float) -> float:
    if not (math.isfinite(area_km2) and area_km2 > 0):
        warn_undefined(f"intersection density undefined: area {area_km2} km²; returning NaN")
        return math.nan
    return float(np.count_nonzero(a.degree > 2)) / area_km2


def total_street_length(G: nx.Graph) -> float:
    """Total street length g_sl: sum of edge lengths, in metres.

    Source: paper "Statistical Evaluation"; docs/statistics.md. Each
    undirected street counts once (parallel edges reduced to the shortest).

    Parameters
    ----------
    G : networkx graph

    Returns
    -------
    float
        Metres; 0.0 for a graph without edges; NaN with a warning if an
        edge's length cannot be determined.
    """
    return _total_street_length(_street_arrays(G))


def _total_street_length(a: _StreetArrays) -> float:
    if not a.lengths_known:
        warn_undefined("total street length undefined: an edge has no length, geometry or coordinates")
        return math.nan
    return float(a.length_m.sum())


def transportation_convenience(
    G: nx.Graph,
    *,
    n_pairs: int = DEFAULT_N_PAIRS,
    min_euclidean_m: float = DEFAULT_MIN_EUCLIDEAN_M,
    seed: int | np.random.Generator = 0,
) -> float:
    """Transportation convenience g_tc: mean of d_E / d_D over sampled vertex pairs.

    Source: paper "Statistical Evaluation" (100 pairs, d_E > 0.25 km);
    docs/statistics.md (seeded; an unreachable pair counts 0).

    Pairs are unordered pairs of distinct vertices (every graph node, degree-2
    nodes included) with Euclidean distance d_E strictly greater than
    ``min_euclidean_m``, drawn uniformly *without replacement* from all such
    pairs with :class:`numpy.random.Generator` seeded by ``seed``. When fewer
    than ``n_pairs`` pairs are eligible, all of them are used, each once.
    d_D is the shortest network distance (edge lengths); a pair with no path
    contributes 0. Vertices without coordinates are never sampled.

    Parameters
    ----------
    G : networkx graph
    n_pairs : int, keyword-only
        Number of source/destination pairs (paper: 100).
    min_euclidean_m : float, keyword-only
        Pairs must be farther apart than this, in metres (paper: 250).
    seed : int or numpy.random.Generator, keyword-only
        Same seed, same pairs, same value.

    Returns
    -------
    float
        Dimensionless, in [0, 1] for lengths at least as long as the straight
        line. NaN with a warning when no pair is eligible or lengths are unknown.
    """
    return _transportation_convenience(
        _street_arrays(G), n_pairs=n_pairs, min_euclidean_m=min_euclidean_m, seed=seed
    )


def _sample_pairs(
    xy: np.ndarray, n_pairs: int, min_euclidean_m: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Indices (i, j), i < j, of up to ``n_pairs`` distinct eligible pairs, uniformly."""
    n = xy.shape[0]
    total = n * (n - 1) // 2
    if n_pairs < 1 or n < 2:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    if total > 4 * n_pairs:
        # Rejection: ordered draws of two distinct vertices, folded, are i.i.d.
        # uniform over all pairs; the eligible ones in order of first
        # appearance are a uniform sample without replacement among eligible pairs.
        codes = np.empty(0, dtype=np.int64)
        for _ in range(_SAMPLING_ROUNDS):
            a, b = rng.integers(0, n, size=(2, 8 * n_pairs))
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            ok = (lo != hi) & (np.hypot(*(xy[lo] - xy[hi]).T) > min_euclidean_m)
            codes = np.concatenate([codes, lo[ok] * n + hi[ok]])
            _, first = np.unique(codes, return_index=True)
            codes = codes[np.sort(first)]
            if codes.size >= n_pairs:
                return np.divmod(codes[:n_pairs], n)
        if total > _ENUMERATE_MAX_PAIRS:
            warn_undefined(f"only {codes.size} eligible vertex pairs found by sampling; using them")
            return np.divmod(codes, n)
    # few pairs, or eligible ones rare: enumerate them all
    i, j = np.triu_indices(n, k=1)
    eligible = np.flatnonzero(np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]) > min_euclidean_m)
    if eligible.size > n_pairs:
        eligible = rng.choice(eligible, size=n_pairs, replace=False)
    return i[eligible], j[eligible]


def _transportation_convenience(
    a: _StreetArrays, *, n_pairs: int, min_euclidean_m: float, seed: int | np.random.Generator
) -> float:
    if not a.lengths_known:
        warn_undefined("transportation convenience undefined: an edge has no length; returning NaN")
        return math.nan
    rng = np.random.default_rng(seed)
    located = np.flatnonzero(np.all(np.isfinite(a.xy), axis=1))
    i, j = _sample_pairs(a.xy[located], int(n_pairs), float(min_euclidean_m), rng)
    if i.size == 0:
        warn_undefined(
            f"transportation convenience undefined: no vertex pair farther apart than "
            f"{min_euclidean_m} m; returning NaN"
        )
        return math.nan
    i, j = located[i], located[j]
    d_e = np.hypot(*(a.xy[i] - a.xy[j]).T)
    sources, row = np.unique(i, return_inverse=True)
    d_d = dijkstra(a.csgraph, directed=True, indices=sources)[row, j]
    # unreachable (inf) -> 0 as the contract says; d_D == 0 only for bogus lengths
    ratio = np.divide(d_e, d_d, out=np.zeros_like(d_e), where=np.isfinite(d_d) & (d_d > 0))
    return float(ratio.mean())


def vertex_metric_reach(G: nx.Graph, *, radius_m: float = DEFAULT_RADIUS_M) -> np.ndarray:
    """Street length reachable from each vertex within ``radius_m`` of network distance.

    Source: paper "Statistical Evaluation" (metric reach, 0.5 km); docs/statistics.md
    (the reachable part of partly reached edges counted once).

    From a source s with network distances d (:func:`scipy.sparse.csgraph.dijkstra`
    with ``limit=radius_m``), an edge (u, v) of length L contributes::

        min(L, max(0, r - d_u) + max(0, r - d_v))

    which is exactly the length of the set of points on the edge within
    network distance r of s: the whole edge when it is reached from either
    end (d_u + L <= r), the parts reached from each end otherwise, their
    overlap counted once (capped at L). A self-loop at u contributes
    min(L, 2 max(0, r - d_u)).

    Implementation: one bounded Dijkstra per vertex, in blocks of sources,
    except for dead ends, whose distances are their neighbour's plus the
    dead-end edge (exact, and a quarter fewer searches on street graphs);
    the per-edge sums run as a sparse product with the incidence matrix.

    Parameters
    ----------
    G : networkx graph
    radius_m : float, keyword-only
        Network distance in metres (paper: 500).

    Returns
    -------
    ndarray of float64, shape (n,)
        Metres, in the order of ``list(G.nodes)``; all NaN (with a warning)
        when an edge length is unknown.
    """
    return _vertex_metric_reach(_street_arrays(G), radius_m=radius_m)


def _vertex_metric_reach(a: _StreetArrays, *, radius_m: float) -> np.ndarray:
    r = float(radius_m)
    if not a.lengths_known:
        warn_undefined("metric reach undefined: an edge has no length; returning NaN")
        return np.full(a.n, math.nan)
    reach = np.zeros(a.n, dtype=np.float64)
    if a.m == 0 or a.n == 0:
        return reach
    u, v, length = a.u, a.v, a.length_m
    # Dead ends (a quarter to a third of a street graph's vertices) need no
    # Dijkstra of their own. For a leaf x on edge (x, w) of length L:
    # d_s(x) = d_s(w) + L for every other source s, so the formula gives the
    # edge min(L, a_w) and x's slack is never needed; and d_x(y) = L + d_w(y),
    # so x's row is w's row with radius r - L, plus its own edge, min(L, r).
    # Leaves of an isolated edge (both ends degree 1) stay in the core.
    is_leaf = a.degree == 1
    leaf_edge = (u != v) & (is_leaf[u] ^ is_leaf[v])
    leaf = np.where(is_leaf[u], u, v)[leaf_edge]
    hub = np.where(is_leaf[u], v, u)[leaf_edge]
    leaf_length = length[leaf_edge]
    core = np.ones(a.n, dtype=bool)
    core[leaf] = False
    core_nodes = np.flatnonzero(core)
    n_core = core_nodes.size
    position = np.full(a.n, -1, dtype=np.int64)
    position[core_nodes] = np.arange(n_core)
    inner = core[u] & core[v] & (u != v)
    csgraph = _length_matrix(position[u[inner]], position[v[inner]], length[inner], n_core)
    # unsigned incidence over core vertices: 1 at (u, e) and (v, e), 2 for a
    # self-loop, and only the hub end for a dead-end edge
    ends = np.concatenate([u, v])
    edge_ids = np.tile(np.arange(a.m), 2)
    keep = core[ends]
    incidence = sp.csr_array((np.ones(keep.sum()), (position[ends[keep]], edge_ids[keep])), shape=(n_core, a.m))
    # leaves ordered by their hub's core position, to attach them to its block
    order = np.argsort(position[hub], kind="stable")
    leaf, hub_pos, leaf_length = leaf[order], position[hub][order], leaf_length[order]
    block = max(1, _REACH_BLOCK_FLOATS // max(n_core, 1))
    for start in range(0, n_core, block):
        stop = min(n_core, start + block)
        dist = dijkstra(csgraph, directed=True, indices=np.arange(start, stop), limit=r)
        # Only a few % of (source, vertex) pairs lie within r: keep them
        # sparse as the slack a_x = r - d_x > 0
        flat = np.flatnonzero(dist < r)
        rows, cols = np.divmod(flat, n_core)
        slack = sp.csr_array(
            (r - dist.ravel()[flat], cols, np.searchsorted(rows, np.arange(stop - start + 1))),
            shape=(stop - start, n_core),
        )
        # a leaf's row is its hub's row with radius r - L (negative slack adds 0 below)
        lo, hi = np.searchsorted(hub_pos, [start, stop])
        leaf_slack = slack[hub_pos[lo:hi] - start]
        leaf_slack.data = np.maximum(leaf_slack.data - np.repeat(leaf_length[lo:hi], np.diff(leaf_slack.indptr)), 0.0)
        # slack @ incidence = a_u + a_v for every edge touching a reached
        # vertex; capped at L it is the edge's reachable length
        per_edge = sp.vstack([slack, leaf_slack], format="csr") @ incidence
        per_edge.data = np.minimum(per_edge.data, length[per_edge.indices])
        total = np.asarray(per_edge.sum(axis=1)).ravel()
        reach[core_nodes[start:stop]] = total[: stop - start]
        # a leaf's own edge came out as min(L, r - L); it is min(L, r)
        own = leaf_length[lo:hi]
        reach[leaf[lo:hi]] = (
            total[stop - start :] + np.minimum(own, r) - np.minimum(own, np.maximum(r - own, 0.0))
        )
    return reach


def metric_reach(G: nx.Graph, *, radius_m: float = DEFAULT_RADIUS_M) -> float:
    """Metric reach g_mr: mean over vertices of the street length reachable within ``radius_m``.

    Source: paper "Statistical Evaluation"; docs/statistics.md. The mean
    is over all graph nodes (degree-2 nodes included); see
    :func:`vertex_metric_reach` for the per-vertex formula.

    Parameters
    ----------
    G : networkx graph
    radius_m : float, keyword-only
        Network distance in metres (paper: 500).

    Returns
    -------
    float
        Metres; NaN with a warning for a graph without vertices or with an
        edge of unknown length.
    """
    return _metric_reach(_street_arrays(G), radius_m=radius_m)


def _metric_reach(a: _StreetArrays, *, radius_m: float) -> float:
    if a.n == 0:
        warn_undefined("metric reach undefined: the graph has no vertices; returning NaN")
        return math.nan
    return float(_vertex_metric_reach(a, radius_m=radius_m).mean())


def layout_metrics(
    G: nx.Graph,
    *,
    seed: int | np.random.Generator = 0,
    area_km2: float | None = None,
    n_pairs: int = DEFAULT_N_PAIRS,
    min_euclidean_m: float = DEFAULT_MIN_EUCLIDEAN_M,
    radius_m: float = DEFAULT_RADIUS_M,
    extras: bool = False,
) -> dict[str, float]:
    """All of the paper's statistics of one layout, as a dict.

    Source: paper "Statistical Evaluation"; docs/statistics.md. The graph
    is reduced once and shared by all metrics (use this rather than the
    single-metric functions when scoring many tiles).

    Parameters
    ----------
    G : networkx graph
    seed : int or numpy.random.Generator, keyword-only
        Seeds the convenience pairs.
    area_km2 : float, keyword-only, optional
        Patch area for ``intersection_density_per_km2`` (see :func:`intersection_density`).
    n_pairs, min_euclidean_m : keyword-only
        See :func:`transportation_convenience`.
    radius_m : float, keyword-only
        See :func:`metric_reach`.
    extras : bool, keyword-only
        Also include :func:`layout_extras` (with its defaults).

    Returns
    -------
    dict
        ``connectivity_index``, ``intersection_count``,
        ``intersection_density_per_km2``, ``total_street_length_m``,
        ``transportation_convenience``, ``metric_reach_m`` (and the extras).

    Examples
    --------
    A 3 x 3 grid of 100 m blocks (4 x 4 vertices):

    >>> import networkx as nx
    >>> from streetlib.metrics import layout_metrics
    >>> G = nx.grid_2d_graph(4, 4)
    >>> nx.set_node_attributes(G, {n: {"x": 100.0 * n[0], "y": 100.0 * n[1]} for n in G})
    >>> nx.set_edge_attributes(G, 100.0, "length")
    >>> m = layout_metrics(G, seed=0)
    >>> m["intersection_count"], m["total_street_length_m"], round(m["connectivity_index"], 3)
    (12, 2400.0, 3.333)
    """
    a = _street_arrays(G)
    result: dict[str, float] = {
        "connectivity_index": _connectivity_index(a),
        "intersection_count": int(np.count_nonzero(a.degree > 2)),
        "intersection_density_per_km2": _intersection_density(a, _area_km2(a, area_km2, G.graph)),
        "total_street_length_m": _total_street_length(a),
        "transportation_convenience": _transportation_convenience(
            a, n_pairs=n_pairs, min_euclidean_m=min_euclidean_m, seed=seed
        ),
        "metric_reach_m": _metric_reach(a, radius_m=radius_m),
    }
    if extras:
        result.update(_layout_extras(a))
    return result


# --------------------------------------------------------------------------- extras


def degree_distribution(G: nx.Graph) -> dict[int, float]:
    """Share of vertices of each degree.

    Parameters
    ----------
    G : networkx graph

    Returns
    -------
    dict of int to float
        degree -> share of all vertices (shares sum to 1; degree-2 and
        isolated vertices included); empty for an empty graph.
    """
    degree = _street_arrays(G).degree
    if degree.size == 0:
        return {}
    counts = np.bincount(degree)
    return {k: float(c) / degree.size for k, c in enumerate(counts) if c}


def _node_shares(a: _StreetArrays) -> dict[str, float]:
    # Among "real" nodes (dead ends and junctions): independent of how many
    # degree-2 interstitial nodes a source leaves in, and of isolated nodes.
    degree = a.degree[(a.degree == 1) | (a.degree >= 3)]
    if degree.size == 0:
        warn_undefined("dead-end and junction shares undefined: no vertex of degree 1 or >= 3")
        return dict.fromkeys(("dead_end_share", "degree_3_share", "degree_4plus_share"), math.nan)
    return {
        "dead_end_share": float(np.mean(degree == 1)),
        "degree_3_share": float(np.mean(degree == 3)),
        "degree_4plus_share": float(np.mean(degree >= 4)),
    }


def dead_end_share(G: nx.Graph) -> float:
    """Share of dead ends among the vertices that are dead ends or junctions.

    Vertices of degree 1 over vertices of degree 1 or >= 3, so that degree-2
    nodes (osmnx keeps none, raw OSM many) and isolated nodes do not matter.
    Note that clipping a layout to a tile makes a dead end of every street
    that leaves the tile, real and synthesized alike.

    Parameters
    ----------
    G : networkx graph

    Returns
    -------
    float
        In [0, 1]; NaN with a warning when there is no such vertex.
    """
    return _node_shares(_street_arrays(G))["dead_end_share"]


def orientation_entropy(
    G: nx.Graph, *, num_bins: int = 36, min_length_m: float = 0.0, weight_by_length: bool = False
) -> float:
    """Shannon entropy (nats) of the street bearings, as :func:`osmnx.bearing.orientation_entropy`.

    Source: Boeing (2019), "Urban spatial order". osmnx only accepts
    unprojected graphs; streetlib graphs are in metres, so bearings here are
    grid bearings of the straight line from u to v in the graph's CRS (true
    bearings up to the UTM meridian convergence, under 2° within a zone).
    As in osmnx: both directions of each undirected edge count, self-loops
    are ignored, and the histogram bins are centred on 0° (``num_bins`` bins).

    Parameters
    ----------
    G : networkx graph
    num_bins : int, keyword-only
        Bins around the compass (36: 10° each).
    min_length_m : float, keyword-only
        Ignore edges shorter than this (metres).
    weight_by_length : bool, keyword-only
        Weight each bearing by its edge length instead of counting edges.

    Returns
    -------
    float
        Entropy in nats, between 0 and ln(num_bins); NaN with a warning when
        there is no edge with a bearing.
    """
    return _orientation_entropy(
        _street_arrays(G), num_bins=num_bins, min_length_m=min_length_m, weight_by_length=weight_by_length
    )


def _chords(a: _StreetArrays, *, min_length_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(dx, dy) from u to v and the length (m) of every edge that has a bearing, as osmnx counts them."""
    delta = a.xy[a.v] - a.xy[a.u]
    keep = (a.u != a.v) & np.all(np.isfinite(delta), axis=1) & ~(a.length_m < min_length_m)
    keep &= np.any(delta != 0, axis=1)  # coincident ends have no bearing
    return delta[keep], a.length_m[keep]


def _orientation_entropy(
    a: _StreetArrays, *, num_bins: int, min_length_m: float, weight_by_length: bool
) -> float:
    delta, length_m = _chords(a, min_length_m=min_length_m)
    if not len(delta):
        warn_undefined("orientation entropy undefined: no edge with a bearing; returning NaN")
        return math.nan
    bearing = np.degrees(np.arctan2(delta[:, 0], delta[:, 1])) % 360.0
    weights = length_m if weight_by_length else np.ones(bearing.size)
    bearing = np.concatenate([bearing, (bearing - 180.0) % 360.0])
    weights = np.concatenate([weights, weights])
    # osmnx's binning: twice the bins, last moved to the front, merged in pairs
    split, _ = np.histogram(bearing, bins=np.linspace(0, 360, 2 * num_bins + 1), weights=weights)
    split = np.roll(split, 1)
    return float(stats.entropy(split[::2] + split[1::2]))


def axis_aligned_share(G: nx.Graph, *, tolerance_deg: float = 5.0) -> float:
    """Share of the street length whose bearing lies within ``tolerance_deg`` of the grid's axes.

    Bearings as in :func:`orientation_entropy` (the straight line from u to v, in the graph's
    CRS), weighted by edge length. Where the CRS is that of the tiles, this says how far a layout
    follows the tile's axes rather than turning freely: bearings spread evenly give
    ``4 * 2 * tolerance_deg / 360`` (0.111 at 5°), a grid along the axes 1. Orientation entropy
    cannot tell: a grid turned by 30° has the same entropy as one along the axes.

    Parameters
    ----------
    G : networkx graph
    tolerance_deg : float, keyword-only
        Half-width (degrees) of the window around each axis, below 45.

    Returns
    -------
    float
        In [0, 1]; NaN with a warning when there is no edge with a bearing.

    >>> import networkx as nx
    >>> G = nx.Graph(crs="EPSG:32633")
    >>> G.add_node(0, x=0.0, y=0.0); G.add_node(1, x=100.0, y=2.0); G.add_node(2, x=100.0, y=100.0)
    >>> G.add_edge(0, 1, length=100.0); G.add_edge(0, 2, length=300.0)
    >>> axis_aligned_share(G)
    0.25
    """
    delta, length_m = _chords(_street_arrays(G))
    if not len(delta):
        warn_undefined("axis-aligned share undefined: no edge with a bearing; returning NaN")
        return math.nan
    off_axis = np.degrees(np.arctan2(np.abs(delta[:, 0]), np.abs(delta[:, 1])))  # 0-90 degrees
    off_axis = np.minimum(off_axis, 90.0 - off_axis)
    return float(length_m[off_axis <= tolerance_deg].sum() / length_m.sum())


def largest_component_length_share(G: nx.Graph) -> float:
    """Share of the total street length in the largest connected component.

    The paper notes that its synthesized layouts fall apart into pieces
    without bridges ("Statistical Evaluation"); 1.0 means one connected
    network. The largest component is the one with the most street length.

    Parameters
    ----------
    G : networkx graph

    Returns
    -------
    float
        In [0, 1]; NaN with a warning when the graph has no street length.
    """
    return _largest_component_length_share(_street_arrays(G))


def _largest_component_length_share(a: _StreetArrays) -> float:
    total = _total_street_length(a) if a.m else 0.0
    if not (math.isfinite(total) and total > 0):
        warn_undefined("largest component share undefined: no street length; returning NaN")
        return math.nan
    _, labels = connected_components(a.csgraph, directed=False)
    per_component = np.bincount(labels[a.u], weights=a.length_m)
    return float(per_component.max() / total)


def block_count(G: nx.Graph, *, min_area_m2: float = DEFAULT_MIN_BLOCK_AREA_M2) -> int:
    """Number of blocks: bounded faces of the planar street graph.

    The edge geometries (straight lines between the nodes where an edge has
    none) are noded with :func:`shapely.union_all` and polygonized with
    :func:`shapely.polygonize`; faces of at least ``min_area_m2`` count. On a
    planar graph with ``min_area_m2=0`` this is Euler's m - n + c (self-loops
    enclosing an area included); a non-planar graph (a bridge over a street)
    is planarised at the crossing first.

    Parameters
    ----------
    G : networkx graph
    min_area_m2 : float, keyword-only
        Smallest face counted, in m² (default 500 m²: drops traffic islands
        and the slivers raster extraction leaves at corners).

    Returns
    -------
    int
        Count of faces; 0 for a graph without cycles.
    """
    return _block_count(_street_arrays(G), min_area_m2=min_area_m2)


def _edge_lines(a: _StreetArrays) -> np.ndarray:
    lines = []
    for k, raw in enumerate(a.geometry):
        geometry = _as_geometry(raw)
        if geometry is None:
            ends = a.xy[[a.u[k], a.v[k]]]
            if not np.all(np.isfinite(ends)):
                continue
            geometry = shapely.LineString(ends)
        lines.append(geometry)
    return np.array(lines, dtype=object)


def _block_count(a: _StreetArrays, *, min_area_m2: float) -> int:
    return int(np.count_nonzero(_face_areas_m2(a) >= min_area_m2))


def _face_areas_m2(a: _StreetArrays) -> np.ndarray:
    lines = _edge_lines(a)
    if lines.size == 0:
        return np.zeros(0)
    noded = shapely.get_parts(shapely.union_all(lines))
    return shapely.area(shapely.get_parts(shapely.polygonize(noded)))


def circuity(G: nx.Graph) -> float:
    """Total street length over the total straight distance between the ends of each street,
    as :func:`osmnx.stats.circuity_avg` on a projected graph.

    1.0 for straight streets; a loop's ends coincide, so loops add length and no distance (a
    layout of round loops has a high circuity). Real cities measure about 1.05 per tile.

    Parameters
    ----------
    G : networkx graph in a metric CRS

    Returns
    -------
    float
        >= 1 (up to the edge geometries' own length); NaN with a warning when no street has
        distinct ends.
    """
    return _circuity(_street_arrays(G))


def _circuity(a: _StreetArrays) -> float:
    straight = np.linalg.norm(a.xy[a.v] - a.xy[a.u], axis=1) if a.m else np.zeros(0)
    total = float(np.nansum(straight))
    if not total > 0:
        warn_undefined("circuity undefined: no street with distinct ends; returning NaN")
        return math.nan
    return float(np.nansum(a.length_m) / total)


def layout_extras(
    G: nx.Graph,
    *,
    min_block_area_m2: float = DEFAULT_MIN_BLOCK_AREA_M2,
    num_bins: int = 36,
) -> dict[str, float]:
    """Statistics beyond the paper's five, as a dict.

    Parameters
    ----------
    G : networkx graph
    min_block_area_m2 : float, keyword-only
        See :func:`block_count`.
    num_bins : int, keyword-only
        See :func:`orientation_entropy`.

    Returns
    -------
    dict
        ``dead_end_share``, ``degree_3_share``, ``degree_4plus_share`` (among
        vertices of degree 1 or >= 3, see :func:`dead_end_share`),
        ``orientation_entropy`` (nats), ``largest_component_length_share``,
        ``block_count``, ``city_block_count`` (blocks of at least :data:`CITY_BLOCK_AREA_M2`),
        ``circuity`` (:func:`circuity`), ``vertex_count``, ``edge_count`` (of the simple graph).
    """
    return _layout_extras(_street_arrays(G), min_block_area_m2=min_block_area_m2, num_bins=num_bins)


def _layout_extras(
    a: _StreetArrays, *, min_block_area_m2: float = DEFAULT_MIN_BLOCK_AREA_M2, num_bins: int = 36
) -> dict[str, float]:
    faces_m2 = _face_areas_m2(a)
    return {
        **_node_shares(a),
        "orientation_entropy": _orientation_entropy(
            a, num_bins=num_bins, min_length_m=0.0, weight_by_length=False
        ),
        "largest_component_length_share": _largest_component_length_share(a),
        "block_count": int(np.count_nonzero(faces_m2 >= min_block_area_m2)),
        "city_block_count": int(np.count_nonzero(faces_m2 >= max(min_block_area_m2, CITY_BLOCK_AREA_M2))),
        "circuity": _circuity(a),
        "vertex_count": a.n,
        "edge_count": a.m,
    }


# --------------------------------------------------------------------------- set comparison


def metric_table(records: pd.DataFrame | Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Metric dicts (one per layout) as a DataFrame; a DataFrame passes through as a copy."""
    if isinstance(records, pd.DataFrame):
        return records.copy()
    return pd.DataFrame(list(records))


def compare_sets(
    real: pd.DataFrame | Iterable[Mapping[str, Any]],
    synthesized: pd.DataFrame | Iterable[Mapping[str, Any]],
    *,
    metrics: Sequence[str] = PAPER_METRICS,
) -> pd.DataFrame:
    """Compare the distributions of metrics over a real and a synthesized set of layouts.

    Source: paper "Statistical Evaluation" (its figure compares the two
    distributions by eye; these numbers make the comparison testable).

    Parameters
    ----------
    real, synthesized : DataFrame or iterable of dicts
        One row (dict) per layout, e.g. from :func:`layout_metrics`.
    metrics : sequence of str, keyword-only
        Columns to compare (default: :data:`PAPER_METRICS`). A metric missing
        from one set gives a row of NaN.

    Returns
    -------
    pandas.DataFrame
        Indexed by metric, columns ``real_mean``, ``real_std``,
        ``synthesized_mean``, ``synthesized_std`` (sample standard deviation,
        ddof=1), ``wasserstein`` (Wasserstein-1 distance, metric units),
        ``wasserstein_normalised`` (divided by the real standard deviation;
        NaN when that is 0 or undefined), ``ks_statistic`` (two-sample
        Kolmogorov-Smirnov D), ``ks_pvalue``, ``real_n``, ``synthesized_n``
        (layouts with a finite value; NaN values are left out).
    """
    real_table, synth_table = metric_table(real), metric_table(synthesized)
    rows = {}
    for name in metrics:
        x = _finite_column(real_table, name)
        y = _finite_column(synth_table, name)
        row = {
            "real_mean": x.mean() if x.size else math.nan,
            "real_std": x.std(ddof=1) if x.size > 1 else math.nan,
            "synthesized_mean": y.mean() if y.size else math.nan,
            "synthesized_std": y.std(ddof=1) if y.size > 1 else math.nan,
            "wasserstein": math.nan,
            "wasserstein_normalised": math.nan,
            "ks_statistic": math.nan,
            "ks_pvalue": math.nan,
            "real_n": int(x.size),
            "synthesized_n": int(y.size),
        }
        if x.size and y.size:
            row["wasserstein"] = float(stats.wasserstein_distance(x, y))
            if math.isfinite(row["real_std"]) and row["real_std"] > 0:
                row["wasserstein_normalised"] = row["wasserstein"] / row["real_std"]
            ks = stats.ks_2samp(x, y)
            row["ks_statistic"], row["ks_pvalue"] = float(ks.statistic), float(ks.pvalue)
        else:
            warn_undefined(f"compare_sets: no finite values of {name!r} in one of the sets")
        rows[name] = row
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "metric"
    return table


def _finite_column(table: pd.DataFrame, name: str) -> np.ndarray:
    if name not in table.columns:
        return np.empty(0)
    values = pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=np.float64)
    return values[np.isfinite(values)]
