"""Connectivity repair: dead ends join the street they point at; pieces are bridged, not over water."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import shapely
from rasterio.transform import from_origin
from shapely.geometry import LineString

from streetlib import legend
from streetlib.metrics import largest_component_length_share
from streetlib.repair import repair_connectivity, water_geometry


def graph(lines: list[list[tuple[float, float]]]) -> nx.Graph:
    """A street graph from polylines; shared end points become shared vertices."""
    G = nx.Graph(crs="EPSG:32635")
    ids: dict[tuple[float, float], int] = {}
    for coords in lines:
        ends = []
        for xy in (coords[0], coords[-1]):
            if xy not in ids:
                ids[xy] = len(ids)
                G.add_node(ids[xy], x=xy[0], y=xy[1])
            ends.append(ids[xy])
        line = LineString(coords)
        G.add_edge(*ends, geometry=line, length=line.length)
    return G


def test_a_dead_end_pointing_at_a_street_is_joined_to_it():
    # a vertical street x = 0 and a street from the east that stops 20 m short of it
    G = graph([[(0, -100), (0, 100)], [(200, 10), (20, 10)]])
    H = repair_connectivity(G, dead_end_join_m=40, target_share=0.0)
    assert nx.is_connected(H)
    joins = [d for _, _, d in H.edges(data=True) if d.get("repair") == "dead_end"]
    assert len(joins) == 1 and joins[0]["length"] == pytest.approx(20.0)
    assert any(H.nodes[n]["x"] == pytest.approx(0) and H.nodes[n]["y"] == pytest.approx(10) for n in H.nodes)
    # the old tip stays as a degree-2 vertex between the street and its extension
    assert sorted(d for _, d in H.degree()) == [1, 1, 1, 2, 3]
    assert sum(d["length"] for _, _, d in H.edges(data=True)) == pytest.approx(200 + 180 + 20)
    assert G.number_of_edges() == 2  # input untouched


@pytest.mark.parametrize("ahead", [[(0, 0), (0, -100)], [(0, -100), (0, 0)]])
def test_a_dead_end_pointing_along_a_street_joins_its_near_end(ahead):
    # the ray runs along the street ahead (their intersection is a line, not a point)
    G = graph([[(0, 50), (0, 20)], ahead, [(0, -100), (100, -100)]])
    H = repair_connectivity(G, dead_end_join_m=40, target_share=0.0)
    joins = [d for _, _, d in H.edges(data=True) if d.get("repair") == "dead_end"]
    assert len(joins) == 1 and joins[0]["length"] == pytest.approx(20.0)


def test_a_zero_length_street_does_not_stop_the_repair():
    # a dead end pointing at a street of two distinct vertices on one point (ray and street meet in nothing)
    G = graph([[(0, 50), (0, 20)], [(-50, -10), (50, -10)]])
    G.add_node("a", x=0.0, y=0.0)
    G.add_node("b", x=0.0, y=0.0)
    G.add_edge("a", "b", geometry=LineString([(0, 0), (0, 0)]), length=0.0)
    H = repair_connectivity(G, dead_end_join_m=40, target_share=0.0)
    joins = [d for _, _, d in H.edges(data=True) if d.get("repair") == "dead_end"]
    assert len(joins) == 1 and joins[0]["length"] == pytest.approx(30.0)


def test_a_dead_end_pointing_away_or_too_far_is_left_alone():
    G = graph([[(0, -100), (0, 100)], [(20, 10), (20, 200)]])  # parallel: both ends point along x = 0
    assert repair_connectivity(G, dead_end_join_m=40, target_share=0.0).number_of_edges() == 2
    G = graph([[(0, -100), (0, 100)], [(200, 10), (60, 10)]])  # 60 m short
    assert repair_connectivity(G, dead_end_join_m=40, target_share=0.0).number_of_edges() == 2


def test_two_components_are_bridged_without_crossing_water():
    # west and east grids 100 m apart; a lake covers the gap except in the north
    west = [[(0, 0), (0, 300)], [(0, 300), (100, 300)], [(100, 300), (100, 0)], [(100, 0), (0, 0)]]
    east = [[(200, 0), (200, 300)], [(200, 300), (300, 300)], [(300, 300), (300, 0)], [(300, 0), (200, 0)]]
    G = graph(west + east)
    lake = shapely.box(110, -50, 190, 250)
    assert largest_component_length_share(G) == pytest.approx(0.5)
    H = repair_connectivity(G, water=lake, target_share=0.95)
    assert nx.is_connected(H)
    bridges = [d for _, _, d in H.edges(data=True) if d.get("repair") == "bridge"]
    assert len(bridges) == 1 and not bridges[0]["over_water"]
    assert not bridges[0]["geometry"].intersects(lake)
    assert bridges[0]["length"] == pytest.approx(100.0)


def test_a_bridge_over_water_only_where_no_dry_link_exists():
    G = graph([[(0, 0), (0, 300)], [(200, 0), (200, 300)]])
    river = shapely.box(50, -1000, 150, 1000)
    H = repair_connectivity(G, water=river, target_share=0.95)
    (bridge,) = [d for _, _, d in H.edges(data=True) if d.get("repair") == "bridge"]
    assert bridge["over_water"] and bridge["length"] == pytest.approx(200.0)
    H = repair_connectivity(G, water=river, target_share=0.95, allow_water_bridges=False)
    assert nx.number_connected_components(H) == 2


def test_water_geometry_from_a_land_use_raster():
    landuse = np.zeros((10, 10), dtype=np.uint8)
    landuse[2:5, 3:8] = legend.WATER
    water = water_geometry(landuse, from_origin(1000, 2000, 5, 5))
    assert water.area == pytest.approx(3 * 5 * 25)
    assert water.bounds == (1015.0, 1975.0, 1040.0, 1990.0)
    assert water_geometry(np.zeros((4, 4), np.uint8), from_origin(0, 0, 5, 5)).is_empty
