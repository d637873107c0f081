"""Street graph building, conversions and files."""

from __future__ import annotations

import warnings

import networkx as nx
import numpy as np
import pytest
import shapely

from streetlib.errors import StreetlibError
from streetlib.graph import add_street, graph_from_lines, load_graph, save_graph, to_geodataframes, to_osmnx

CRS = "EPSG:32635"


def plus_graph() -> nx.Graph:
    return graph_from_lines(
        [shapely.LineString([(0, 50), (100, 50)]), shapely.LineString([(50, 0), (50, 100)])], crs=CRS
    )


def street_graph() -> nx.Graph:
    """A small graph with junctions, dead ends, a loop, a bend and a parallel street."""
    lines = [
        shapely.LineString([(0, 0), (100, 0)]),
        shapely.LineString([(100, 0), (100, 100), (0, 100), (0, 0)]),
        shapely.LineString([(100, 0), (160, 30), (200, 0)]),
        shapely.LineString([(100, 0), (150, -20), (200, 0)]),  # a second street between the same ends
        shapely.LineString([(200, 0), (260, 0)]),
        shapely.Point(400, 400).buffer(30).exterior,
    ]
    return graph_from_lines(lines, crs=CRS)


def degree_counts(G):
    return sorted(d for _, d in G.degree())


def test_graph_from_lines_nodes_crossings_and_merges_chains():
    G = plus_graph()
    assert degree_counts(G) == [1, 1, 1, 1, 4]  # crossing lines are noded
    assert G.graph["crs"] == CRS
    chain = graph_from_lines([shapely.LineString([(0, 0), (10, 0)]), shapely.LineString([(10, 0), (20, 5)])])
    assert chain.number_of_edges() == 1 and chain.number_of_nodes() == 2  # degree-2 points are merged
    assert sum(d["length"] for *_, d in chain.edges(data=True)) == pytest.approx(10 + np.hypot(10, 5))


def test_graph_from_lines_clips_and_keeps_loops_and_parallel_streets():
    clipped = graph_from_lines([shapely.LineString([(-50, 50), (150, 50)])], clip_box=(0, 0, 100, 100))
    assert clipped.number_of_edges() == 1
    assert sum(d["length"] for *_, d in clipped.edges(data=True)) == pytest.approx(100)
    G = street_graph()
    assert sum(1 for u, v in G.edges() if u == v) == 2  # the square loop and the ring
    total = sum(d["length"] for *_, d in G.edges(data=True))
    expected = 100 + 300 + np.hypot(60, 30) + 50 + 2 * np.hypot(50, 20) + 60 + shapely.Point(0, 0).buffer(30).exterior.length
    assert total == pytest.approx(expected, rel=1e-6)


def test_add_street_splits_a_second_street_between_two_nodes():
    G = nx.Graph()
    G.add_node(0, x=0.0, y=0.0)
    G.add_node(1, x=10.0, y=0.0)
    add_street(G, 0, 1, shapely.LineString([(0, 0), (10, 0)]))
    add_street(G, 1, 0, shapely.LineString([(10, 0), (5, 5), (0, 0)]))
    assert G.number_of_nodes() == 3 and G.number_of_edges() == 3
    assert sum(d["length"] for *_, d in G.edges(data=True)) == pytest.approx(10 + 2 * np.hypot(5, 5))
    for u, v, d in G.edges(data=True):  # geometry runs from the smaller node id
        start = shapely.Point(d["geometry"].coords[0])
        assert start.distance(shapely.Point(G.nodes[min(u, v)]["x"], G.nodes[min(u, v)]["y"])) < 1e-9


def test_add_street_cuts_a_second_loop_at_one_node_in_three():
    # a figure eight: cut in two, the second ring would be two edges between the same two nodes
    G = nx.Graph()
    G.add_node(0, x=0.0, y=0.0)
    left = shapely.LineString([(0, 0), (-10, 10), (-20, 0), (-10, -10), (0, 0)])
    right = shapely.LineString([(0, 0), (10, 10), (20, 0), (10, -10), (0, 0)])
    add_street(G, 0, 0, left)
    add_street(G, 0, 0, right)
    assert G.number_of_nodes() == 3 and G.number_of_edges() == 4
    assert sum(d["length"] for *_, d in G.edges(data=True)) == pytest.approx(left.length + right.length)
    assert sorted(d for _, d in G.degree()) == [2, 2, 4]


def test_to_geodataframes():
    nodes, edges = to_geodataframes(street_graph())
    assert nodes.crs == CRS and edges.crs == CRS
    assert {"x", "y", "geometry"} <= set(nodes.columns)
    assert {"u", "v", "length", "geometry"} <= set(edges.columns)
    assert (edges["u"] <= edges["v"]).all()


