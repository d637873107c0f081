"""Reading a built dataset: its manifest, tile ids, tiles, and the torch dataset of a split.

A dataset is either a directory that ``streetlib data build`` wrote (``manifest.json`` and one
GeoTIFF per band and tile, :mod:`streetlib.dataset`), or one *packed* file that
:func:`pack_dataset` wrote from it (``.npz``): the tiles of some splits in a few compressed
arrays, small enough to travel with a run on another machine (the device runs of
``benchmarks/gpu_train.sh``). Every function here takes either.

This module needs only numpy and scipy (and torch for :class:`TileDataset`'s items): rasterio is
imported to read GeoTIFFs, never to read a pack, so training imports on a machine without GDAL.

A pack keeps land use and streets exactly; population (the cell mean, as float16 of
log1p(persons/km²): 0.1 % steps from 1 to 10^5) and elevation (float16, relative to the tile
mean, plus that mean) at 1 / ``coarse_px`` of the tile's resolution, restored by bilinear
interpolation. Both come from 100 m smoothing or 30-90 m DEMs,
so the coarse copy loses little (on the world set at ``coarse_px`` 4: elevation within 0.014 m on
average, 20 m at worst at a cliff; population within 1 %).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from streetlib.errors import StreetlibError

MANIFEST = "manifest.json"
FORMAT = "streetlib-dataset/1"
BANDS = {"streets": "uint8", "landuse": "uint8", "population": "float32", "elevation": "float32"}
#: a packed dataset's file name ends so
PACK_SUFFIX = ".npz"
PACK_FORMAT = "streetlib-pack/1"


@dataclasses.dataclass(frozen=True)
class TileArrays:
    """One tile read back: its four bands and georeference."""

    id: str
    streets: np.ndarray  # uint8 (H, W), 255 street
    landuse: np.ndarray  # uint8 (H, W), codes
    population: np.ndarray  # float32 (H, W), persons/km²
    elevation: np.ndarray  # float32 (H, W), metres
    transform: Any  # affine.Affine of the tile's CRS
    crs: str


def spread(items: Sequence[Any], n: int) -> list[Any]:
    """Up to ``n`` items spread evenly over ``items``, first and last included, in their order.

    How every benchmark, notebook and validation set picks its tiles, so that ``--tiles n`` means
    the same tiles everywhere.

    >>> spread(["a", "b", "c", "d", "e"], 3)
    ['a', 'c', 'e']
    >>> spread(range(3), 10)
    [0, 1, 2]
    """
    if n <= 0 or not items:
        return []
    picks = np.linspace(0, len(items) - 1, num=min(n, len(items))).round().astype(int)
    return [items[i] for i in dict.fromkeys(picks.tolist())]


def is_pack(root: str | Path) -> bool:
    """Whether ``root`` names a packed dataset (a file ending in ``.npz``) rather than a directory."""
    return str(root).endswith(PACK_SUFFIX)


def load_manifest(root: str | Path) -> dict[str, Any]:
    """Read a dataset's manifest; a directory without one is not a (complete) dataset."""
    if is_pack(root):
        return _pack(str(root))["manifest"]
    path = Path(root) / MANIFEST
    if not path.is_file():
        raise StreetlibError(
            f"{root} is not a complete streetlib dataset (no {MANIFEST}); build it with `streetlib data build RECIPE --out {root}`"
        )
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise StreetlibError(f"{path} is not valid JSON ({error}); rebuild the dataset") from None
    if manifest.get("format") != FORMAT:
        raise StreetlibError(f"{path}: unknown dataset format {manifest.get('format')!r}, expected {FORMAT!r}")
    return manifest


