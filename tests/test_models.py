"""Shipped models: found by name, loadable with weights_only, with test tiles beside them."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from streetlib.errors import StreetlibError
from streetlib.models import (
    DEFAULT_MODEL,
    MAX_BYTES,
    available,
    load_test_tiles,
    model_path,
    resolve_checkpoint,
    write_test_tiles,
)


def test_the_default_model_ships_small_and_loads_with_weights_only():
    assert DEFAULT_MODEL in available()
    path = model_path(DEFAULT_MODEL)
    assert path.stat().st_size <= MAX_BYTES
    payload = torch.load(path, weights_only=True)
    assert payload["kind"] == "cgan" and set(payload["models"]) == {"encoder", "generator"}
    assert payload["extra"]["recipe_sha256"] and payload["extra"]["profile_sha256"]
    assert len(payload["extra"]["exported_on"].split()) == 2  # "Linux x86_64", not a kernel string
    assert (path.parent / "MODEL_CARD.md").is_file()


def test_names_and_paths_resolve(tmp_path):
    assert resolve_checkpoint(None) == model_path(DEFAULT_MODEL)
    assert resolve_checkpoint("world") == model_path("world")
    ours = tmp_path / "mine.pt"
    assert resolve_checkpoint(ours) == ours and resolve_checkpoint(str(ours)) == ours
    with pytest.raises(StreetlibError, match="no shipped model named 'nowhere'"):
        resolve_checkpoint("nowhere")


def test_shipped_test_tiles_come_back_georeferenced():
    tiles = load_test_tiles(DEFAULT_MODEL)
    assert len(tiles) == 16 and len({t.id.split("/")[0] for t in tiles}) == 3
    for tile in tiles:
        assert tile.streets.dtype == np.uint8 and tile.landuse.shape == tile.streets.shape
        assert tile.crs.startswith("EPSG:") and abs(tile.transform.a) == 5.0


def test_test_tiles_are_bundled_from_a_dataset(sample_dataset, tmp_path):
    out = write_test_tiles(sample_dataset, tmp_path / "sample_test_tiles.npz", n=5)
    with np.load(out) as data:
        n, size = data["streets"].shape[0], data["streets"].shape[1]
        assert 1 <= n <= 5 and "ODbL" in str(data["licence"])
        origins = data["transforms"][:, [2, 5]]
        areas = data["areas"]
    # the tiles of one area do not overlap each other (the sample's tiles overlap by three quarters)
    extent = size * 5.0
    for i in range(n):
        for j in range(i + 1, n):
            if areas[i] == areas[j]:
                assert np.abs(origins[i] - origins[j]).max() >= extent
    with pytest.raises(StreetlibError, match="has no nothing tiles with 5 % street pixels"):
        write_test_tiles(sample_dataset, tmp_path / "x.npz", split="nothing")


def test_the_shipped_model_draws_the_street_share_it_is_asked_for():
    from streetlib.synthesize import load_synthesizer

    synth = load_synthesizer()
    tiles = load_test_tiles(DEFAULT_MODEL)[:4]
    drawn = {share: np.mean([(synth.sample(t, n=1, seed=0, street_share=share) > 127).mean() for t in tiles])
             for share in (0.08, 0.25)}
    # it draws within 0.015 of the share asked on the validation tiles (benchmarks/RESULTS.md); the margins here
    # are several times that
    assert drawn[0.08] < 0.14 and drawn[0.25] > 0.18
