"""Training batches as a pure function of (seed, step): resume, workers and processes do not change them.

The flip/rotation of an item (by any angle with ``loader.any_angle``) is drawn from
``default_rng([seed, epoch, index])`` and the order of epoch ``e`` from ``default_rng([seed, e])``, never
from a global RNG.
"""

from __future__ import annotations

import math
import random
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import torch

from streetlib.encoding import encode_conditions, streets_to_target
from streetlib.errors import StreetlibError
from streetlib.legend import OTHER, PARKLAND, WATER
from streetlib.profile import Phase, Profile
from streetlib.tileset import TileDataset, augment_array, load_manifest, rotate_context, spread
from streetlib.train.distributed import Process


def _worker_init(worker_id: int) -> None:
    # items are deterministic from their (index, epoch) key; this only tames other libraries
    seed = torch.initial_seed() % 2**32
    random.seed(seed)
    np.random.seed(seed)


class TrainItems(torch.utils.data.Dataset):
    """Encoded (condition, target) pairs keyed by (tile index, epoch).

    The flip/rotation of an item is drawn from ``default_rng([seed, epoch,
    index])``, never from a global RNG, so batches do not depend on workers,
    processes or where a run was resumed.
    """

    def __init__(self, tiles: TileDataset, profile: Profile, resolution_m: float, *, augment: bool):
        self.tiles, self.profile, self.resolution_m, self.augment = tiles, profile, resolution_m, augment

    def __len__(self) -> int:
        return len(self.tiles)

    def __getitem__(self, key: tuple[int, int]) -> dict[str, torch.Tensor]:
        index, epoch = key
        item = self.tiles[index]
        bands = {name: item[name].numpy() for name in ("streets", "landuse", "population", "elevation")}
        if self.augment:
            rng = np.random.default_rng([self.profile.seed, epoch, index])
            k, flip = int(rng.integers(4)), bool(rng.integers(2))
            turned = None
            if self.profile.loader.any_angle:
                canvas, valid = self.tiles.context(index)
                turned = rotate_context(canvas, valid, size=bands["streets"].shape[0],
                                        angle_deg=float(rng.uniform(0.0, 360.0)), flip=flip)
            bands = turned if turned is not None else {name: augment_array(a, k=k, flip=flip) for name, a in bands.items()}
        dropout = self.profile.loader.landuse_dropout
        if dropout > 0 and np.random.default_rng([self.profile.seed, epoch, index, 1]).random() < dropout:
            bands["landuse"] = erase_landuse(bands["landuse"], bands["population"])
        condition = encode_conditions(
            bands["landuse"], bands["population"], bands["elevation"],
            encoding=self.profile.encoding, resolution_m=self.resolution_m,
        )
        target = streets_to_target(bands["streets"], reach_px=self.profile.loader.target_reach_px)
        return {"condition": condition, "target": target, "index": index}


#: share of a tile's pixels with anyone living on them below which :func:`erase_landuse` keeps its land use
MIN_POPULATED_SHARE = 0.05


def erase_landuse(landuse: np.ndarray, population: np.ndarray) -> np.ndarray:
    """The land use of a tile as an extract without land-use polygons would give it.

    Every class but water and parkland becomes "other" (code 0), which the one-hot encoding with
    ``unmapped_below`` reads as unknown. Those two are kept because keeping streets off them is
    what the model does well, and a designer's zoning map carries them. A tile where
    fewer than :data:`MIN_POPULATED_SHARE` of the pixels have a population is returned as it is:
    erased, it would say that unknown land with nobody on it holds streets, which the conditions
    of open country say too.

    Parameters
    ----------
    landuse : uint8 (H, W), land-use codes 0..9
    population : float (H, W), persons per km²

    Returns
    -------
    uint8 (H, W), a new array (the input is not changed)

    >>> import numpy as np
    >>> landuse = np.array([[1, 2], [8, 4]], dtype=np.uint8)
    >>> erase_landuse(landuse, np.full((2, 2), 900.0)).tolist()
    [[0, 0], [8, 4]]
    >>> erase_landuse(landuse, np.zeros((2, 2))).tolist()
    [[1, 2], [8, 4]]
    """
    if np.mean(population > 0) < MIN_POPULATED_SHARE:
        return landuse.copy()
    return np.where(np.isin(landuse, (WATER, PARKLAND)), landuse, OTHER).astype(landuse.dtype)


