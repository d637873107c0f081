"""The layout statistics (streetlib.metrics): hand-computed answers, edge cases, networkx equivalence."""

from __future__ import annotations

import math
import warnings

import networkx as nx
import numpy as np
import pandas as pd
import pytest
import shapely
from scipy.spatial import Delaunay

from streetlib import metrics as M
from streetlib.metrics import MetricWarning

# ----------------------------------------------------------------------------- builders


def street_graph(coords: dict, edges: list[tuple], *, lengths: dict | None = None) -> nx.Graph:
    """Graph with straight geometries; length = Euclidean unless given."""
    G = nx.Graph(crs="EPSG:32633")
    for node, (x, y) in coords.items():
        G.add_node(node, x=float(x), y=float(y))
    for u, v in edges:
        line = shapely.LineString([coords[u], coords[v]])
        length = (lengths or {}).get((u, v), line.length)
        G.add_edge(u, v, length=float(length), geometry=line)
    return G


def line3() -> nx.Graph:
    return street_graph({i: (100.0 * i, 0.0) for i in range(4)}, [(0, 1), (1, 2), (2, 3)])


def plus(arm_m: float = 200.0) -> nx.Graph:
    coords = {"c": (0, 0), "e": (arm_m, 0), "n": (0, arm_m), "w": (-arm_m, 0), "s": (0, -arm_m)}
    return street_graph(coords, [("c", k) for k in "enws"])


def grid(cells: int = 2, spacing_m: float = 200.0, origin=(0.0, 0.0)) -> nx.Graph:
    coords = {(i, j): (origin[0] + i * spacing_m, origin[1] + j * spacing_m)
              for i in range(cells + 1) for j in range(cells + 1)}
    edges = [((i, j), (i + 1, j)) for i in range(cells) for j in range(cells + 1)]
    edges += [((i, j), (i, j + 1)) for i in range(cells + 1) for j in range(cells)]
    return street_graph(coords, edges)


def square(side_m: float, origin=(0.0, 0.0), tag: str = "") -> nx.Graph:
    x0, y0 = origin
    coords = {f"{tag}a": (x0, y0), f"{tag}b": (x0 + side_m, y0),
              f"{tag}c": (x0 + side_m, y0 + side_m), f"{tag}d": (x0, y0 + side_m)}
    names = list(coords)
    return street_graph(coords, [(names[k], names[(k + 1) % 4]) for k in range(4)])