def read_tile(root: str | Path, tile_id: str, manifest: dict[str, Any] | None = None) -> TileArrays:
    """Read the four bands of one tile."""
    if is_pack(root):
        return _packed_tile(str(root), tile_id)
    import rasterio

    manifest = manifest or load_manifest(root)
    record = next((t for t in manifest["tiles"] if t["id"] == tile_id), None)
    if record is None:
        raise StreetlibError(f"no tile {tile_id!r} in {root}")
    arrays = {}
    for band in BANDS:
        with rasterio.open(Path(root) / record["files"][band]) as src:
            arrays[band] = src.read(1)
            transform, crs = src.transform, src.crs.to_string()
    return TileArrays(id=tile_id, transform=transform, crs=crs, **arrays)


def tile_ids(manifest: dict[str, Any], split: str | None = None, *, min_landuse_mapped: float = 0.0) -> list[str]:
    """Tile ids of a split (``train``, ``test``, ``val``, ``buffer``) or of all tiles.

    ``min_landuse_mapped``: only tiles with at least this share of pixels in a land-use
    class other than "other" (manifest ``landuse_mapped_fraction``; tiles of datasets
    built before that key existed count as fully mapped).
    """
    return [
        t["id"] for t in manifest["tiles"]
        if (split in (None, "all") or t["split"] == split)
        and t.get("landuse_mapped_fraction", 1.0) >= min_landuse_mapped
    ]


def tile_areas(manifest: dict[str, Any], ids: Iterable[str]) -> list[str]:
    """The area (the recipe's city name) of each tile id, in the order given.

    >>> tile_areas({"tiles": [{"id": "a_000_000", "area": "a"}, {"id": "b_000_001", "area": "b"}]},
    ...            ["b_000_001", "a_000_000"])
    ['b', 'a']
    """
    area_of = {t["id"]: t["area"] for t in manifest["tiles"]}
    return [area_of[i] for i in ids]


def iter_tiles(root: str | Path, split: str | None = None) -> Iterable[TileArrays]:
    """Read every tile of a split, in manifest order."""
    manifest = load_manifest(root)
    for tile_id in tile_ids(manifest, split):
        yield read_tile(root, tile_id, manifest)


