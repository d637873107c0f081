"""How many streets the inside of a zone holds: street share per land-use class, near its edges and deep inside.

A uniform tile of one class, the way ``benchmarks/layout_realism.py`` and
``benchmarks/condition_response.py`` test a model, shows G the inside of a zone with no edge in
sight. Real streets lie on land-use edges more often than chance (``benchmarks/landuse_gaps.py``),
so what a real zone holds inside can differ from what it holds overall, and by class: a zone of
shops and offices is often one polygon around a mall and its car park, a residential one a
polygon around blocks and their streets. On tiles of one split, for each class: the share of its
pixels that are street pixels (> 127), over all its pixels and over those at least ``D`` m from
any other class and from the tile's border (whose far side is not seen), for each ``--depths-m``;
and each class's share over residential's, the ratio the layouts issue's uniform-tile target
(commercial at least half of residential) asks of a model.

Usage::

    .venv/bin/python benchmarks/landuse_interior.py --data data/world_model --split train --tiles 3000
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.ndimage import distance_transform_edt
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from streetlib.legend import COMMERCIAL, EDUCATION, INDUSTRIAL, LAND_USE, OTHER, RESIDENTIAL  # noqa: E402
from streetlib.tileset import TileDataset, spread  # noqa: E402

CLASSES = (RESIDENTIAL, COMMERCIAL, INDUSTRIAL, EDUCATION, OTHER)


def depth_inside_m(codes: np.ndarray, code: int, resolution_m: float) -> np.ndarray:
    """Distance (m) from each pixel of class ``code`` to the nearest pixel of another class or beyond the tile's border; 0 elsewhere.

    >>> codes = np.ones((5, 5), np.uint8); codes[:, 0] = 0
    >>> depth_inside_m(codes, 1, 2.0)[2].tolist()
    [0.0, 2.0, 4.0, 4.0, 2.0]
    """
    inside = np.pad(codes == code, 1, constant_values=False)  # the border counts as another class
    return distance_transform_edt(inside)[1:-1, 1:-1] * resolution_m


def street_shares(tiles: TileDataset, picks, depths_m) -> dict[int, np.ndarray]:
    """Per class: (street px, px) at each depth, summed over the picked tiles."""
    resolution_m = float(tiles.manifest["resolution_m"])
    sums = {code: np.zeros((len(depths_m), 2)) for code in CLASSES}
    for i in tqdm(picks, desc="tiles", unit="tile"):
        tile = tiles.arrays(int(i))
        street = tile.streets > 127
        for code in CLASSES:
            mine = tile.landuse == code
            if mine.any():
                depth = depth_inside_m(tile.landuse, code, resolution_m)
                for j, d in enumerate(depths_m):
                    keep = mine & (depth >= d)
                    sums[code][j] += (street[keep].sum(), keep.sum())
    return sums


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/world_model")
    parser.add_argument("--split", default="train")
    parser.add_argument("--tiles", type=int, default=3000, help="tiles spread evenly over the split")
    parser.add_argument("--depths-m", type=float, nargs="+", default=[0.0, 30.0, 60.0, 120.0],
                        help="least distance (m) from another class and the tile's border; 0: every pixel")
    args = parser.parse_args(argv)

    tiles = TileDataset(args.data, args.split, cache=False)
    picks = spread(range(len(tiles)), args.tiles)
    sums = street_shares(tiles, picks, args.depths_m)
    share = {code: s[:, 0] / np.maximum(s[:, 1], 1) for code, s in sums.items()}
    print(f"{len(picks)} {args.split} tiles of {args.data}: street share of each class's pixels "
          f"(its pixels, millions), and over residential's\n")
    depths = [f"{d:.0f} m" if d else "every pixel" for d in args.depths_m]
    print("| class | " + " | ".join(f"{d}: share (px, M) | / residential" for d in depths) + " |")
    print("| --- |" + " ---: | ---: |" * len(depths))
    for code in CLASSES:
        cells = [f"{share[code][j]:.3f} ({sums[code][j, 1] / 1e6:.2f}) | {share[code][j] / max(share[RESIDENTIAL][j], 1e-9):.2f}"
                 for j in range(len(depths))]
        print(f"| {LAND_USE[code]} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
