"""Where a model's streets on water lie: along the shore, or out on the water, and do they cross it?

The shipped model puts 2.4x the real share of its street on water on the test areas (RESULTS, "On
the test areas"). Whether that is a street drawn a few metres off a coastline (the land-use edge and
the road offset by a pixel or two, harmless to a designer) or a street across open water decides
what a fix would be. Per split, over the tiles that overlap no other and hold water, street pixels
(> 127) on water (land use ``WATER``) binned by their distance to the nearest pixel that is not
water (``scipy.ndimage.distance_transform_edt``: within 10 m, 10-30 m, beyond 30 m), as a share of
all street pixels, for the real tiles and for each model's samples; and the share of the street
pixels on water that lie in a connected piece of street-on-water touching land street on two or
different pieces of land street or two banks that the water parts (a crossing: a bridge or a
causeway), the rest being spurs and strokes along one shore.

Usage::

    .venv/bin/python benchmarks/water_streets.py --checkpoint world --data data/world_model --split test
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

#: distance bins from the shore, metres (upper edges)
SHORE_BINS_M = (10.0, 30.0, np.inf)


def water_profile(streets: np.ndarray, landuse: np.ndarray, resolution_m: float) -> dict[str, float]:
    """Street pixel counts on one tile: all, on water by distance to the shore, and on water in crossings.

    ``streets``: uint8 (H, W), > 127 street; ``landuse``: uint8 codes. Counts, so that tiles pool.

    >>> landuse = np.zeros((20, 20), np.uint8); landuse[:, 8:12] = 8  # a river 20 m wide
    >>> streets = np.zeros((20, 20), np.uint8); streets[10, :] = 255  # a bridge over it
    >>> p = water_profile(streets, landuse, 5.0)
    >>> p["street"], p["on water"], p["crossing"]
    (20.0, 4.0, 4.0)
    """
    from scipy.ndimage import binary_dilation, distance_transform_edt, label

    from streetlib.legend import WATER

    street = streets > 127
    water = landuse == WATER
    on_water = street & water
    out = {"street": float(street.sum()), "on water": float(on_water.sum())}
    shore_m = distance_transform_edt(water) * resolution_m
    low = 0.0
    for high in SHORE_BINS_M:
        out[f"{low:g}-{high:g} m"] = float((on_water & (shore_m > low) & (shore_m <= high)).sum())
        low = high
    pieces, n = label(on_water, structure=np.ones((3, 3)))
    land_street, _ = label(street & ~water, structure=np.ones((3, 3)))
    banks, _ = label(~water, structure=np.ones((3, 3)))
    crossing = 0.0
    for k in range(1, n + 1):
        piece = pieces == k
        rim = binary_dilation(piece, structure=np.ones((3, 3))) & ~piece
        # a crossing joins two pieces of land street, or reaches two banks that water parts
        if len(np.unique(land_street[rim & (land_street > 0)])) >= 2 or len(np.unique(banks[rim & (banks > 0)])) >= 2:
            crossing += float(piece.sum())
    out["crossing"] = crossing
    return out


def pooled(profiles: list[dict[str, float]]) -> dict[str, float]:
    """Shares of all street pixels (and of the on-water ones for ``crossing``) over pooled tiles."""
    total = {k: sum(p[k] for p in profiles) for k in profiles[0]}
    street = max(total["street"], 1.0)
    out = {k: total[k] / street for k in total if k not in ("street", "crossing")}
    out["crossing"] = total["crossing"] / total["on water"] if total["on water"] else float("nan")
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", action="append", required=True, help="a shipped model name or a checkpoint")
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--samples", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args(argv)

    import torch
    from sample_quality import disjoint_tiles
    from tqdm.auto import tqdm

    from streetlib.legend import WATER
    from streetlib.synthesize import load_synthesizer
    from streetlib.tileset import load_manifest, read_tile, tile_ids

    torch.set_num_threads(args.threads)
    manifest = load_manifest(args.data)
    resolution_m = float(manifest["resolution_m"])
    tiles = [read_tile(args.data, i, manifest) for i in disjoint_tiles(manifest, tile_ids(manifest, args.split))]
    tiles = [t for t in tiles if (t.landuse == WATER).any()]
    rows = {"real": pooled([water_profile(t.streets, t.landuse, resolution_m) for t in tiles])}
    for checkpoint in args.checkpoint:
        synth = load_synthesizer(checkpoint)
        profiles = []
        for i, tile in enumerate(tqdm(tiles, desc=str(checkpoint), unit="tile", leave=False)):
            for sample in synth.sample(tile, n=args.samples, seed=args.seed + i):
                profiles.append(water_profile(sample, tile.landuse, resolution_m))
        rows[str(checkpoint)] = pooled(profiles)
    keys = [k for k in rows["real"] if k != "crossing"]
    print(f"{len(tiles)} tiles of {args.split} with water that overlap no other; {args.samples} samples each, "
          "told nothing; shares of all street pixels, the last column of those on water\n")
    print("| layouts | " + " | ".join(f"{k}" for k in keys) + " | on water, in crossings |")
    print("| --- | " + " | ".join("---:" for _ in keys) + " | ---: |")
    for name, row in rows.items():
        print(f"| {name} | " + " | ".join(f"{row[k]:.4f}" for k in keys) + f" | {row['crossing']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
