"""Tiny datasets and profiles for the synthesis tests (nn, train, synthesize, ddp).

Tiles are 32 px at 5 m/px with drawn street grids and made-up conditions:
denser grids where the (made-up) population is higher, no streets on water.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from rasterio.transform import from_origin

from streetlib.dataset import save_tiles
from streetlib.profile import (
    AutoencoderOptions,
    DiscriminatorOptions,
    GeneratorOptions,
    Loader,
    Optim,
    Phase,
    Profile,
)
from streetlib.tileset import TileArrays

TILE_PX = 32
CRS = "EPSG:32635"


def make_tile(i: int, size: int = TILE_PX, seed: int = 0) -> TileArrays:
    rng = np.random.default_rng([seed, i])
    spacing = int(rng.integers(6, 14))
    offset_x, offset_y = (int(v) for v in rng.integers(0, spacing, 2))
    streets = np.zeros((size, size), np.uint8)
    for x in range(offset_x, size, spacing):
        streets[:, max(0, x - 1) : x + 2] = 255
    for y in range(offset_y, size, spacing):
        streets[max(0, y - 1) : y + 2, :] = 255
    landuse = np.full((size, size), 1, np.uint8)  # residential
    landuse[: size // 3, : size // 2] = int(rng.choice([2, 4, 8]))
    streets[landuse == 8] = 0  # no streets on water
    population = np.full((size, size), 20000.0 / spacing, np.float32)
    population[landuse != 1] = 0.0
    yy, xx = np.mgrid[0:size, 0:size]
    elevation = (10.0 + rng.normal() * 0.5 * xx + rng.normal() * 0.5 * yy).astype(np.float32)
    transform = from_origin(500000.0 + i * size * 5.0, 6700000.0, 5.0, 5.0)
    return TileArrays(f"t{i:02d}", streets, landuse, population, elevation, transform, CRS)


def make_dataset(root: Path, n_train: int = 8, n_test: int = 4, size: int = TILE_PX) -> Path:
    tiles = [make_tile(i, size) for i in range(n_train + n_test)]
    save_tiles(root, tiles, ["train"] * n_train + ["test"] * n_test, name="tiny")
    return root


def tiny_profile(data: Path, run: Path, *, ae_steps: int = 6, cgan_steps: int = 6, **changes) -> Profile:
    """A profile small enough that a training step takes a few milliseconds.

    One CPU thread: on a shared 2-core machine, tiny ops with 2 OpenMP threads
    spend most of their time waiting for each other.
    """
    phase = Phase(steps=ae_steps, batch_size=4, optim=Optim(), log_every=1, sample_every=0,
                  checkpoint_every=1000, eval_every=3)
    profile = Profile(
        name="tiny", tile_size_px=TILE_PX, seed=0, data=str(data), run=str(run), device="cpu", threads=1,
        autoencoder=AutoencoderOptions(width=4, max_width=8, res_blocks=1, feature_channels=4),
        generator=GeneratorOptions(width=8, max_width=16, down_blocks=1, res_blocks=2,
                                   dropout_res_blocks=(0, 1), dropout_up_blocks=(0, 1)),
        discriminator=DiscriminatorOptions(width=4, max_width=8, patch_px=16, head_blocks=1),
        train_autoencoder=phase,
        train_cgan=dataclasses.replace(phase, steps=cgan_steps),
        loader=Loader(workers=0, augment=True, select_split="test", sample_tiles=2),
    )
    return dataclasses.replace(profile, **changes)