@pytest.mark.parametrize("suffix", [".gpkg", ".shp", ".geojson", ".graphml"])
def test_save_and_load_round_trip(tmp_path, suffix):
    G = street_graph()
    written = save_graph(G, tmp_path / f"streets{suffix}")
    assert written[0] == tmp_path / f"streets{suffix}"
    if suffix in (".shp", ".geojson"):
        assert (tmp_path / f"streets_nodes{suffix}").is_file()
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name or p.name.startswith(".")]
    H = load_graph(tmp_path / f"streets{suffix}")
    assert sorted(H.nodes) == sorted(G.nodes)
    assert {tuple(sorted(e)) for e in H.edges()} == {tuple(sorted(e)) for e in G.edges()}
    assert "32635" in str(H.graph["crs"])
    for n, d in G.nodes(data=True):
        assert (H.nodes[n]["x"], H.nodes[n]["y"]) == pytest.approx((d["x"], d["y"]))
        assert isinstance(H.nodes[n]["x"], float)
    for u, v, d in G.edges(data=True):
        h = H.edges[u, v]
        assert isinstance(h["length"], float) and h["length"] == pytest.approx(d["length"])
        assert isinstance(h["geometry"], shapely.LineString)
        assert shapely.equals_exact(h["geometry"], d["geometry"], tolerance=1e-6)


def test_graphml_keeps_types_and_wkt(tmp_path):
    G = plus_graph()
    nx.set_edge_attributes(G, 3, "lanes")
    save_graph(G, tmp_path / "g.graphml")
    text = (tmp_path / "g.graphml").read_text()
    assert "LINESTRING" in text
    H = load_graph(tmp_path / "g.graphml")
    assert all(isinstance(n, int) for n in H.nodes)
    assert all(isinstance(d["lanes"], int) for *_, d in H.edges(data=True))


def test_graph_without_crs_round_trips(tmp_path):
    G = plus_graph()
    G.graph["crs"] = None
    save_graph(G, tmp_path / "g.gpkg")
    save_graph(G, tmp_path / "g.graphml")
    assert load_graph(tmp_path / "g.graphml").graph["crs"] is None
    assert load_graph(tmp_path / "g.gpkg").number_of_edges() == 4


def test_file_errors(tmp_path):
    with pytest.raises(StreetlibError, match="extension"):
        save_graph(plus_graph(), tmp_path / "g.csv")
    with pytest.raises(StreetlibError, match="not found"):
        load_graph(tmp_path / "missing.gpkg")
    (tmp_path / "bad.graphml").write_text("not xml")
    with pytest.raises(StreetlibError):
        load_graph(tmp_path / "bad.graphml")


def test_to_osmnx_runs_osmnx():
    import matplotlib.pyplot as plt
    import osmnx as ox

    G = street_graph()
    D = to_osmnx(G)
    assert isinstance(D, nx.MultiDiGraph)
    assert D.number_of_edges() == 2 * sum(1 for u, v in G.edges() if u != v) + sum(1 for u, v in G.edges() if u == v)
    for u, _, d in D.edges(data=True):
        assert shapely.Point(d["geometry"].coords[0]).distance(shapely.Point(D.nodes[u]["x"], D.nodes[u]["y"])) < 1e-9
        assert "osmid" not in d
    assert {n: d["street_count"] for n, d in D.nodes(data=True)} == dict(G.degree())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        stats = ox.stats.basic_stats(D)
        fig, _ = ox.plot_graph(D, show=False, close=False)
    plt.close(fig)
    assert stats["n"] == G.number_of_nodes()
    assert stats["intersection_count"] == sum(d > 1 for _, d in G.degree())  # osmnx: 2+ streets
    assert stats["street_length_total"] == pytest.approx(sum(d["length"] for *_, d in G.edges(data=True)))
    assert G.number_of_edges() == street_graph().number_of_edges()  # G untouched


def test_to_osmnx_without_crs():
    import osmnx as ox

    G = plus_graph()
    G.graph["crs"] = None
    D = to_osmnx(G)
    assert D.graph["crs"]
    assert ox.projection.is_projected(D.graph["crs"])


@pytest.mark.parametrize("suffix", [".gpkg", ".shp", ".geojson", ".graphml"])
def test_an_empty_layout_saves_and_loads_as_an_empty_graph(tmp_path, suffix):
    # a designed raster with no street is a valid (empty) result, not an error
    G = nx.Graph(crs="EPSG:32635")
    save_graph(G, tmp_path / f"empty{suffix}")
    loaded = load_graph(tmp_path / f"empty{suffix}")
    assert loaded.number_of_nodes() == 0 and loaded.graph["crs"] == "EPSG:32635"


def test_a_geojson_layer_is_named_after_its_file_not_its_temporary_name(tmp_path):
    import json

    G = nx.Graph()
    G.add_node(0, x=0.0, y=0.0)
    G.add_node(1, x=10.0, y=0.0)
    G.add_edge(0, 1, length=10.0, geometry=shapely.LineString([(0, 0), (10, 0)]))
    save_graph(G, tmp_path / "design_00.geojson")
    assert json.loads((tmp_path / "design_00.geojson").read_text())["name"] == "design_00"
    assert json.loads((tmp_path / "design_00_nodes.geojson").read_text())["name"] == "design_00_nodes"
