"""``streetlib design``: region conditions, seamless stitching, repaired graphs that open in GIS."""

from __future__ import annotations

import contextlib
import dataclasses

import geopandas as gpd
import networkx as nx
import numpy as np
import pytest
import torch
from rasterio.transform import from_origin
from torch import nn

from streetlib.design import (
    RegionConditions,
    _hash_uniform,
    design_region,
    load_conditions,
    region_conditions,
    save_conditions,
    synthesize_region,
)
from streetlib.errors import StreetlibError
from streetlib.extract import extract_graph


class _CopyStreets(nn.Module):
    """A stand-in generator: draws the streets it is given (population band = 255 on streets)."""

    def forward(self, x):
        return torch.where(x[:, 1:2] > 0.5, 1.0, -1.0)

    def dropout_layers(self):
        return {}

    @contextlib.contextmanager
    def sampling(self, rate, where="all", generator=None):
        yield self


@dataclasses.dataclass
class _Profile:
    tile_size_px: int

    @dataclasses.dataclass
    class generator:  # noqa: N801 (mirrors Profile.generator)
        down_blocks: int = 0


class _CopySynth:
    """Fully convolutional and deterministic, like the real synthesizer at dropout 0."""

    def __init__(self, tile_size_px: int):
        self.profile = _Profile(tile_size_px)
        self.encoder = nn.Identity()
        self.generator = _CopyStreets()
        self.device = torch.device("cpu")

    def dropout_rate(self, dropout):
        return 0.0 if dropout is None else dropout

    def encode(self, bands):
        streets = torch.from_numpy(np.asarray(bands["population"], dtype=np.float32) / 255.0)
        return torch.stack([torch.zeros_like(streets), streets, torch.zeros_like(streets)])


@pytest.fixture(scope="module")
def real_region(sample_dataset):
    """A 128 x 128 px region of real Helsinki streets, carried in the population band."""
    from streetlib.dataset import load_manifest, read_tile

    manifest = load_manifest(sample_dataset)
    tile = read_tile(sample_dataset, manifest["tiles"][0]["id"], manifest)
    return RegionConditions(
        landuse=tile.landuse, population=tile.streets.astype(np.float32), elevation=tile.elevation,
        transform=tile.transform, crs=tile.crs, streets=tile.streets,
    )


def _dead_ends_near(G: nx.Graph, transform, lines_px: list[int], axis: str, within_px: float) -> int:
    count = 0
    for node, degree in G.degree():
        if degree != 1:
            continue
        col, row = ~transform * (G.nodes[node]["x"], G.nodes[node]["y"])
        position = col if axis == "col" else row
        count += any(abs(position - line) <= within_px for line in lines_px)
    return count


def test_a_2x2_tile_region_stitches_without_border_artefacts(real_region):
    synth = _CopySynth(tile_size_px=64)
    stitched = synthesize_region(synth, real_region, n=1, overlap_px=0, progress=False)[0]
    single = synthesize_region(synth, real_region, n=1, window_px=128, progress=False)[0]
    np.testing.assert_array_equal(stitched, single)
    np.testing.assert_array_equal(stitched > 127, real_region.streets > 127)
    G_stitched = extract_graph(stitched, transform=real_region.transform)
    G_single = extract_graph(single, transform=real_region.transform)
    for axis in ("row", "col"):
        assert _dead_ends_near(G_stitched, real_region.transform, [64], axis, 3) <= _dead_ends_near(
            G_single, real_region.transform, [64], axis, 3
        )


def test_region_dropout_masks_depend_on_region_position_only():
    shape = (1, 4, 16, 16)
    a = _hash_uniform(7, 2, shape, (0, 0))
    b = _hash_uniform(7, 2, shape, (8, 4))  # a window 8 rows down, 4 columns right
    torch.testing.assert_close(a[..., 8:, 4:], b[..., :8, :12])
    assert not torch.equal(a, _hash_uniform(8, 2, shape, (0, 0)))  # another seed
    assert not torch.equal(a, _hash_uniform(7, 3, shape, (0, 0)))  # another layer
    assert 0.45 < float((a >= 0.5).double().mean()) < 0.55


def test_region_conditions_from_a_recipe_and_bbox_round_trip(tmp_path, tiny_osm_xml):
    from streetlib.config import load_recipe

    (tmp_path / "r.yaml").write_text("name: t\nareas: [{name: a, osm: tiny.osm}]\n")
    with pytest.warns(UserWarning, match="no DEM"):
        conditions = region_conditions(load_recipe(tmp_path / "r.yaml"), (24.941, 60.1655, 24.959, 60.1745))
    rows, cols = conditions.shape
    assert conditions.crs == "EPSG:32635" and 180 <= rows <= 201 and 180 <= cols <= 201
    assert conditions.streets.any() and (conditions.landuse == 4).any()  # the plus and the park
    assert "elevation:missing" in conditions.flags
    save_conditions(tmp_path / "cond", conditions)
    loaded = load_conditions(tmp_path / "cond")
    np.testing.assert_array_equal(loaded.landuse, conditions.landuse)
    assert loaded.transform == conditions.transform and loaded.crs == conditions.crs
    with pytest.raises(StreetlibError, match="bbox must be"):
        region_conditions(load_recipe(tmp_path / "r.yaml"), (25, 60, 24, 61))
    (tmp_path / "cond" / "population.tif").unlink()
    with pytest.raises(StreetlibError, match="no population.tif"):
        load_conditions(tmp_path / "cond")


def test_design_outputs_open_in_geopandas_in_the_region_crs(tmp_path, real_region):
    table = design_region(_CopySynth(64), real_region, tmp_path / "out", n=1, progress=False)
    assert list(table.index) == ["real", "design_00"]
    assert table.loc["design_00", "largest_component_length_share"] >= 0.95
    for suffix in (".gpkg", ".shp", ".geojson"):
        edges = gpd.read_file(tmp_path / "out" / f"design_00{suffix}", **({"layer": "edges"} if suffix == ".gpkg" else {}))
        assert edges.crs.to_string() == real_region.crs
        assert {"length", "road_class"} <= set(edges.columns)
        assert edges.total_bounds[0] >= real_region.transform.c - 1
    nodes = gpd.read_file(tmp_path / "out" / "design_00.gpkg", layer="nodes")
    assert "degree" in nodes.columns and nodes.crs.to_string() == real_region.crs
    assert (tmp_path / "out" / "design_00.png").is_file() and (tmp_path / "out" / "metrics.csv").is_file()
