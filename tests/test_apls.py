"""APLS and node matching: the scores the extraction benchmark reports."""

from __future__ import annotations

import networkx as nx
import pytest
import shapely
import shapely.affinity

from streetlib.fidelity import apls, apls_half, compare_graphs, node_scores
from streetlib.graph import graph_from_lines


def grid(n: int = 4, spacing: float = 100.0, shift: tuple[float, float] = (0.0, 0.0), drop: int | None = None) -> nx.Graph:
    lines = []
    for k in range(n):
        lines.append(shapely.LineString([(0, k * spacing), ((n - 1) * spacing, k * spacing)]))
        lines.append(shapely.LineString([(k * spacing, 0), (k * spacing, (n - 1) * spacing)]))
    lines = [shapely.affinity.translate(line, *shift) for line in lines]
    G = graph_from_lines(lines, crs="EPSG:32635")
    if drop is not None:
        G.remove_edge(*sorted(G.edges())[drop])
    return G


def test_a_graph_against_itself_scores_one():
    G = grid()
    assert apls(G, G) == pytest.approx(1.0, abs=1e-6)
    assert apls(G, G.copy(), spacing_m=20, buffer_m=3, max_sources=None) == pytest.approx(1.0, abs=1e-6)


def test_apls_is_the_harmonic_mean_of_both_halves_and_penalises_a_missing_street():
    full, cut = grid(), grid(drop=5)
    score = apls(full, cut)
    assert 0.5 < score < 0.99
    # routes of the full grid are missing or longer in the cut one, not the other way round
    missing, spurious = apls_half(full, cut), apls_half(cut, full)
    assert missing < spurious
    assert score == pytest.approx(2 * missing * spurious / (missing + spurious))


def test_apls_snapping_buffer():
    G = grid()
    assert apls(G, grid(shift=(4, 3)), buffer_m=10) == pytest.approx(1.0, abs=0.02)  # 5 m off: snapped
    assert apls(G, grid(shift=(30, 0)), buffer_m=10) < 0.5  # 30 m off: most points find nothing


def test_apls_of_empty_graphs():
    empty = nx.Graph(crs="EPSG:32635")
    assert apls(empty, empty) == 1.0
    assert apls(grid(), empty) == 0.0
    assert apls(empty, grid()) == 0.0


def test_node_scores_match_one_to_one_within_the_radius():
    G = grid()  # 4 corners (degree 2), 8 T junctions, 4 crossings
    s = node_scores(G, G, kind="intersection", radius_m=10)
    assert (s["precision"], s["recall"], s["f1"], s["n_true"]) == (1.0, 1.0, 1.0, 12)
    shifted = node_scores(G, grid(shift=(15, 0)), radius_m=10)
    assert shifted["matched"] == 0 and shifted["f1"] == 0.0
    assert node_scores(G, grid(shift=(15, 0)), radius_m=20)["f1"] == 1.0
    # two predictions near one true node: only one may match
    one = graph_from_lines([shapely.LineString([(0, 0), (20, 0)]), shapely.LineString([(10, -10), (10, 10)])])
    two = graph_from_lines(
        [shapely.LineString([(0, 0), (20, 0)]), shapely.LineString([(8, -10), (8, 10)]), shapely.LineString([(12, -10), (12, 10)])]
    )
    s = node_scores(one, two, radius_m=10)
    assert (s["matched"], s["n_pred"], s["recall"], s["precision"]) == (1, 2, 1.0, 0.5)


def test_dead_ends_at_the_border_can_be_left_out():
    G = graph_from_lines([shapely.LineString([(0, 50), (100, 50)]), shapely.LineString([(50, 50), (50, 80)])])
    inner = node_scores(G, G, kind="dead_end", exclude_within_m=10, bounds=(0, 0, 100, 100))
    assert inner["n_true"] == 1  # only the dead end at (50, 80)


def test_compare_graphs_reports_every_score():
    out = compare_graphs(grid(), grid(drop=2), bounds=(0, 0, 300, 300))
    for key in ("apls", "intersection_f1_10m", "intersection_f1_20m", "dead_end_f1", "length_error"):
        assert key in out
    assert out["length_error"] == pytest.approx(-100 / 2400)


def test_length_recall_and_precision():
    full, cut = grid(), grid(drop=2)
    out = compare_graphs(full, cut)
    assert out["length_precision"] == pytest.approx(1.0)
    assert out["length_recall"] == pytest.approx(2300 / 2400, abs=0.01)


def test_point_matching_is_one_to_one_and_maximal():
    import numpy as np

    from streetlib.fidelity import match_points, point_scores

    a = np.array([[0.0, 0.0], [12.0, 0.0]])
    b = np.array([[6.0, 0.0], [20.0, 0.0]])  # b[0] is near both; only the pairing (a0, b0), (a1, b1) matches two
    ia, ib = match_points(a, b, 10.0)
    assert sorted(zip(ia.tolist(), ib.tolist())) == [(0, 0), (1, 1)]
    assert point_scores(a, b[:1], 10.0)["matched"] == 1 and point_scores(a, b[:1], 10.0)["recall"] == 0.5


def test_raster_fidelity_without_a_truth_graph():
    import numpy as np
    from rasterio.transform import from_origin

    from streetlib.extract import extract_graph
    from streetlib.fidelity import raster_fidelity

    transform = from_origin(0.0, 640.0, 5.0, 5.0)
    image = np.zeros((128, 128), np.uint8)
    image[63:66, 10:118] = 255
    image[10:118, 63:66] = 255
    G = extract_graph(image, transform=transform)
    clean = raster_fidelity(image, G, transform=transform)
    assert clean["explained_share"] > 0.97 and clean["off_street_share"] < 0.01
    assert clean["spurs_per_km"] == 0 and clean["small_loops_per_km"] == 0
    assert clean["street_px"] == int((image > 127).sum())  # for pooling the share over rasters
    # a blob the graph does not draw lowers the explained share; a graph edge across background is off street
    blotted = image.copy()
    blotted[20:40, 20:40] = 255
    assert raster_fidelity(blotted, G, transform=transform)["explained_share"] < clean["explained_share"] - 0.2
    H = G.copy()
    H.add_node("a", x=100.0, y=600.0)
    H.add_node("b", x=100.0, y=400.0)
    H.add_edge("a", "b", length=200.0, geometry=shapely.LineString([(100.0, 600.0), (100.0, 400.0)]))
    assert raster_fidelity(image, H, transform=transform)["off_street_share"] > 0.15
