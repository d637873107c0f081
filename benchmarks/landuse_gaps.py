"""Where the land use says a street runs: gaps between polygons, or the polygons' own edges?

In OpenStreetMap, land-use polygons are often drawn up to the street, so real street pixels lie
near a change of land use far more often than pixels do at random, and a G trained on such land
use learns to trace it (the layouts issue, item 6). If the trace were the strip of "other" a
street wide that two polygons leave between them, closing each class before encoding would remove
it; if it is the edge of a polygon with unmapped land or another class beyond, no closing can.

On training tiles with at least ``--min-mapped`` of their land use mapped, for the land use as
mapped, closed with squares of radius ``--radii`` px (each class but water dilated, then eroded;
an "other" pixel inside a closing takes that class) and reduced to the majority class of
``--cells-m`` cells: the share of street pixels within 10 m of a change of land use (the definition
of ``benchmarks/layout_realism.py``), the share of all pixels there (chance), their ratio, and how
much of the "other" land the variant fills. For the land use as mapped, the same split by the kind
of edge: "other" against a mapped class, and two mapped classes.

Usage::

    .venv/bin/python benchmarks/landuse_gaps.py --data data/world_model --tiles 600
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from functools import partial
from pathlib import Path

import numpy as np
from scipy.ndimage import binary_dilation, grey_closing, maximum_filter, minimum_filter

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from layout_realism import EDGE_REACH_M, land_use_edges  # noqa: E402

from streetlib.legend import LAND_USE, OTHER, WATER  # noqa: E402
from streetlib.tileset import TileDataset, load_manifest, spread  # noqa: E402


def closed_landuse(codes: np.ndarray, radius_px: int) -> np.ndarray:
    """Codes with "other" pixels inside a class's closing (square, side 2 r + 1) given that class."""
    size = 2 * radius_px + 1
    out = codes.copy()
    for code in sorted(LAND_USE):
        if code in (OTHER, WATER):  # water keeps its outline: a causeway is not water
            continue
        # grey_closing of a 0/1 mask is its binary closing; mode "nearest" neither grows nor erodes at the border
        filled = grey_closing((codes == code).astype(np.uint8), size=size, mode="nearest").astype(bool)
        out[filled & (out == OTHER)] = code
    return out


def cell_majority(codes: np.ndarray, cell_px: int) -> np.ndarray:
    """Codes with each ``cell_px`` square given its most common class (the lowest code on ties)."""
    h, w = codes.shape
    out = codes.copy()
    for y in range(0, h, cell_px):
        for x in range(0, w, cell_px):
            block = codes[y:y + cell_px, x:x + cell_px]
            out[y:y + cell_px, x:x + cell_px] = np.bincount(block.ravel(), minlength=len(LAND_USE)).argmax()
    return out


def edges_by_kind(codes: np.ndarray, resolution_m: float) -> dict[str, np.ndarray]:
    """Pixels within the edge reach of a change of land use, by whether "other" is one side of it."""
    reach = int(round(EDGE_REACH_M / resolution_m))
    change = maximum_filter(codes, size=3) != minimum_filter(codes, size=3)
    touches_other = minimum_filter(codes, size=3) == OTHER
    kinds = {"'other' against a class": change & touches_other, "two classes": change & ~touches_other}
    return {k: binary_dilation(e, iterations=reach) if e.any() else e for k, e in kinds.items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/world_model")
    parser.add_argument("--split", default="train")
    parser.add_argument("--tiles", type=int, default=600, help="tiles spread evenly over the split")
    parser.add_argument("--min-mapped", type=float, default=0.3, help="share of mapped land use a tile needs")
    parser.add_argument("--radii", type=int, nargs="+", default=[1, 2, 4, 6], help="closing radii, px")
    parser.add_argument("--cells-m", type=float, nargs="+", default=[20.0, 40.0], help="majority cells, m")
    args = parser.parse_args(argv)

    tiles = TileDataset(args.data, args.split, cache=False, min_landuse_mapped=args.min_mapped)
    resolution_m = float(tiles.manifest["resolution_m"])
    area_of = {t["id"]: t["area"] for t in load_manifest(args.data)["tiles"]}
    variants = {"as mapped": lambda c: c}
    for r in args.radii:
        variants[f"closed, radius {r} px ({2 * r * resolution_m:.0f} m gaps)"] = partial(closed_landuse, radius_px=r)
    for m in args.cells_m:
        variants[f"majority per {m:.0f} m cell"] = partial(cell_majority, cell_px=int(round(m / resolution_m)))
    picks = spread(range(len(tiles)), args.tiles)
    # per (variant, area): street px near an edge, street px, px near an edge, px, "other" px, "other" px changed
    sums = defaultdict(lambda: np.zeros(6))
    areas = set()
    for i in picks:
        item = tiles[int(i)]
        area = area_of[item["tile_id"]]
        areas.add(area)
        street = item["streets"].numpy() > 127
        codes = item["landuse"].numpy()
        other = codes == OTHER
        rows = {}
        for name, make in variants.items():
            changed = make(codes)
            near = land_use_edges(changed, resolution_m)
            rows[name] = [(street & near).sum(), street.sum(), near.sum(), near.size, other.sum(),
                          (other & (changed != codes)).sum()]
        for kind, near in edges_by_kind(codes, resolution_m).items():
            rows[f"as mapped, edges {kind}"] = [(street & near).sum(), street.sum(), near.sum(), near.size, 0, 0]
        for name, row in rows.items():
            sums[(name, area)] += row
            sums[(name, "all")] += row
    names = list(dict.fromkeys(name for name, _ in sums))
    print(f"{len(picks)} {args.split} tiles with >= {args.min_mapped:.0%} land use mapped ({args.data})\n")
    print("| land use | street px near an edge | all px near an edge (chance) | ratio | 'other' changed |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name in names:
        s = sums[(name, "all")]
        print(f"| {name} | {s[0] / max(s[1], 1):.2f} | {s[2] / s[3]:.2f} | {s[0] / max(s[1], 1) / max(s[2] / s[3], 1e-9):.2f} | "
              f"{s[5] / max(s[4], 1):.2f} |" if s[4] else
              f"| {name} | {s[0] / max(s[1], 1):.2f} | {s[2] / s[3]:.2f} | {s[0] / max(s[1], 1) / max(s[2] / s[3], 1e-9):.2f} | - |")
    print("\nratio (street px near an edge over chance) per area:\n")
    print("| area | " + " | ".join(names) + " |")
    print("| --- |" + " ---: |" * len(names))
    for area in sorted(areas):
        cells = []
        for name in names:
            s = sums[(name, area)]
            cells.append(f"{s[0] / max(s[1], 1) / max(s[2] / s[3], 1e-9):.2f}" if s[1] and s[2] else "-")
        print(f"| {area} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
