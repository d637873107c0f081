"""``streetlib design``: region conditions, seamless stitching, repaired graphs that open in GIS."""

from __future__ import annotations

import contextlib
import dataclasses
from pathlib import Path

import geopandas as gpd
import networkx as nx
import numpy as np
import pytest
import torch
import torch.nn.functional as F
from torch import nn

from streetlib.design import (
    RegionConditions,
    design_region,
    load_conditions,
    region_conditions,
    save_conditions,
    synthesize_region,
)
from streetlib.errors import StreetlibError
from streetlib.extract import extract_graph
from streetlib.nn import define_autoencoder, define_generator
from streetlib.profile import load_profile
from streetlib.synthesize import Synthesizer


class _CopyEncoder(nn.PixelUnshuffle):
    """A stand-in encoder: lossless and local, (B, 3, H, W) -> (B, 192, H/8, W/8)."""

    def __init__(self):
        super().__init__(8)

    def radius_px(self):
        return 0


class _CopyStreets(nn.Module):
    """A stand-in generator: draws the streets it is given (population band = 255 on streets)."""

    def condition_maps(self, f):
        return None

    def trunk(self, f, h=None):
        return f

    def head(self, x, h=None):
        return torch.where(F.pixel_shuffle(x, 8)[:, 1:2] > 0.5, 1.0, -1.0)

    def head_radius_px(self):
        return 0

    def dropout_layers(self):
        return {}

    @contextlib.contextmanager
    def sampling(self, rate, where="all", generator=None):
        yield self


@dataclasses.dataclass
class _Profile:
    tile_size_px: int


class _CopySynth:
    """Fully convolutional and deterministic, like the real synthesizer at dropout 0."""

    def __init__(self, tile_size_px: int):
        self.profile = _Profile(tile_size_px)
        self.encoder = _CopyEncoder()
        self.generator = _CopyStreets()
        self.device = torch.device("cpu")

    step_px = 8  # F_s's scale, no down blocks

    def dropout_rate(self, dropout):
        return 0.0 if dropout is None else dropout

    def encode(self, bands):
        streets = torch.from_numpy(np.asarray(bands["population"], dtype=np.float32) / 255.0)
        return torch.stack([torch.zeros_like(streets), streets, torch.zeros_like(streets)])


@pytest.fixture(scope="module")
def real_region(sample_dataset):
    """A 128 x 128 px region of real Helsinki streets, carried in the population band."""
    from streetlib.tileset import load_manifest, read_tile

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
    stitched = synthesize_region(synth, real_region, n=1, core_px=64, progress=False)[0]
    single = synthesize_region(synth, real_region, n=1, core_px=128, progress=False)[0]
    np.testing.assert_array_equal(stitched, single)
    np.testing.assert_array_equal(stitched > 127, real_region.streets > 127)
    G_stitched = extract_graph(stitched, transform=real_region.transform)
    G_single = extract_graph(single, transform=real_region.transform)
    for axis in ("row", "col"):
        assert _dead_ends_near(G_stitched, real_region.transform, [64], axis, 3) <= _dead_ends_near(
            G_single, real_region.transform, [64], axis, 3
        )


def _random_synth(tile_size_px: int = 64, norm: str = "instance", conditioning: str = "input",
                  latent_channels: int = 0) -> Synthesizer:
    """The sample profile's networks (G with six residual blocks), random weights.

    Conv weights ~ N(0, 1/fan-in): with the training init (N(0, 0.02)) and BatchNorm's
    initial running statistics every layer shrinks its input, G's output is ~1e-8
    everywhere, and a comparison of tilings would compare zeros.
    """
    profile = load_profile("configs/sample.yaml")
    options = dataclasses.replace(profile.generator, norm=norm, conditioning=conditioning, latent_channels=latent_channels)
    profile = profile.replace(tile_size_px=tile_size_px, generator=options)
    torch.manual_seed(0)
    encoder = define_autoencoder(profile.encoding.channels, profile.autoencoder, tile_size_px).encoder.eval()
    generator = define_generator(profile.autoencoder.feature_channels, profile.generator, tile_size_px).eval()
    for module in [*encoder.modules(), *generator.modules()]:
        if isinstance(module, nn.Conv2d):
            nn.init.kaiming_normal_(module.weight, nonlinearity="linear")
    return Synthesizer(encoder, generator, profile, torch.device("cpu"), Path("random"))


def _raw_region(synth: Synthesizer, region: RegionConditions, *, dropout: float, core_px: int, seed: int = 0) -> np.ndarray:
    """G's float output over a region computed in tiles of ``core_px`` (before rounding to uint8)."""
    from streetlib.design import encode_region
    from streetlib.nn.autoencoder import SCALE
    from streetlib.regions import generate_region

    rows, cols = region.shape
    out = generate_region(
        synth.encoder, synth.generator, encode_region(synth, region), tile_px=synth.profile.tile_size_px,
        step_px=synth.step_px, feature_scale=SCALE, rate=dropout, core_px=core_px, raw=True, seed=seed,
    )
    return out[:rows, :cols]


