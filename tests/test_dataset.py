"""The dataset on disk: manifest, GeoTIFFs, atomic build, spatial split, torch Dataset."""

from __future__ import annotations

import json

import numpy as np
import pytest
import rasterio
import torch

from streetlib import legend
from streetlib.dataset import build_dataset, spatial_split
from streetlib.errors import StreetlibError
from streetlib.recipe import load_recipe
from streetlib.tileset import MANIFEST, TileDataset, augment_array, load_manifest, read_tile, rotate_context


def test_sample_manifest_describes_every_tile(sample_dataset):
    manifest = load_manifest(sample_dataset)
    assert manifest["tile_size_px"] == 128 and manifest["resolution_m"] == 5.0
    assert manifest["summary"]["tiles"] == len(manifest["tiles"]) > 50
    assert {s["kind"] for s in manifest["sources"]} == {"osm"}
    assert all(len(s["sha256"]) == 64 for s in manifest["sources"])
    assert all(a["flags"] == {"population": "proxy:residential_floor_area", "elevation": "missing"}
               for a in manifest["areas"])
    for record in manifest["tiles"][:5]:
        assert record["split"] in {"train", "test", "buffer"}
        assert record["crs"] == "EPSG:32635"
        assert "elevation:missing" in record["flags"]


def test_manifest_round_trip_matches_the_geotiffs(sample_dataset):
    manifest = load_manifest(sample_dataset)
    record = manifest["tiles"][3]
    tile = read_tile(sample_dataset, record["id"], manifest)
    assert tuple(tile.transform)[:6] == tuple(record["transform"])
    assert tile.crs == record["crs"]
    assert tile.streets.dtype == np.uint8 and set(np.unique(tile.streets)) <= {0, 255}
    assert tile.landuse.dtype == np.uint8 and tile.landuse.max() <= 9
    assert tile.population.dtype == np.float32 and tile.elevation.dtype == np.float32
    assert tile.streets.shape == tile.landuse.shape == tile.population.shape == (128, 128)
    assert (tile.streets > 0).mean() == pytest.approx(record["street_fraction"], abs=1e-6)
    with rasterio.open(sample_dataset / record["files"]["landuse"]) as src:
        assert src.bounds == tuple(record["bounds"])


def test_split_is_deterministic_and_spatially_blocked(sample_dataset):
    manifest = load_manifest(sample_dataset)
    tiles = manifest["tiles"]
    bounds, areas = [t["bounds"] for t in tiles], [t["area"] for t in tiles]
    again = spatial_split(bounds, areas, test_fraction=0.3, block_size_m=640, method="strips", seed=0)
    assert again == [t["split"] for t in tiles]
    train = [t for t in tiles if t["split"] == "train"]
    test = [t for t in tiles if t["split"] == "test"]
    assert train and test
    for a in train:
        for b in test:
            if a["area"] == b["area"]:
                ax0, ay0, ax1, ay1 = a["bounds"]
                bx0, by0, bx1, by1 = b["bounds"]
                assert ax1 <= bx0 or bx1 <= ax0 or ay1 <= by0 or by1 <= ay0, (a["id"], b["id"])


@pytest.mark.parametrize("method", ["blocks", "strips"])
def test_split_methods_on_a_grid_of_overlapping_tiles(method):
    bounds = [(x, y, x + 100.0, y + 100.0) for y in range(0, 1000, 50) for x in range(0, 1000, 50)]
    areas = ["a"] * len(bounds)
    splits = spatial_split(bounds, areas, test_fraction=0.3, block_size_m=300.0, method=method, seed=1)
    assert splits == spatial_split(bounds, areas, test_fraction=0.3, block_size_m=300.0, method=method, seed=1)
    assert 0.2 < splits.count("test") / len(splits) < 0.45
    assert splits.count("train") > 0
    boxes = np.asarray(bounds)
    test = boxes[[s == "test" for s in splits]]
    for box in boxes[[s == "train" for s in splits]]:
        overlap = (box[0] < test[:, 2]) & (test[:, 0] < box[2]) & (box[1] < test[:, 3]) & (test[:, 1] < box[3])
        assert not overlap.any()
    other_seed = spatial_split(bounds, areas, test_fraction=0.3, block_size_m=300.0, method=method, seed=2)
    assert method == "strips" or other_seed != splits