def random_planar(seed: int, n: int = 60, size_m: float = 1500.0) -> nx.Graph:
    """Delaunay triangulation minus some edges; lengths 1-1.3x the chord (curvy streets)."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, size_m, size=(n, 2))
    tri = Delaunay(xy)
    pairs = {tuple(sorted((int(s[a]), int(s[b])))) for s in tri.simplices for a, b in ((0, 1), (1, 2), (0, 2))}
    G = nx.Graph(crs="EPSG:32633")
    for i, (x, y) in enumerate(xy):
        G.add_node(i, x=x, y=y)
    for u, v in sorted(pairs):
        if rng.random() < 0.3:  # thin the triangulation so components, dead ends and big faces occur
            continue
        line = shapely.LineString([xy[u], xy[v]])
        G.add_edge(u, v, length=line.length * rng.uniform(1.0, 1.3), geometry=line)
    return G


def networkx_metric_reach(G: nx.Graph, radius_m: float) -> np.ndarray:
    """Straightforward reference: networkx Dijkstra per vertex, then the formula of docs/statistics.md per edge."""
    out = []
    for s in G.nodes:
        d = nx.single_source_dijkstra_path_length(G, s, cutoff=radius_m, weight="length")
        total = 0.0
        for u, v, length in G.edges(d, data="length"):
            part = max(0.0, radius_m - d.get(u, math.inf)) + max(0.0, radius_m - d.get(v, math.inf))
            total += min(length, part)
        out.append(total)
    return np.array(out)


def networkx_convenience_all_pairs(G: nx.Graph, min_euclidean_m: float) -> float:
    ratios = []
    nodes = list(G.nodes)
    for a in range(len(nodes)):
        d = nx.single_source_dijkstra_path_length(G, nodes[a], weight="length")
        for b in range(a + 1, len(nodes)):
            pa, pb = G.nodes[nodes[a]], G.nodes[nodes[b]]
            d_e = math.hypot(pa["x"] - pb["x"], pa["y"] - pb["y"])
            if d_e > min_euclidean_m:
                ratios.append(d_e / d[nodes[b]] if nodes[b] in d else 0.0)
    return float(np.mean(ratios))


@pytest.fixture
def no_metric_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", MetricWarning)
        yield


# ----------------------------------------------------------------------------- hand-computed answers


def test_line_of_three_edges(no_metric_warning):
    G = line3()
    assert M.connectivity_index(G) == 1.0  # only the two ends (degree 1) count
    assert M.intersection_count(G) == 0
    assert M.total_street_length(G) == 300.0
    # the only pair farther than 250 m is the two ends, and the path is straight
    assert M.transportation_convenience(G) == pytest.approx(1.0)
    assert M.metric_reach(G) == 300.0
    # r = 150: an end reaches its edge and half the next; a middle vertex 100 + 100 + 50
    np.testing.assert_allclose(M.vertex_metric_reach(G, radius_m=150), [150, 250, 250, 150])
    assert M.metric_reach(G, radius_m=150) == pytest.approx(200.0)
    assert M.dead_end_share(G) == 1.0
    assert M.block_count(G) == 0


def test_plus(no_metric_warning):
    G = plus(200.0)
    assert M.connectivity_index(G) == pytest.approx(8 / 5)  # (4 + 1 + 1 + 1 + 1) / 5
    assert M.intersection_count(G) == 1
    assert M.total_street_length(G) == 800.0
    # eligible: 2 opposite end pairs (ratio 1) and 4 adjacent ones (d_E 282.8 m, d_D 400 m)
    expected = (2 * 1.0 + 4 * math.sqrt(2) * 200 / 400) / 6
    assert M.transportation_convenience(G) == pytest.approx(expected)
    assert M.metric_reach(G) == 800.0
    # r = 300: the centre reaches all 800 m; an end its arm and 100 m of each other arm
    assert M.metric_reach(G, radius_m=300) == pytest.approx((800 + 4 * 500) / 5)
    assert M.dead_end_share(G) == pytest.approx(0.8)
    assert M.orientation_entropy(G) == pytest.approx(math.log(4))  # N, E, S, W equally
    assert M.degree_distribution(G) == {1: 0.8, 4: 0.2}


def test_two_by_two_grid_metric_reach_cuts_edges(no_metric_warning):
    G = grid(2, 200.0)
    # r = 300 m reaches 100 m into the second edge on every path
    reach = dict(zip(G.nodes, M.vertex_metric_reach(G, radius_m=300)))
    assert reach[(0, 0)] == pytest.approx(800)  # 2 x 200 + 4 x 100
    assert reach[(1, 0)] == pytest.approx(1100)  # 3 x 200 + 5 x 100
    assert reach[(1, 1)] == pytest.approx(1600)  # 4 x 200 + 8 x 100
    assert M.metric_reach(G, radius_m=300) == pytest.approx((4 * 800 + 4 * 1100 + 1600) / 9)
    assert M.metric_reach(G) == pytest.approx((4 * 1600 + 4 * 2000 + 2400) / 9)  # r = 500 m
    assert M.connectivity_index(G) == pytest.approx((4 * 3 + 4) / 5)  # corners have degree 2
    assert M.intersection_count(G) == 5
    assert M.intersection_density(G) == pytest.approx(5 / 0.16)  # bounding box 400 m x 400 m
    assert M.intersection_density(G, area_km2=6.5536) == pytest.approx(5 / 6.5536)
    assert M.block_count(G) == 4
    assert M.block_count(G, min_area_m2=50_000) == 0  # each block is 40 000 m²


def test_partly_reached_edge_from_both_ends_is_counted_once():
    # triangle of 200 m edges, r = 350: the far edge is reached 150 m from each end;
    # the overlap counts once, so it contributes 200 m, not 300 m
    G = street_graph({0: (0, 0), 1: (200, 0), 2: (100, 173.2)}, [(0, 1), (1, 2), (2, 0)],
                     lengths={(0, 1): 200, (1, 2): 200, (2, 0): 200})
    np.testing.assert_allclose(M.vertex_metric_reach(G, radius_m=350), [600, 600, 600])
    np.testing.assert_allclose(M.vertex_metric_reach(G, radius_m=250), [500, 500, 500])  # 2 x 200 + 2 x 50


def test_two_disconnected_squares_lower_convenience(no_metric_warning):
    one = square(300.0)
    # within one square: 4 sides (ratio 1) and 2 diagonals (424 m / 600 m)
    single = (4 + 2 * math.sqrt(2) / 2) / 6
    assert M.transportation_convenience(one) == pytest.approx(single)
    two = nx.union(one, square(300.0, origin=(1000.0, 0.0), tag="2"))
    # 28 eligible pairs, all used; the 16 pairs between the squares count 0
    assert M.transportation_convenience(two) == pytest.approx(12 * single / 28)
    assert M.largest_component_length_share(two) == pytest.approx(0.5)
    bridged = two.copy()
    bridged.add_edge("b", "2a", length=700.0, geometry=shapely.LineString([(300, 0), (1000, 0)]))
    assert M.transportation_convenience(bridged) > M.transportation_convenience(two)
    assert M.largest_component_length_share(bridged) == 1.0


# ----------------------------------------------------------------------------- equivalence with networkx


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_metric_reach_matches_networkx_on_random_planar_graphs(seed):
    G = random_planar(seed)
    for radius in (150.0, 500.0):
        np.testing.assert_allclose(M.vertex_metric_reach(G, radius_m=radius),
                                   networkx_metric_reach(G, radius), rtol=1e-9, atol=1e-9)


def test_metric_reach_matches_networkx_with_many_dead_ends():
    # dead ends get no Dijkstra of their own (they reuse their neighbour's):
    # a comb with teeth shorter and longer than r, a star, an isolated edge, a self-loop
    G = street_graph({i: (100.0 * i, 0.0) for i in range(6)}, [(i, i + 1) for i in range(5)])
    for i, tooth_m in enumerate([30.0, 120.0, 260.0, 700.0, 5.0, 0.0]):
        G.add_node(f"t{i}", x=100.0 * i, y=tooth_m)
        G.add_edge(i, f"t{i}", length=tooth_m)
    G.add_edge(5, "t5b", length=80.0)  # a second dead end on the same vertex
    G.nodes["t5b"].update(x=500.0, y=-80.0)
    G = nx.union(G, plus(90.0), rename=("", "p"))
    G.add_node("iso_a", x=0.0, y=900.0)
    G.add_node("iso_b", x=50.0, y=900.0)
    G.add_edge("iso_a", "iso_b", length=50.0)
    G.add_edge(2, 2, length=60.0)
    for radius in (25.0, 150.0, 250.0, 500.0, 2000.0):
        np.testing.assert_allclose(M.vertex_metric_reach(G, radius_m=radius),
                                   networkx_metric_reach(G, radius), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 3])
def test_convenience_matches_networkx_when_all_pairs_are_used(seed):
    G = random_planar(seed, n=30)
    ours = M.transportation_convenience(G, n_pairs=10_000)  # more than the 435 pairs: all used
    assert ours == pytest.approx(networkx_convenience_all_pairs(G, 250.0), rel=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_block_count_is_euler_faces_on_planar_graphs(seed):
    G = random_planar(seed)
    faces = G.number_of_edges() - G.number_of_nodes() + nx.number_connected_components(G)
    assert M.block_count(G, min_area_m2=0) == faces


def test_orientation_entropy_matches_osmnx():
    import osmnx as ox

    rng = np.random.default_rng(4)
    angles = rng.integers(0, 36, size=40) * 10 + rng.uniform(-3, 3, size=40)  # away from bin edges
    lengths = rng.uniform(50, 300, size=40)
    G = nx.Graph(crs="EPSG:32633")
    ref = nx.MultiGraph(crs="EPSG:4326")  # osmnx insists on an unprojected graph
    for k, (angle, length) in enumerate(zip(angles, lengths)):
        end = (length * math.sin(math.radians(angle)), length * math.cos(math.radians(angle)))
        G.add_node(f"o{k}", x=0.0, y=0.0)
        G.add_node(f"e{k}", x=end[0], y=end[1])
        G.add_edge(f"o{k}", f"e{k}", length=length)
        ref.add_edge(f"o{k}", f"e{k}", length=length, bearing=angle % 360)
    assert M.orientation_entropy(G) == pytest.approx(ox.bearing.orientation_entropy(ref))
    assert M.orientation_entropy(G, weight_by_length=True) == pytest.approx(
        ox.bearing.orientation_entropy(ref, weight="length"))


def test_axis_aligned_share_tells_a_turned_grid_from_one_along_the_axes():
    def grid(angle_deg):
        turn = np.array([[math.cos(math.radians(angle_deg)), -math.sin(math.radians(angle_deg))],
                         [math.sin(math.radians(angle_deg)), math.cos(math.radians(angle_deg))]])
        points = {(i, j): turn @ (100.0 * np.array([i, j])) for i in range(5) for j in range(5)}
        edges = [((i, j), (i + 1, j)) for i in range(4) for j in range(5)] + [((i, j), (i, j + 1)) for i in range(5) for j in range(4)]
        return street_graph(points, edges)

    along, turned = grid(0.0), grid(30.0)
    assert M.orientation_entropy(along) == pytest.approx(M.orientation_entropy(turned))  # entropy cannot tell
    assert M.axis_aligned_share(along) == pytest.approx(1.0)
    assert M.axis_aligned_share(turned) == 0.0
    assert M.axis_aligned_share(grid(4.0)) == pytest.approx(1.0)  # within the 5° window
    assert M.axis_aligned_share(grid(4.0), tolerance_deg=3.0) == 0.0


def test_circuity_matches_osmnx_and_counts_a_loop_as_length_without_distance():
    import osmnx as ox

    G = random_planar(2, n=30)
    for u, v, data in G.edges(data=True):
        data["length"] *= 1.0 + 0.1 * ((u + v) % 3)  # curved streets: longer than their chords
    ref = nx.MultiGraph(G)
    ref.graph["crs"] = "EPSG:32633"
    assert M.circuity(G) == pytest.approx(ox.stats.circuity_avg(ref), rel=1e-12)
    assert M.circuity(G) > 1.0
    square = street_graph({0: (0, 0), 1: (100, 0)}, [(0, 1)])
    assert M.circuity(square) == pytest.approx(1.0)
    square.add_edge(1, 1, length=300.0)  # a round loop on the street's end
    assert M.circuity(square) == pytest.approx(4.0)


def test_city_blocks_leave_out_small_loops():
    # a 100 m x 100 m block (1 ha) beside a 40 m x 40 m one (0.16 ha)
    coords = {0: (0, 0), 1: (100, 0), 2: (100, 100), 3: (0, 100), 4: (140, 0), 5: (140, 40), 6: (100, 40)}
    G = street_graph(coords, [(0, 1), (1, 2), (2, 3), (3, 0), (1, 4), (4, 5), (5, 6), (6, 1)])
    extras = M.layout_extras(G)
    assert extras["block_count"] == 2 and extras["city_block_count"] == 1


# ----------------------------------------------------------------------------- behaviours users rely on


def test_layout_metrics_has_the_paper_five_and_is_seeded():
    G = random_planar(5, n=150, size_m=2560)
    first = M.layout_metrics(G, seed=7)
    assert set(M.PAPER_METRICS) <= set(first)
    assert first == M.layout_metrics(G, seed=7)
    assert first["transportation_convenience"] != M.layout_metrics(G, seed=8)["transportation_convenience"]
    assert first["metric_reach_m"] == pytest.approx(M.metric_reach(G))
    full = M.layout_metrics(G, seed=7, extras=True)
    assert set(M.EXTRA_METRICS) <= set(full)
    assert full["dead_end_share"] + full["degree_3_share"] + full["degree_4plus_share"] == pytest.approx(1.0)


def test_pair_sampling_by_rejection_and_by_enumeration_agree(monkeypatch):
    G = random_planar(6, n=80)
    sampled = M.transportation_convenience(G, n_pairs=50, seed=1)  # rejection sampling
    assert sampled == M.transportation_convenience(G, n_pairs=50, seed=1)
    monkeypatch.setattr(M, "_SAMPLING_ROUNDS", 0)  # force enumeration of all pairs
    enumerated = M.transportation_convenience(G, n_pairs=50, seed=1)
    everything = M.transportation_convenience(G, n_pairs=10_000)
    assert abs(sampled - everything) < 0.1 and abs(enumerated - everything) < 0.1


def test_rare_eligible_pairs_in_a_huge_graph_are_used_with_a_warning(monkeypatch):
    G = random_planar(6, n=80)
    monkeypatch.setattr(M, "_ENUMERATE_MAX_PAIRS", 10)  # pretend enumerating is unaffordable
    with pytest.warns(MetricWarning, match="eligible vertex pairs found by sampling"):
        value = M.transportation_convenience(G, min_euclidean_m=1700.0)  # 11 of 3160 pairs
    assert 0 <= value <= 1


def test_inputs_are_not_mutated():
    G = nx.MultiDiGraph(plus(), crs="EPSG:32633")
    before = nx.to_dict_of_dicts(G)
    attrs = dict(G.graph)
    M.layout_metrics(G, extras=True)
    M.to_simple_graph(G)
    assert nx.to_dict_of_dicts(G) == before and G.graph == attrs


def test_multidigraph_keeps_shorter_parallel_edge(no_metric_warning):
    # osmnx style: both directions, plus a longer parallel street between 0 and 1
    G = nx.MultiDiGraph(crs="EPSG:32633")
    for i in range(4):
        G.add_node(i, x=100.0 * i, y=0.0)
    for i in range(3):
        G.add_edge(i, i + 1, length=100.0)
        G.add_edge(i + 1, i, length=100.0)
    G.add_edge(0, 1, length=180.0)
    assert M.total_street_length(G) == 300.0
    assert M.connectivity_index(G) == 1.0
    assert M.layout_metrics(G, area_km2=1.0) == M.layout_metrics(line3(), area_km2=1.0)
    simple = M.to_simple_graph(G)
    assert isinstance(simple, nx.Graph) and not simple.is_directed() and simple[0][1]["length"] == 100.0


def test_self_loop_counts_length_and_degree(no_metric_warning):
    G = line3()
    G.add_edge(3, 3, length=100.0)  # a loop street at the end
    assert M.total_street_length(G) == 400.0
    assert dict(G.degree)[3] == 3 and M.connectivity_index(G) == pytest.approx((1 + 3) / 2)
    # from vertex 3 a 100 m loop is reached both ways at r = 40: 80 m
    assert M.vertex_metric_reach(G, radius_m=40)[3] == pytest.approx(40 + 80)
    assert M.metric_reach(G) == pytest.approx(400.0)
    assert M.block_count(G, min_area_m2=0) == 0  # a degenerate loop encloses nothing


def test_missing_length_from_geometry_then_coordinates(no_metric_warning):
    G = line3()
    del G.edges[0, 1]["length"]
    G.edges[0, 1]["geometry"] = shapely.LineString([(0, 0), (50, 50), (100, 0)])  # curved: 141.4 m
    del G.edges[1, 2]["length"], G.edges[1, 2]["geometry"]  # straight from coordinates: 100 m
    G.edges[2, 3]["length"] = "100.0"  # GraphML strings are parsed
    assert M.total_street_length(G) == pytest.approx(100 * math.sqrt(2) + 200)


def test_zero_length_edge_is_an_edge(no_metric_warning):
    G = street_graph({0: (0, 0), 1: (0, 0), 2: (300, 0)}, [(0, 1), (1, 2)], lengths={(0, 1): 0.0})
    assert M.transportation_convenience(G) == pytest.approx(1.0)
    np.testing.assert_allclose(M.vertex_metric_reach(G), [300, 300, 300])


def test_unknown_length_is_nan_with_warning():
    G = line3()
    G.add_node(9)  # no coordinates
    G.add_edge(3, 9)  # no length, no geometry
    with pytest.warns(MetricWarning):
        assert math.isnan(M.total_street_length(G))
    with pytest.warns(MetricWarning):
        assert math.isnan(M.metric_reach(G))
    with pytest.warns(MetricWarning):
        assert math.isnan(M.transportation_convenience(G))


def test_empty_graph_never_raises():
    G = nx.Graph()
    with pytest.warns(MetricWarning):
        result = M.layout_metrics(G, extras=True)
    assert result["intersection_count"] == 0 and result["total_street_length_m"] == 0.0
    assert result["block_count"] == 0 and result["vertex_count"] == 0
    for key in ("connectivity_index", "transportation_convenience", "metric_reach_m",
                "dead_end_share", "orientation_entropy", "largest_component_length_share"):
        assert math.isnan(result[key]), key
    assert M.degree_distribution(G) == {}
    assert M.vertex_metric_reach(G).shape == (0,)


def test_one_node():
    G = nx.Graph()
    G.add_node(0, x=0.0, y=0.0)
    with pytest.warns(MetricWarning):
        result = M.layout_metrics(G, area_km2=1.0)
    assert result["connectivity_index"] == 0.0  # one vertex of degree 0 (documented)
    assert result["metric_reach_m"] == 0.0 and result["total_street_length_m"] == 0.0
    assert result["intersection_density_per_km2"] == 0.0
    assert math.isnan(result["transportation_convenience"])


def test_no_pair_farther_than_250_m():
    G = plus(100.0)  # ends at most 200 m apart
    with pytest.warns(MetricWarning, match="250"):
        assert math.isnan(M.transportation_convenience(G))
    with warnings.catch_warnings():
        warnings.simplefilter("error", MetricWarning)
        assert M.transportation_convenience(G, min_euclidean_m=150) > 0


def test_ring_has_no_connectivity_index():
    with pytest.warns(MetricWarning):
        assert math.isnan(M.connectivity_index(square(300.0)))


def test_disconnected_graph_metric_reach_stays_in_component():
    two = nx.union(grid(1, 100.0), grid(1, 100.0, origin=(5000.0, 0.0)), rename=("a", "b"))
    assert M.metric_reach(two) == pytest.approx(400.0)
    assert M.block_count(two) == 2  # two 100 m x 100 m blocks
    assert M.block_count(two, min_area_m2=20_000) == 0


# ----------------------------------------------------------------------------- set comparison and figure


def test_compare_sets():
    rng = np.random.default_rng(0)
    real = [{"connectivity_index": x, "metric_reach_m": 10 * x} for x in rng.normal(3.0, 0.5, 400)]
    same = pd.DataFrame(real)
    shifted = same + 0.5  # one real standard deviation
    table = M.compare_sets(real, same, metrics=["connectivity_index", "metric_reach_m"])
    assert list(table.index) == ["connectivity_index", "metric_reach_m"]
    assert (table["wasserstein"] == 0).all() and (table["ks_statistic"] == 0).all()
    moved = M.compare_sets(real, shifted, metrics=["connectivity_index"])
    row = moved.loc["connectivity_index"]
    assert row["synthesized_mean"] - row["real_mean"] == pytest.approx(0.5)
    assert row["wasserstein_normalised"] == pytest.approx(0.5 / row["real_std"])
    assert 0.3 < row["ks_statistic"] < 0.5 and row["real_n"] == row["synthesized_n"] == 400


def test_compare_sets_defaults_to_paper_metrics_and_skips_nan():
    graphs = [random_planar(s, n=40, size_m=1000) for s in range(3)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MetricWarning)
        rows = [M.layout_metrics(G) for G in graphs] + [M.layout_metrics(nx.Graph())]
        table = M.compare_sets(rows, rows[:2])
    assert list(table.index) == list(M.PAPER_METRICS)
    assert table.loc["metric_reach_m", "real_n"] == 3  # the empty graph's NaN is left out
    with pytest.warns(MetricWarning):
        missing = M.compare_sets(rows, rows, metrics=["no_such_metric"])
    assert math.isnan(missing.loc["no_such_metric", "wasserstein"])


def test_metric_distribution_figure(tmp_path):
    import matplotlib.colors as mcolors

    from streetlib.plot import REAL_COLOUR, SYNTHESIZED_COLOUR, plot_metric_distributions, save_figure

    rng = np.random.default_rng(1)
    real = pd.DataFrame({m: rng.normal(1, 0.2, 50) for m in M.PAPER_METRICS})
    synth = pd.DataFrame({m: rng.normal(1.2, 0.2, 60) for m in M.PAPER_METRICS})
    fig = plot_metric_distributions(real, synth)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 5
    assert axes[2].get_xlabel().endswith("(m)")
    colours = {mcolors.to_hex(p.get_facecolor()[:3]) for p in axes[0].patches}
    assert colours == {mcolors.to_hex(REAL_COLOUR), mcolors.to_hex(SYNTHESIZED_COLOUR)}
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["real (n=50)", "synthesized (n=60)"]
    written = save_figure(fig, tmp_path / "stats.png")
    assert all(p.stat().st_size > 0 for p in written)


# ----------------------------------------------------------------------------- CLI


def test_stats_cli(tmp_path, capsys):
    from streetlib.cli import main

    path = tmp_path / "grid.graphml"
    G = nx.MultiDiGraph(grid(2, 200.0))
    for _, _, data in G.edges(data=True):
        data["geometry"] = data["geometry"].wkt  # as GraphML stores it
    nx.write_graphml(nx.relabel_nodes(G, str), path)
    out = tmp_path / "stats.csv"
    assert main(["stats", str(path), "--csv", str(out), "--area-km2", "6.5536"]) == 0
    printed = capsys.readouterr().out
    assert "metric_reach_m" in printed and "connectivity_index" in printed
    table = pd.read_csv(out, index_col="file")
    assert table.loc[str(path), "total_street_length_m"] == pytest.approx(2400.0)
    assert table.loc[str(path), "block_count"] == 4
    assert main(["stats", str(tmp_path / "missing.graphml")]) == 2
    assert "missing.graphml" in capsys.readouterr().err