# float sums in another order (tile windows, float64 cell statistics) change G's output by ~1e-6;
# far below what a tiling bug does (different statistics or masks change it by ~1e-1)
TILING_ATOL = 1e-4


@pytest.mark.parametrize("norm, dropout, conditioning", [
    ("instance", 0.0, "input"), ("instance", 0.5, "input"), ("batch", 0.5, "input"),
    ("instance", 0.5, "spade"), ("batch", 0.0, "spade"),
])
def test_a_real_generator_tile_by_tile_equals_one_pass(real_region, norm, dropout, conditioning):
    # G's receptive field (~300 px) is far wider than these 32-64 px tiles, and with instance
    # norm it has 22 norm layers: only local statistics and positional masks make tiles agree
    synth = _random_synth(64, norm, conditioning)
    region = dataclasses.replace(real_region, **{b: getattr(real_region, b)[:, :112] for b in ("landuse", "population", "elevation")})
    one_pass = _raw_region(synth, region, dropout=dropout, core_px=128)
    assert one_pass.std() > 10 * TILING_ATOL  # the comparison below has something to see
    for core_px in (64, 32):
        tiled = _raw_region(synth, region, dropout=dropout, core_px=core_px)
        np.testing.assert_allclose(tiled, one_pass, rtol=0, atol=TILING_ATOL)
    rounded = synthesize_region(synth, region, n=1, dropout=dropout, core_px=32, progress=False)[0]
    assert rounded.shape == one_pass.shape and rounded.dtype == np.uint8


def test_a_latent_code_is_drawn_by_region_position_and_seed(real_region):
    synth = _random_synth(64, "instance", "spade", latent_channels=4)
    region = dataclasses.replace(real_region, **{b: getattr(real_region, b)[:, :112] for b in ("landuse", "population", "elevation")})
    one_pass = _raw_region(synth, region, dropout=0.0, core_px=128)
    np.testing.assert_allclose(_raw_region(synth, region, dropout=0.0, core_px=32), one_pass, rtol=0, atol=TILING_ATOL)
    other_seed = _raw_region(synth, region, dropout=0.0, core_px=128, seed=1)
    assert np.abs(other_seed - one_pass).max() > 100 * TILING_ATOL  # without dropout, the code alone varies it


def test_regions_smaller_than_a_tile_or_off_the_step_come_back_on_their_grid(real_region):
    synth = _random_synth(64)
    for rows, cols in [(10, 10), (40, 100), (70, 65)]:
        region = dataclasses.replace(real_region, **{b: getattr(real_region, b)[:rows, :cols] for b in ("landuse", "population", "elevation")})
        out = synthesize_region(synth, region, n=2, dropout=0.5, progress=False)
        assert out.shape == (2, rows, cols) and out.dtype == np.uint8


def test_a_tile_sized_region_is_the_plain_forward(real_region):
    # local statistics over a tile-sized region are the tile's instance-norm statistics
    synth = _random_synth(128)
    region = _raw_region(synth, real_region, dropout=0.0, core_px=64)
    plain = synth.generate(real_region, n=1, dropout=0.0)[0].numpy()
    assert plain.std() > 10 * TILING_ATOL
    np.testing.assert_allclose(region, plain, rtol=0, atol=TILING_ATOL)


def test_region_conditions_from_a_recipe_and_bbox_round_trip(tmp_path, tiny_osm_xml):
    from streetlib.recipe import load_recipe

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


def test_a_bbox_beyond_its_extract_says_so_and_the_land_outside_is_not_sea(helsinki_pbf):
    from streetlib.recipe import load_recipe

    recipe = load_recipe(Path(__file__).resolve().parents[1] / "data_recipes" / "sample.yaml")
    # the bundled Helsinki extract covers 24.935-24.953 E, 60.164-60.179 N; this bbox is about three times as large
    with pytest.warns(UserWarning, match=r"reaches beyond the data of area helsinki: its OSM extract covers "
                                         r"24\.9352,60\.1642,24\.9534,60\.1791, 31% of the bbox"):
        conditions = region_conditions(recipe, (24.925, 60.160, 24.963, 60.183), area="helsinki")
    on_water = np.mean(conditions.landuse[conditions.streets > 0] == 8)
    assert on_water < 0.02  # the coastline that ends at the extract's edge no longer floods the region
    assert np.mean(conditions.landuse == 8) < 0.2
    with pytest.raises(StreetlibError, match="lies outside the data of area helsinki.*choose a bbox inside it"):
        region_conditions(recipe, (25.10, 60.30, 25.12, 60.31), area="helsinki")