def test_area_split_holds_out_whole_areas():
    bounds = [(x, 0.0, x + 100.0, 100.0) for x in range(0, 1000, 50)] * 3
    areas = ["a"] * 20 + ["b"] * 20 + ["c"] * 20
    splits = spatial_split(bounds, areas, block_size_m=300.0, method="areas", test_areas=["b"])
    assert splits == ["train"] * 20 + ["test"] * 20 + ["train"] * 20  # other areas' tiles overlap, no buffer
    with_val = spatial_split(bounds, areas, block_size_m=300.0, method="areas", test_areas=["b"], validation_areas=["c"])
    assert with_val == ["train"] * 20 + ["test"] * 20 + ["val"] * 20


def test_interrupted_build_leaves_no_manifest(tmp_path, monkeypatch, tiny_osm_xml):
    import streetlib.dataset as dataset

    recipe_path = tmp_path / "r.yaml"
    recipe_path.write_text("name: tiny\ntile_size_px: 64\nareas: [{name: a, osm: tiny.osm}]\n")
    recipe = load_recipe(recipe_path)
    out = tmp_path / "out"
    build_dataset(recipe, out, progress=False)
    assert (out / MANIFEST).is_file()

    calls = {"n": 0}
    real = dataset.build_tile

    def dies_on_second_tile(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(dataset, "build_tile", dies_on_second_tile)
    with pytest.raises(KeyboardInterrupt):
        build_dataset(recipe, out, progress=False)
    assert not (out / MANIFEST).exists()
    assert not list(out.rglob("*.tmp"))
    with pytest.raises(StreetlibError, match="not a complete streetlib dataset"):
        load_manifest(out)


def test_tiny_recipe_rasterizes_the_plus_and_the_park(tmp_path, tiny_osm_xml):
    recipe_path = tmp_path / "r.yaml"
    recipe_path.write_text("name: tiny\ntile_size_px: 64\nareas: [{name: a, osm: tiny.osm}]\n")
    manifest = build_dataset(load_recipe(recipe_path), tmp_path / "out", progress=False)
    assert manifest["summary"]["tiles"] >= 1
    tiles = [read_tile(tmp_path / "out", t["id"]) for t in manifest["tiles"]]
    streets = np.stack([t.streets for t in tiles]) > 0
    landuse = np.stack([t.landuse for t in tiles])
    assert streets.any()
    # the park (no street crosses it) is parkland, with no street pixel on it
    assert (landuse == legend.PARKLAND).sum() > 100 and not (streets & (landuse == legend.PARKLAND)).any()
    # a plus of one E-W and one N-S street; the footway 220 m north of the E-W one is no paper street
    northings, eastings = [], []
    for tile, tile_streets in zip(tiles, streets, strict=True):
        half = tile_streets.shape[0] // 2  # a row or column that is mostly street: a stroke along it
        t = tile.transform
        northings += [t.f + (r + 0.5) * t.e for r in np.flatnonzero(tile_streets.sum(axis=1) > half)]
        eastings += [t.c + (c + 0.5) * t.a for c in np.flatnonzero(tile_streets.sum(axis=0) > half)]
    for coordinates in (northings, eastings):
        # one stroke each way (it drifts 30 m across 1.1 km of UTM grid), wherever the tiles cut it
        assert coordinates and np.ptp(coordinates) < 100.0


def test_torch_dataset_items_and_augmentation(sample_dataset):
    train = TileDataset(sample_dataset, "train")
    item = train[0]
    assert item["streets"].dtype == torch.uint8 and item["streets"].shape == (128, 128)
    assert item["population"].dtype == torch.float32 and isinstance(item["tile_id"], str)
    augmented = TileDataset(sample_dataset, "train", augment=True)
    torch.manual_seed(0)
    first = augmented[0]
    # every band gets the same transform: streets and land use stay registered
    for k in range(4):
        for flip in (False, True):
            streets = augment_array(item["streets"].numpy(), k=k, flip=flip)
            landuse = augment_array(item["landuse"].numpy(), k=k, flip=flip)
            if np.array_equal(streets, first["streets"].numpy()):
                assert np.array_equal(landuse, first["landuse"].numpy())
                break
        else:
            continue
        break
    else:
        pytest.fail("augmented item is not a flip/rotation of the original")
    with pytest.raises(StreetlibError, match="no tiles in split"):
        TileDataset(sample_dataset, "nonexistent")


def test_rotation_by_any_angle_keeps_the_bands_registered(sample_dataset):
    train = TileDataset(sample_dataset, "train")
    turned = missing = 0
    for index in range(len(train)):
        canvas, valid = train.context(index)
        tile = train[index]
        for k in range(4):  # right angles are the 90-degree augmentation, whatever the neighbours
            right = rotate_context(canvas, valid, size=128, angle_deg=90.0 * k, flip=True)
            for band in ("streets", "landuse", "population", "elevation"):
                assert np.allclose(right[band], augment_array(tile[band].numpy(), k=k, flip=True), rtol=1e-5, atol=1e-3)
        oblique = rotate_context(canvas, valid, size=128, angle_deg=45.0, flip=False)
        if oblique is None:
            missing += 1
            assert not valid.all()  # only a tile without all its neighbours lacks the corners
            continue
        turned += 1
        assert set(np.unique(oblique["streets"])) <= {0, 255}
        assert set(np.unique(oblique["landuse"])) <= set(np.unique(canvas["landuse"]))
        before = (tile["streets"].numpy() > 127).mean()
        if before > 0.03:  # streets stay about as wide: a 3 px stroke is not thinned or smeared
            assert (oblique["streets"] > 127).mean() == pytest.approx(before, rel=0.35)
    assert turned and missing  # the sample has interior tiles and tiles at its edges


def test_a_street_turned_by_45_degrees_runs_diagonally():
    canvas = np.zeros((192, 192), np.uint8)
    canvas[94:97, :] = 255  # a 3 px street across the centre, west to east
    turned = rotate_context({"streets": canvas}, np.ones((192, 192), bool), size=128, angle_deg=45.0, flip=False)
    rows, cols = np.nonzero(turned["streets"])
    assert np.abs(rows + cols - 127).max() <= 2  # counter-clockwise: south-west to north-east
    assert len(rows) > 128 * np.sqrt(2) * 2


def test_corrupt_manifest_is_one_clear_error(tmp_path):
    (tmp_path / MANIFEST).write_text("{not json")
    with pytest.raises(StreetlibError, match="not valid JSON"):
        load_manifest(tmp_path)
    (tmp_path / MANIFEST).write_text(json.dumps({"format": "other"}))
    with pytest.raises(StreetlibError, match="unknown dataset format"):
        load_manifest(tmp_path)


def test_tiles_that_show_open_land_are_kept_below_the_street_threshold(tmp_path, tiny_osm_xml):
    # the park (about 280 x 330 m) fills a good part of some 64 px (320 m) tiles
    base = "name: tiny\ntile_size_px: 64\nmin_street_fraction: 0.5\nareas: [{name: a, osm: tiny.osm}]\n"
    (tmp_path / "strict.yaml").write_text(base)
    with pytest.raises(StreetlibError, match="produced no tiles"):
        build_dataset(load_recipe(tmp_path / "strict.yaml"), tmp_path / "strict", progress=False)
    (tmp_path / "open.yaml").write_text(base + "open_land_share: 0.3\n")
    manifest = build_dataset(load_recipe(tmp_path / "open.yaml"), tmp_path / "open", progress=False)
    assert manifest["tiles"]
    for record in manifest["tiles"]:
        landuse = read_tile(tmp_path / "open", record["id"], manifest).landuse
        assert (landuse == legend.PARKLAND).mean() >= 0.3 and record["street_fraction"] < 0.5