class TileDataset:
    """A torch ``Dataset`` of tiles of one split.

    Each item is a dict of tensors: ``streets`` (uint8, H x W, 255 street),
    ``landuse`` (uint8 codes), ``population`` (float32 persons/km²),
    ``elevation`` (float32 metres), and ``tile_id`` (str). Conversion to
    network inputs is :func:`streetlib.encoding` 's job, not this class's.

    With ``augment=True`` each item is flipped and rotated by a multiple of 90
    degrees (the same for every band), drawn from torch's RNG, so a seeded
    ``DataLoader`` gives the same augmentations.

    Parameters
    ----------
    root : dataset directory or packed file
    split : "train", "test", "val", "buffer" or "all"
    augment : random flips and 90-degree rotations
    cache : keep tiles in memory after the first read
    min_landuse_mapped : leave out tiles whose land use is mostly unmapped (see :func:`tile_ids`)
    """

    def __init__(
        self, root: str | Path, split: str = "train", *, augment: bool = False, cache: bool = True,
        min_landuse_mapped: float = 0.0,
    ):
        self.root = Path(root)
        self.manifest = load_manifest(root)
        self.ids = tile_ids(self.manifest, split, min_landuse_mapped=min_landuse_mapped)
        if not self.ids:
            more = f" with at least {min_landuse_mapped:.0%} mapped land use" if min_landuse_mapped > 0 else ""
            raise StreetlibError(f"dataset {root} has no tiles in split {split!r}{more}")
        self.split = split
        self.augment = augment
        self._cache: dict[str, TileArrays] | None = {} if cache else None

    def __len__(self) -> int:
        return len(self.ids)

    def _tile(self, tile_id: str) -> TileArrays:
        tile = self._cache.get(tile_id) if self._cache is not None else None
        if tile is None:
            tile = read_tile(self.root, tile_id, self.manifest)
            if self._cache is not None:
                self._cache[tile_id] = tile
        return tile

    def arrays(self, index: int) -> TileArrays:
        """Tile ``index`` as read (no augmentation), with its georeference."""
        return self._tile(self.ids[index])

    @functools.cached_property
    def _grid(self) -> tuple[int, dict[str, dict[str, Any]], dict[tuple[str, int, int], str]]:
        """The build's stride (px), each record by id, and each tile of this split by (area, column, row) of its corner (px)."""
        stride = (self.manifest.get("recipe") or {}).get("stride_px")
        if not stride:
            raise StreetlibError(f"dataset {self.root} does not record its tiles' stride (recipe stride_px); "
                                 "rebuild it with `streetlib data build` to rotate by any angle")
        records, cells = {}, {}
        for record in self.manifest["tiles"]:
            records[record["id"]] = record
            if record["split"] == self.split:
                res, _, x0, _, _, y0 = record["transform"][:6]
                cells[(record["area"], round(x0 / res), round(-y0 / res))] = record["id"]
        return int(stride), records, cells

    @property
    def stride_px(self) -> int:
        """How far apart (px) the build cut neighbouring tiles (the recipe's ``stride_px``)."""
        return self._grid[0]

    def neighbour(self, index: int, east: int, south: int) -> TileArrays | None:
        """The tile ``east`` strides east and ``south`` strides south of tile ``index``, if the build cut it into this split."""
        stride, records, cells = self._grid
        record = records[self.ids[index]]
        res, _, x0, _, _, y0 = record["transform"][:6]
        tile_id = cells.get((record["area"], round(x0 / res) + east * stride, round(-y0 / res) + south * stride))
        return None if tile_id is None else self._tile(tile_id)

    def context(self, index: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """A tile with the stride neighbours around it in the same split, for rotations by any angle.

        Returns
        -------
        bands : each band on a square canvas of ``size + 2 * stride`` px with the tile at
            ``[stride, stride + size)`` in both axes; where no neighbour was built (an area's edge,
            a tile the build left out, another split) the canvas is 0
        valid : bool canvas, True where a tile covers it
        """
        stride, size = self.stride_px, self.manifest["tile_size_px"]
        side = size + 2 * stride
        tile = self._tile(self.ids[index])
        bands = {band: np.zeros((side, side), getattr(tile, band).dtype) for band in BANDS}
        valid = np.zeros((side, side), bool)
        # the tile itself last, over its neighbours' copies of its pixels: each tile's population is
        # smoothed within the tile, so two tiles' copies of an overlap differ near their edges
        for south, east in sorted(itertools.product((-1, 0, 1), repeat=2), key=lambda d: d == (0, 0)):
            neighbour = self.neighbour(index, east, south)
            if neighbour is not None:
                window = np.s_[(south + 1) * stride : (south + 1) * stride + size,
                               (east + 1) * stride : (east + 1) * stride + size]
                for band in BANDS:
                    bands[band][window] = getattr(neighbour, band)
                valid[window] = True
        return bands, valid

    def __getitem__(self, index: int) -> dict[str, Any]:
        import torch

        tile = self._tile(self.ids[index])
        bands = {band: getattr(tile, band) for band in BANDS}
        if self.augment:
            k = int(torch.randint(0, 4, ()).item())
            flip = bool(torch.randint(0, 2, ()).item())
            bands = {band: augment_array(a, k=k, flip=flip) for band, a in bands.items()}
        item: dict[str, Any] = {band: torch.from_numpy(np.ascontiguousarray(a)) for band, a in bands.items()}
        item["tile_id"] = tile.id
        return item


def augment_array(array: np.ndarray, *, k: int, flip: bool) -> np.ndarray:
    """Rotate a (H, W) array by ``k`` x 90 degrees, then optionally mirror it left-right (new array)."""
    out = np.rot90(array, k)
    return np.ascontiguousarray(out[:, ::-1] if flip else out)


def rotate_context(bands: dict[str, np.ndarray], valid: np.ndarray, *, size: int, angle_deg: float,
                   flip: bool) -> dict[str, np.ndarray] | None:
    """The ``size`` px tile at the centre of a context canvas, rotated by any angle, or None where it needs pixels the canvas lacks.

    The rotation turns counter-clockwise as :func:`augment_array` does, so ``angle_deg = 90 * k``
    gives ``augment_array(tile, k=k, flip=flip)``. Streets (uint8, 255 street) are
    interpolated bilinearly and thresholded at 127, so they stay binary and about as wide; land
    use is sampled at the nearest pixel, so it keeps its codes; population and elevation are
    interpolated bilinearly.

    Parameters
    ----------
    bands, valid : a canvas of :meth:`TileDataset.context`
    size : the tile's side in px
    angle_deg : counter-clockwise, degrees
    flip : mirror left-right after rotating

    Returns
    -------
    the four bands (new arrays, the input is not changed), or None where the rotated tile would
    reach beyond ``valid``

    >>> import numpy as np
    >>> canvas = np.zeros((4, 4), np.uint8); canvas[1, 1] = 255
    >>> tile = rotate_context({"streets": canvas, "landuse": canvas}, np.ones((4, 4), bool), size=2,
    ...                       angle_deg=90, flip=False)
    >>> tile["streets"].tolist()
    [[0, 0], [255, 0]]
    >>> rotate_context({"streets": canvas}, np.eye(4, dtype=bool), size=2, angle_deg=0, flip=False) is None
    True
    """
    from scipy.ndimage import affine_transform

    theta = np.deg2rad(angle_deg)
    # output (row, col) -> canvas (row, col), both about their centres; rows point down
    matrix = np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]]).round(12)
    centre_in, centre_out = (valid.shape[0] - 1) / 2, (size - 1) / 2
    offset = centre_in - matrix @ np.array([centre_out, centre_out])

    def sample(array: np.ndarray, order: int) -> np.ndarray:
        return affine_transform(array, matrix, offset, output_shape=(size, size), order=order, mode="constant")

    # bilinear: any weight on an uncovered pixel pulls the covered share below 1
    if sample(valid.astype(np.float32), 1).min() < 1.0 - 1e-4:
        return None
    out = {}
    for band, array in bands.items():
        if band == "streets":
            rotated = np.where(sample(array.astype(np.float32), 1) > 127, 255, 0).astype(array.dtype)
        elif band == "landuse":
            rotated = sample(array, 0)
        else:
            rotated = sample(array.astype(np.float32), 1).astype(array.dtype)
        out[band] = np.ascontiguousarray(rotated[:, ::-1] if flip else rotated)
    return out


