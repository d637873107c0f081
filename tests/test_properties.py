"""Bad input, systematically (hypothesis): the extraction, the metrics and recipes either give a
correct result or one :class:`StreetlibError`, never a traceback from deep inside a library."""

from __future__ import annotations

import math
import warnings

import networkx as nx
import numpy as np
import pytest
import shapely
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from streetlib.errors import MetricWarning, StreetlibError
from streetlib.extract import extract_graph
from streetlib.metrics import PAPER_METRICS, layout_extras, layout_metrics
from streetlib.recipe import load_recipe

RESOLUTION_M = 5.0
FEW = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _patterned(kind: str, rows: int, cols: int) -> np.ndarray:
    yy, xx = np.mgrid[:rows, :cols]
    return {
        "zeros": np.zeros((rows, cols), np.uint8),
        "ones": np.full((rows, cols), 255, np.uint8),
        "pixel": np.pad(np.full((1, 1), 255, np.uint8), ((rows // 2, rows - rows // 2 - 1), (cols // 2, cols - cols // 2 - 1))),
        "checkerboard": (((yy + xx) % 2) * 255).astype(np.uint8),
        "stripes": ((yy % 4 < 2) * 255).astype(np.uint8),
    }[kind]


rasters = st.one_of(
    arrays(np.uint8, st.tuples(st.integers(1, 48), st.integers(1, 48)), elements=st.sampled_from([0, 255])),
    arrays(np.uint8, st.tuples(st.integers(1, 48), st.integers(1, 48))),  # any grey levels
    st.builds(_patterned, st.sampled_from(["zeros", "ones", "pixel", "checkerboard", "stripes"]),
              st.integers(1, 64), st.integers(1, 64)),
)


@FEW
@given(image=rasters, method=st.sampled_from(["streetlib", "paper"]))
def test_extraction_of_any_raster_is_a_graph_inside_it_or_one_clear_error(image, method):
    try:
        G = extract_graph(image, method=method, resolution_m=RESOLUTION_M)
    except StreetlibError as error:
        assert "\n" not in str(error)
        return
    rows, cols = image.shape
    for _, data in G.nodes(data=True):
        assert -1e-6 <= data["x"] <= cols * RESOLUTION_M + 1e-6
        assert -rows * RESOLUTION_M - 1e-6 <= data["y"] <= 1e-6
    for *_, data in G.edges(data=True):
        assert math.isfinite(data["length"]) and data["length"] >= 0


def _graph(edges: list[tuple[int, int]], multi: bool) -> nx.Graph:
    G = nx.MultiGraph() if multi else nx.Graph()
    for u, v in edges:
        for node in (u, v):
            G.add_node(node, x=float(node % 5) * 50.0, y=float(node // 5) * 50.0)
        line = shapely.LineString([(G.nodes[u]["x"], G.nodes[u]["y"]), (G.nodes[v]["x"], G.nodes[v]["y"] + (u == v))])
        G.add_edge(u, v, length=float(line.length), geometry=line)
    return G


graphs = st.builds(
    _graph,
    st.lists(st.tuples(st.integers(0, 24), st.integers(0, 24)), max_size=30),  # self loops and repeats included
    st.booleans(),  # a MultiGraph keeps parallel edges
)


@FEW
@given(G=graphs)
def test_metrics_of_any_graph_are_numbers_or_nan_never_an_exception(G):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MetricWarning)
        row = layout_metrics(G, area_km2=0.25)
        row.update(layout_extras(G))
    assert set(PAPER_METRICS) <= set(row)
    for name, value in row.items():
        assert isinstance(value, float | int), name
        assert math.isnan(value) or math.isfinite(value), name
        assert math.isnan(value) or value >= 0, name


VALID = {
    "name": "t",
    "crs": "utm",
    "tile_size_px": 64,
    "resolution_m": 5.0,
    "street_width_px": 3,
    "areas": [{"name": "a", "osm": "pkg:pyrosm/data/test.osm.pbf"}],
}
KEYS = ["name", "crs", "tile_size_px", "resolution_m", "street_width_px", "stride_px", "min_street_fraction",
        "areas", "split", "highway_types", "nonsense"]
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-5, 5000), st.floats(allow_nan=True), st.text(max_size=8),
                   st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(KEYS), value=VALUES)
def test_a_mutated_recipe_loads_or_fails_in_one_line_naming_the_key(tmp_path, key, value):
    path = tmp_path / "mutated.yaml"
    path.write_text(yaml.safe_dump({**VALID, key: value}))
    try:
        load_recipe(path)
    except StreetlibError as error:
        message = str(error)
        assert "\n" not in message
        assert key in message, message
    # anything else (a TypeError or KeyError from inside) fails the test


@pytest.mark.parametrize("text", ["", "- a\n- b\n", "areas: 3\nname: t\n", "name: [\n", "\x00\x01"])
def test_recipes_that_are_not_mappings_or_not_yaml_are_one_line(tmp_path, text):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(StreetlibError) as caught:
        load_recipe(path)
    assert "\n" not in str(caught.value)
