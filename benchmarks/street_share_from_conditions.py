"""Do the conditions say how much street a tile holds? A linear fit of the street share on them.

Every model asked nothing draws about the training cities' amount of street on Holly Springs
(1.6-2x its length, RESULTS "A street share asked of the tile"), and a G told the share draws it.
This asks whether any reader of the conditions could have known: per tile, the share of its pixels
that are street (> ``STREET_THRESHOLD``) is fitted by least squares on what the conditions hold
(log of the mean population density and whether it is known at all, the share of each land-use
class, log of the elevation's spread), on ``--tiles`` training tiles. Reported: R² on those tiles;
the R² without the population features and with land use alone (what the band adds to the rest);
per validation area, the median real share against the median fitted; and, leaving each training
area out of the fit in turn, the same for it, with the median |log ratio| of the fitted median to
the real over the areas beside that of one constant (the training tiles' median share) for all.

A linear map is a lower bound on what a reader of the tile can know, but it is the reading a
designer can check: a fit that puts a sparse suburb at twice its street says the conditions, as
the data give them, do not carry the amount, and the user has to.

``--write JSON`` keeps the fit on the training tiles (:func:`write_fit`) for
``validate_checkpoints.py --street-share fit|fit-spread --street-share-fit JSON``, which asks a model
told the amount each tile's fitted share.

Usage::

    .venv/bin/python benchmarks/street_share_from_conditions.py --data data/world_model --tiles 3000 \
        [--write runs/bench/street_share_fit.json]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from streetlib.legend import LAND_USE  # noqa: E402
from streetlib.quality import STREET_THRESHOLD  # noqa: E402

FEATURES = ["log(1 + persons/km²)", "population known", *(f"land use: {name}" for name in LAND_USE.values()),
            "log(1 + elevation std, m)"]


def tile_features(landuse: np.ndarray, population: np.ndarray, elevation: np.ndarray) -> np.ndarray:
    """The conditions of one tile as the fit reads them, float64 (len(FEATURES),).

    ``landuse``: uint8 codes (H, W); ``population``: float32 persons/km²; ``elevation``: float32 metres
    (NaN where missing; a tile without any reads a spread of 0).

    >>> f = tile_features(np.ones((2, 2), np.uint8), np.full((2, 2), 99.0, np.float32), np.zeros((2, 2), np.float32))
    >>> [round(float(v), 3) for v in f[:4]]
    [4.605, 1.0, 0.0, 1.0]
    """
    classes = np.bincount(landuse.ravel(), minlength=len(LAND_USE))[: len(LAND_USE)] / landuse.size
    mean_population = float(np.mean(population))
    spread_m = float(np.nanstd(elevation)) if np.isfinite(elevation).any() else 0.0
    return np.array([np.log1p(mean_population), float(mean_population > 0), *classes, np.log1p(spread_m)])


def fit(features: np.ndarray, shares: np.ndarray) -> np.ndarray:
    """Least-squares weights (intercept first) of ``shares`` on ``features`` (N, F)."""
    weights, *_ = np.linalg.lstsq(np.c_[np.ones(len(features)), features], shares, rcond=None)
    return weights


def fitted(weights: np.ndarray, features: np.ndarray) -> np.ndarray:
    """The shares ``fit``'s weights give, clipped to [0, 1]."""
    return np.clip(np.c_[np.ones(len(features)), features] @ weights, 0.0, 1.0)


def explained(features: np.ndarray, shares: np.ndarray) -> float:
    """R² of ``fit`` on ``features``, on the tiles it was fitted to."""
    residual = shares - fitted(fit(features, shares), features)
    return float(1 - residual.var() / shares.var())


def write_fit(weights: np.ndarray, path: str) -> None:
    """``fit``'s weights as JSON, the features named, written atomically."""
    import json

    from streetlib.atomic import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps({"features": ["intercept", *FEATURES], "weights": [float(w) for w in weights]}, indent=1))


def read_fit(path: str) -> np.ndarray:
    """The weights :func:`write_fit` wrote, refused if they were fitted on other features."""
    import json

    record = json.loads(Path(path).read_text())
    if record["features"] != ["intercept", *FEATURES]:
        raise SystemExit(f"{path} was fitted on other features; write it again with --write")
    return np.array(record["weights"])


def read_split(data: str, split: str, n: int, manifest) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(features (N, F), street shares (N,), area names (N,)) of ``n`` tiles spread over ``split``."""
    from tqdm.auto import tqdm

    from streetlib.tileset import read_tile, spread, tile_areas, tile_ids

    chosen = spread(tile_ids(manifest, split), n)
    features, shares = [], []
    for tile_id in tqdm(chosen, desc=f"reading {split}", unit="tile", leave=False):
        tile = read_tile(data, tile_id, manifest)
        features.append(tile_features(tile.landuse, tile.population, tile.elevation))
        shares.append(float(np.mean(tile.streets > STREET_THRESHOLD)))
    return np.array(features), np.array(shares), np.array(tile_areas(manifest, chosen))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--tiles", type=int, default=3000, help="training tiles, spread evenly")
    parser.add_argument("--val-tiles", type=int, default=698, help="validation tiles, spread evenly")
    parser.add_argument("--write", metavar="JSON", help="keep the fit on the training tiles there")
    args = parser.parse_args(argv)

    from streetlib.tileset import load_manifest

    manifest = load_manifest(args.data)
    x_train, y_train, a_train = read_split(args.data, "train", args.tiles, manifest)
    x_val, y_val, a_val = read_split(args.data, "val", args.val_tiles, manifest)
    weights = fit(x_train, y_train)
    print(f"{len(y_train)} training tiles, R² of the fit {explained(x_train, y_train):.3f}")
    # what the population band adds to the rest: the same fit without its two features
    rest = x_train[:, 2:]
    print(f"without the population features {explained(rest, y_train):.3f}; land use alone "
          f"{explained(rest[:, :-1], y_train):.3f}\n")
    if args.write:
        write_fit(weights, args.write)

    print("| area | tiles | real share (median) | fitted (median) | fitted / real | Pearson, tile by tile |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")

    def row(name: str, real: np.ndarray, guess: np.ndarray) -> float:
        ratio = np.median(guess) / max(np.median(real), 1e-3)
        print(f"| {name} | {len(real)} | {np.median(real):.3f} | {np.median(guess):.3f} | {ratio:.2f} | "
              f"{np.corrcoef(real, guess)[0, 1]:.2f} |")
        return abs(float(np.log(ratio)))

    for area in np.unique(a_val):
        held = a_val == area
        row(f"{area} (validation)", y_val[held], fitted(weights, x_val[held]))
    errors, constant_errors = [], []
    for area in np.unique(a_train):
        held = a_train == area
        errors.append(row(f"{area} (left out)", y_train[held], fitted(fit(x_train[~held], y_train[~held]), x_train[held])))
        constant_errors.append(abs(float(np.log(np.median(y_train[~held]) / max(np.median(y_train[held]), 1e-3)))))
    print(f"\nTraining areas left out of the fit in turn: median |log(fitted / real)| of the area's median share "
          f"{np.median(errors):.2f}; one constant (the other areas' median) {np.median(constant_errors):.2f}.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
