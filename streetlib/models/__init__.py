"""Models shipped inside the package: trained encoder + generator, ready to sample without training.

Each model is one file ``streetlib/models/NAME.pt`` (a streetlib checkpoint of kind
``cgan`` holding only the encoder and G, in fp16, loadable with
``torch.load(weights_only=True)``) with its card ``NAME.md`` beside it. The
checkpoint's ``extra`` records what it was trained on and how: the profile and the
data recipe with their SHA-256s, steps, wall time, machine and validation scores.

:func:`streetlib.synthesize.load_synthesizer` takes a model name wherever it takes a
checkpoint path: ``load_synthesizer("world")``, or ``load_synthesizer()`` for
:data:`DEFAULT_MODEL`.
"""

from __future__ import annotations

from pathlib import Path

from streetlib.errors import StreetlibError

#: where the shipped models live
MODELS_DIR = Path(__file__).resolve().parent
#: the model used when none is named
DEFAULT_MODEL = "world"
#: largest shipped file, in bytes (the repository keeps every file under 25 MB)
MAX_BYTES = 25 * 2**20


def available() -> list[str]:
    """Names of the shipped models."""
    return sorted(p.stem for p in MODELS_DIR.glob("*.pt"))


def model_path(name: str) -> Path:
    """The file of a shipped model, by name (``world``)."""
    path = MODELS_DIR / f"{name}.pt"
    if not path.is_file():
        names = ", ".join(available()) or "none"
        raise StreetlibError(f"no shipped model named {name!r} (shipped: {names}); or pass a checkpoint path")
    return path


def resolve_checkpoint(checkpoint: str | Path | None) -> Path:
    """A checkpoint path for a path, a shipped model name, or ``None`` (:data:`DEFAULT_MODEL`).

    A string without a path separator or suffix that is not an existing file names a
    shipped model.
    """
    if checkpoint is None:
        return model_path(DEFAULT_MODEL)
    path = Path(checkpoint)
    if isinstance(checkpoint, str) and not path.exists() and path.suffix == "" and path.name == checkpoint:
        return model_path(checkpoint)
    return path


# --------------------------------------------------------------------------- test tiles shipped with a model


def bundled_tiles_path(name: str = DEFAULT_MODEL) -> Path:
    """``streetlib/models/NAME_test_tiles.npz``: tiles of the areas the model was tested on."""
    return MODELS_DIR / f"{name}_test_tiles.npz"


def write_test_tiles(data_dir: str | Path, out: str | Path, *, n: int = 16, split: str = "test", seed: int = 0) -> Path:
    """Bundle ``n`` tiles of a dataset's ``split`` (default: the test areas) with a model, for the
    notebooks and the model card: a machine without the training data still shows the model on
    cities it never saw.

    Picks tiles with at least 5 % street pixels that do not overlap each other, as evenly over
    the split's areas as their counts allow, seeded. The file holds the four bands (uint8 and
    float32), each tile's id, area, CRS and transform; OSM-derived, so © OpenStreetMap
    contributors, ODbL 1.0.
    """
    import numpy as np
    import shapely

    from streetlib.atomic import atomic_path
    from streetlib.tileset import load_manifest, read_tile

    manifest = load_manifest(data_dir)
    records = [t for t in manifest["tiles"] if t["split"] == split and t["street_fraction"] >= 0.05]
    if not records:
        raise StreetlibError(f"dataset {data_dir} has no {split} tiles with 5 % street pixels to bundle")
    rng = np.random.default_rng(seed)
    by_area: dict[str, list] = {}
    for record in rng.permutation(np.array(records, dtype=object)):
        by_area.setdefault(record["area"], []).append(record)
    chosen: list = []
    while len(chosen) < n and any(by_area.values()):
        for area in sorted(by_area):
            candidates = by_area[area]
            while candidates:
                record = candidates.pop()
                box = shapely.box(*record["bounds"])
                if all(c["area"] != area or box.intersection(shapely.box(*c["bounds"])).area == 0 for c in chosen):
                    chosen.append(record)
                    break
            if len(chosen) == n:
                break
    tiles = [read_tile(data_dir, r["id"], manifest) for r in chosen]
    arrays = {band: np.stack([getattr(t, band) for t in tiles]) for band in ("streets", "landuse", "population", "elevation")}
    with atomic_path(out) as tmp:
        np.savez_compressed(
            tmp, **arrays, ids=np.array([t.id for t in tiles]), areas=np.array([r["area"] for r in chosen]),
            crs=np.array([t.crs for t in tiles]), transforms=np.array([list(t.transform)[:6] for t in tiles]),
            licence=np.array("OSM-derived rasters: (c) OpenStreetMap contributors, ODbL 1.0"),
        )
    return Path(out)


def load_test_tiles(name: str = DEFAULT_MODEL):
    """The tiles bundled with a shipped model (:func:`write_test_tiles`), as
    :class:`streetlib.tileset.TileArrays` with their area in ``id`` (``area/tile``)."""
    import numpy as np
    from rasterio.transform import Affine

    from streetlib.tileset import TileArrays

    path = bundled_tiles_path(name)
    if not path.is_file():
        raise StreetlibError(f"model {name!r} ships no test tiles ({path})")
    with np.load(path) as data:
        return [
            TileArrays(id=f"{area}/{tile_id}", streets=data["streets"][i], landuse=data["landuse"][i],
                       population=data["population"][i], elevation=data["elevation"][i],
                       transform=Affine(*data["transforms"][i]), crs=str(crs))
            for i, (tile_id, area, crs) in enumerate(zip(data["ids"], data["areas"], data["crs"]))
        ]