# --------------------------------------------------------------------------- packed datasets


def pack_dataset(root: str | Path, out: str | Path, *, splits: Sequence[str] = ("train", "val"),
                 coarse_px: int = 4) -> Path:
    """Pack the tiles of ``splits`` of the dataset at ``root`` into one compressed ``.npz`` (see the module docstring).

    Parameters
    ----------
    root : a dataset directory
    out : the packed file, ending in ``.npz``; written atomically
    splits : which splits to keep (training reads ``train``, its sample grids the profile's
        ``loader.select_split``)
    coarse_px : population and elevation are kept at one value per ``coarse_px`` square (it must
        divide the tile size)

    Returns
    -------
    the path written. :func:`load_manifest`, :func:`read_tile` and :class:`TileDataset` read it
    as they read the directory.
    """
    from tqdm.auto import tqdm

    from streetlib.atomic import atomic_path

    out = Path(out)
    if not is_pack(out):
        raise StreetlibError(f"a packed dataset's name must end in {PACK_SUFFIX}, got {out}")
    manifest = load_manifest(root)
    size = manifest["tile_size_px"]
    if coarse_px < 1 or size % coarse_px:
        raise StreetlibError(f"coarse_px must divide the tile size ({size} px), got {coarse_px}")
    records = [t for t in manifest["tiles"] if t["split"] in splits]
    if not records:
        raise StreetlibError(f"dataset {root} has no tiles in splits {list(splits)}")
    n, c = len(records), size // coarse_px
    arrays = {
        "landuse": np.zeros((n, size, size), np.uint8),
        "streets": np.zeros((n, size, size // 8 + (size % 8 > 0)), np.uint8),
        "log_population": np.zeros((n, c, c), np.float16),
        "elevation_mean_m": np.zeros(n, np.float32),
        "elevation_m": np.zeros((n, c, c), np.float16),
    }
    for i, record in enumerate(tqdm(records, desc="pack", unit="tile")):
        tile = read_tile(root, record["id"], manifest)
        arrays["landuse"][i] = tile.landuse
        arrays["streets"][i] = np.packbits(tile.streets > 127, axis=-1)
        arrays["log_population"][i] = np.log1p(_coarse(np.maximum(tile.population, 0.0), coarse_px))
        mean = float(tile.elevation.mean())
        arrays["elevation_mean_m"][i] = mean
        arrays["elevation_m"][i] = _coarse(tile.elevation - mean, coarse_px)
    packed = {**{k: v for k, v in manifest.items() if k != "tiles"}, "tiles": records,
              "packed": {"format": PACK_FORMAT, "from": str(root), "splits": list(splits), "coarse_px": coarse_px}}
    with atomic_path(out) as tmp, open(tmp, "wb") as handle:
        np.savez_compressed(handle, manifest=np.array(json.dumps(packed)), **arrays)
    _pack.cache_clear()
    return out


def _coarse(array: np.ndarray, factor: int) -> np.ndarray:
    h, w = array.shape
    return array.reshape(h // factor, factor, w // factor, factor).mean(axis=(1, 3))


def _bilinear(coarse: np.ndarray, factor: int) -> np.ndarray:
    """Cell means (h, w) -> (h * factor, w * factor) float32, bilinear between cell centres, edges held
    (the sampling of ``torch.nn.functional.interpolate(..., mode="bilinear", align_corners=False)``)."""
    from scipy.ndimage import zoom

    return zoom(coarse.astype(np.float32), factor, order=1, mode="nearest", grid_mode=True)


@functools.lru_cache(maxsize=2)
def _pack(path: str) -> dict[str, Any]:
    if not Path(path).is_file():
        raise StreetlibError(f"no packed dataset at {path}; make one with `streetlib data pack DATASET --out {path}`")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        manifest = json.loads(str(arrays.pop("manifest")))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as error:
        raise StreetlibError(f"{path} is not a readable packed dataset ({error}); pack it again") from None
    if manifest.get("packed", {}).get("format") != PACK_FORMAT:
        raise StreetlibError(f"{path}: unknown pack format, expected {PACK_FORMAT}; pack it again")
    index = {t["id"]: i for i, t in enumerate(manifest["tiles"])}
    return {"manifest": manifest, "arrays": arrays, "index": index}


def _packed_tile(path: str, tile_id: str) -> TileArrays:
    pack = _pack(path)
    i = pack["index"].get(tile_id)
    if i is None:
        raise StreetlibError(f"no tile {tile_id!r} in {path} (it packs the splits {pack['manifest']['packed']['splits']})")
    arrays, record = pack["arrays"], pack["manifest"]["tiles"][i]
    size, factor = pack["manifest"]["tile_size_px"], pack["manifest"]["packed"]["coarse_px"]
    streets = np.unpackbits(arrays["streets"][i], axis=-1, count=size).astype(np.uint8) * np.uint8(255)
    try:
        from affine import Affine

        transform = Affine(*record["transform"])
    except ImportError:  # a machine without rasterio trains without georeference
        transform = tuple(record["transform"])
    return TileArrays(
        id=tile_id, streets=streets, landuse=arrays["landuse"][i].copy(),
        population=_bilinear(np.expm1(arrays["log_population"][i].astype(np.float32)), factor),
        elevation=(_bilinear(arrays["elevation_m"][i], factor) + arrays["elevation_mean_m"][i]).astype(np.float32),
        transform=transform, crs=record["crs"],
    )