class StepBatches(torch.utils.data.Sampler):
    """Batches of (index, epoch) keys for steps ``start`` .. ``stop - 1``, a pure function of the step.

    Epoch ``e`` shuffles all tiles with ``default_rng([seed, e])``, pads by
    wrapping to a multiple of ``world`` and gives rank ``r`` every
    ``world``-th index from ``r`` (as :class:`torch.utils.data.DistributedSampler`);
    each step takes the next ``batch_size`` of the rank's share; an
    incomplete last batch is dropped.
    """

    def __init__(self, n: int, batch_size: int, *, seed: int, start: int, stop: int, rank: int = 0, world: int = 1):
        per_rank = math.ceil(n / world)
        if per_rank < batch_size:
            raise StreetlibError(
                f"batch_size {batch_size} is larger than the {per_rank} training tiles per process "
                f"({n} tiles, {world} processes); lower batch_size in the profile"
            )
        self.n, self.batch_size, self.seed = n, batch_size, seed
        self.start, self.stop, self.rank, self.world = start, stop, rank, world
        self.per_rank = per_rank
        self.steps_per_epoch = per_rank // batch_size

    def __len__(self) -> int:
        return max(0, self.stop - self.start)

    def share(self, epoch: int) -> np.ndarray:
        order = np.random.default_rng([self.seed, epoch]).permutation(self.n)
        padded = np.resize(order, self.per_rank * self.world)
        return padded[self.rank :: self.world]

    def __iter__(self) -> Iterator[list[tuple[int, int]]]:
        share, share_epoch = None, -1
        for step in range(self.start, self.stop):
            epoch, b = divmod(step, self.steps_per_epoch)
            if epoch != share_epoch:
                share, share_epoch = self.share(epoch), epoch
            yield [(int(i), epoch) for i in share[b * self.batch_size : (b + 1) * self.batch_size]]


def collate(items: list[dict[str, Any]]) -> dict[str, torch.Tensor]:
    return {
        "condition": torch.stack([i["condition"] for i in items]),
        "target": torch.stack([i["target"] for i in items]),
        "index": torch.tensor([i["index"] for i in items]),
    }


def make_loader(profile: Profile, phase: Phase, data: Path, process: Process, start: int, stop: int):
    manifest = load_manifest(data)
    if manifest["tile_size_px"] != profile.tile_size_px:
        raise StreetlibError(
            f"dataset {data} has {manifest['tile_size_px']} px tiles but profile {profile.name} expects "
            f"{profile.tile_size_px}; use a matching dataset or set tile_size_px"
        )
    tiles = TileDataset(data, "train", augment=False, cache=True, min_landuse_mapped=profile.loader.min_landuse_mapped)
    items = TrainItems(tiles, profile, manifest["resolution_m"], augment=profile.loader.augment)
    sampler = StepBatches(
        len(items), phase.batch_size, seed=profile.seed, start=start, stop=stop, rank=process.rank, world=process.world
    )
    workers = profile.loader.workers
    return torch.utils.data.DataLoader(
        items,
        batch_sampler=sampler,
        num_workers=workers,
        collate_fn=collate,
        worker_init_fn=_worker_init if workers else None,
        generator=torch.Generator().manual_seed(profile.seed),  # keeps the global RNG untouched
        persistent_workers=False,
        pin_memory=False,
    )


def heldout_batch(profile: Profile, data: Path, split: str, n: int | None = None) -> dict[str, Any]:
    """Encoded tiles of a split (n spread evenly, or all): conditions, targets, raw land use, ids."""
    manifest = load_manifest(data)
    tiles = TileDataset(data, split, augment=False, cache=False)
    items = [tiles[i] for i in (range(len(tiles)) if n is None else spread(range(len(tiles)), n))]
    cond = torch.stack([
        encode_conditions(i["landuse"], i["population"], i["elevation"], encoding=profile.encoding,
                          resolution_m=manifest["resolution_m"])
        for i in items
    ])
    return {
        "condition": cond,
        "target": torch.stack([streets_to_target(i["streets"]) for i in items]),
        "landuse": torch.stack([i["landuse"] for i in items]),
        "ids": [i["tile_id"] for i in items],
    }
