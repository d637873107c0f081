"""Does F_s carry each condition? A linear probe from the frozen encoder's features to every input band.

G sees the conditions only through F_s (and, with SPADE, through maps computed from F_s). If a
band, population say, cannot be read back from F_s, no generator can make streets follow it. For
each encoded input band (``streetlib.encoding.encode_conditions``) this fits a least-squares
linear map from F_s (C_f channels at 1/8 resolution, plus a constant) to the band's mean over the
same 8 x 8 px cell, on cells of training tiles, and reports R² on cells of validation tiles: 1 is a
band F_s holds exactly, 0 one it does not hold beyond its mean. A linear probe gives a lower
bound (G's convolutions can read more); ``--neighbours`` adds the 3 x 3 neighbourhood of cells.

Usage::

    .venv/bin/python benchmarks/feature_probe.py --checkpoint world --data data/world_model --tiles 600
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def band_names(encoding) -> list[str]:
    """Names of the encoded bands, in encode_conditions' order."""
    from streetlib import legend

    terrain = {"elevation": ["elevation"], "slope": ["slope"], "elevation+slope": ["elevation", "slope"]}[encoding.terrain]
    landuse = [f"land use: {name}" for name in legend.LAND_USE.values()] if encoding.landuse == "onehot" else ["land use code"]
    return [*terrain, "population", *landuse]


def cells(synth, tiles, neighbours: bool) -> tuple[np.ndarray, np.ndarray]:
    """(cells, features) design matrix and (cells, bands) targets for a list of tiles."""
    import torch
    import torch.nn.functional as F

    xs, ys = [], []
    with torch.no_grad():
        for tile in tiles:
            x = synth.encode(tile).unsqueeze(0)
            f = synth.encoder(x)  # (1, C_f, S/8, S/8)
            if neighbours:
                f = F.unfold(F.pad(f, (1, 1, 1, 1), mode="replicate"), 3).reshape(1, -1, *f.shape[-2:])
            target = F.avg_pool2d(x, x.shape[-1] // f.shape[-1])
            xs.append(f[0].flatten(1).T.numpy())
            ys.append(target[0].flatten(1).T.numpy())
    return np.concatenate(xs), np.concatenate(ys)


def r_squared(train: tuple[np.ndarray, np.ndarray], held: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Per band R² on ``held`` of the least-squares fit on ``train`` (with a constant)."""
    def design(a):
        return np.hstack([a, np.ones((len(a), 1), a.dtype)])

    coefficients, *_ = np.linalg.lstsq(design(train[0]), train[1], rcond=None)
    residual = held[1] - design(held[0]) @ coefficients
    variance = held[1].var(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(variance > 0, 1.0 - residual.var(axis=0) / variance, np.nan)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", default="world", help="a shipped model name or a cGAN checkpoint")
    parser.add_argument("--data", required=True)
    parser.add_argument("--tiles", type=int, default=600, help="training tiles to fit on (validation: a third as many)")
    parser.add_argument("--held-split", default="val",
                        help="split scored (default val); train scores other training tiles than those fitted on")
    parser.add_argument("--neighbours", action="store_true", help="features of the 3 x 3 cells around each cell")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args(argv)

    import torch

    from streetlib.synthesize import load_synthesizer
    from streetlib.tileset import load_manifest, read_tile, tile_ids

    torch.set_num_threads(args.threads)
    synth = load_synthesizer(args.checkpoint)
    manifest = load_manifest(args.data)

    def spread(split, n, offset=0.0):
        ids = tile_ids(manifest, split)
        step = (len(ids) - 1) / max(1, n)
        picks = np.unique((np.arange(min(n, len(ids))) * step + offset * step).round().astype(int))
        return [read_tile(args.data, ids[int(i)], manifest) for i in picks]

    train = cells(synth, spread("train", args.tiles), args.neighbours)
    held = cells(synth, spread(args.held_split, max(1, args.tiles // 3), 0.5 if args.held_split == "train" else 0.0),
                 args.neighbours)
    scores = r_squared(train, held)
    print(f"R² of a linear probe F_s -> band (cell means), fitted on {len(train[0])} training cells, "
          f"scored on {len(held[0])} cells of other {args.held_split} tiles{' (3 x 3 neighbourhoods)' if args.neighbours else ''}\n")
    print("| band | held-out variance | R² |")
    print("| --- | ---: | ---: |")
    for name, score, variance in zip(band_names(synth.profile.encoding), scores, held[1].var(axis=0), strict=True):
        print(f"| {name} | {variance:.4f} | {score:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