@pytest.mark.parametrize("bbox, message", [
    ("179.95,-16.80,-179.95,-16.75", r"crosses the antimeridian.*179\.95,-16\.8,180,-16\.75 and -180,-16\.8,-179\.95,-16\.75"),
    ("26.97,60.52,26.93,60.54", r"west < east"),  # a swapped order far from 180 degrees is not a crossing
    ("26.9,60.5,27.0", r"four numbers"),
])
def test_a_bbox_that_no_grid_can_hold_is_one_line_naming_what_to_do(bbox, message):
    from streetlib.recipe import load_recipe

    recipe = load_recipe(Path(__file__).resolve().parents[1] / "data_recipes" / "sample.yaml")
    with pytest.raises(StreetlibError, match=message):
        region_conditions(recipe, bbox)


@pytest.mark.parametrize("fault, message", [
    ("nan", r"population.tif: 3 pixels are NaN or infinite \(nodata\?\); fill them"),
    ("inf", r"elevation.tif: 1 pixels are NaN or infinite"),
    ("negative", r"negative persons/km²"),
    ("code", r"codes \[42\] are not land-use codes"),
    ("lonlat", r"geographic CRS \(EPSG:4326\).*reproject"),
])
def test_bad_condition_rasters_are_one_line(tmp_path, real_region, fault, message):
    from rasterio.transform import from_origin

    region = real_region
    if fault == "nan":
        population = region.population.copy()
        population[:3, 0] = np.nan
        region = dataclasses.replace(region, population=population)
    elif fault == "inf":
        elevation = region.elevation.copy()
        elevation[5, 5] = np.inf
        region = dataclasses.replace(region, elevation=elevation)
    elif fault == "negative":
        region = dataclasses.replace(region, population=region.population - 1e6)
    elif fault == "code":
        landuse = region.landuse.copy()
        landuse[0, 0] = 42
        region = dataclasses.replace(region, landuse=landuse)
    else:
        region = dataclasses.replace(region, crs="EPSG:4326", transform=from_origin(24.9, 60.2, 1e-4, 1e-4))
    save_conditions(tmp_path / "cond", region)
    with pytest.raises(StreetlibError, match=message) as caught:
        load_conditions(tmp_path / "cond")
    assert "\n" not in str(caught.value)


def test_a_region_too_large_for_memory_is_refused_up_front_with_what_it_needs(monkeypatch, tmp_path, real_region):
    import streetlib.design as design
    from streetlib.recipe import load_recipe

    monkeypatch.setattr(design, "available_memory_bytes", lambda: 2**30)  # 1 GiB free
    recipe = load_recipe(Path(__file__).resolve().parents[1] / "data_recipes" / "sample.yaml")
    # 0.4 x 0.2 degrees at 60 N: about 22 x 22 km, 4,400 x 4,450 px, some 5 GiB
    with pytest.raises(StreetlibError, match=r"a region of \d+ x \d+ px \(2\d\.\d x 2\d\.\d km\) needs about [4-6]\.\d GiB "
                                             r"to design and 1\.0 GiB is free"):
        region_conditions(recipe, (26.7, 60.4, 27.1, 60.6), area="kouvola")
    save_conditions(tmp_path / "cond", real_region)
    monkeypatch.setattr(design, "available_memory_bytes", lambda: 1000)
    with pytest.raises(StreetlibError, match=r"a region of 128 x 128 px .* needs about 0\.0 GiB"):
        load_conditions(tmp_path / "cond")


def test_the_street_share_is_checked_before_writing_and_the_command_says_what_it_asked(tmp_path, real_region, capsys):
    from streetlib.cli import main

    save_conditions(tmp_path / "cond", real_region)
    out = tmp_path / "designs"
    # the shipped model takes a share, but only one of the region's pixels (a percentage is refused)
    assert main(["design", "--conditions", str(tmp_path / "cond"), "--street-share", "12", "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "0..1" in error and "got 12" in error
    assert not out.exists()
    # told nothing, the command says where the amount comes from and what the region's real streets hold
    real = float((real_region.streets > 127).mean())
    assert main(["design", "--conditions", str(tmp_path / "cond"), "-n", "1", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "street amount from the conditions" in printed and f"its real streets cover {real:.3f}" in printed
    assert main(["design", "--conditions", str(tmp_path / "cond"), "-n", "1", "--street-share", "0.1",
                 "--out", str(tmp_path / "told"), "--quiet"]) == 0
    assert "street share 0.1 asked" in capsys.readouterr().out


def test_the_shipped_model_draws_a_region_the_share_it_is_asked_for(real_region):
    from streetlib.synthesize import load_synthesizer

    synth = load_synthesizer()
    drawn = {share: float((synthesize_region(synth, real_region, street_share=share, progress=False)[0] > 127).mean())
             for share in (0.08, 0.2)}
    # spread over the region by its conditions, the share asked is the region's (benchmarks/RESULTS.md, "A
    # region's share spread by its conditions"); the margins are several times what the model misses by
    assert abs(drawn[0.08] - 0.08) < 0.04 and abs(drawn[0.2] - 0.2) < 0.05 and drawn[0.2] > drawn[0.08] + 0.06
