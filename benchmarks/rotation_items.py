"""What rotation by any angle (``loader.any_angle``) gives the training items of a dataset.

For ``--tiles`` training tiles spread over the split, each turned by an angle drawn at random
(``--seed``): the share that the tile's stride neighbours cover (the others keep a right-angle
turn), the street share of the turned tile against the tile's own (10th, 50th and 90th
percentile over tiles with at least 2 % street), and how far two tiles' copies of one overlap
disagree in population (mean absolute difference over the tile's mean, by column of the overlap,
over pairs of side-by-side tiles with at least 100 persons/km² on average) and in streets and
land use (share of pixels that differ). Then the question that matters for training: do the turned
real tiles keep the layout statistics G is judged by? For the turned tiles, the streets the
default extraction reads from the tile as built and from the turned tile (junctions and length per
tile, median circuity, orientation entropy and the share of length along the tile's axes), and
that share per area for every tile with streets, as built.

Usage::

    .venv/bin/python benchmarks/rotation_items.py --data data/world_model --tiles 600
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from layout_realism import tile_row  # noqa: E402

from streetlib.tileset import TileDataset, rotate_context, spread  # noqa: E402

LAYOUT_KEYS = ("junctions", "length_m", "circuity", "orientation_entropy", "axis_aligned")


def layout_row(streets: np.ndarray, tile) -> tuple[float, ...]:
    """:data:`LAYOUT_KEYS` of one street raster, as layout_realism scores a tile (its land-use columns unused)."""
    row = tile_row(streets, tile)
    return tuple(row[key] for key in LAYOUT_KEYS)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", default="data/world_model")
    parser.add_argument("--tiles", type=int, default=600)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    tiles = TileDataset(args.data, "train", cache=True)
    stride = tiles.stride_px
    size = tiles.manifest["tile_size_px"]
    rng = np.random.default_rng(args.seed)
    covered, street_ratio, population_gap, streets_differ, landuse_differ = 0, [], [], [], []
    layouts = {"as built": [], "turned": []}
    axes_by_area: dict[str, list[float]] = {}
    area_of = {t["id"]: t["area"] for t in tiles.manifest["tiles"]}
    picks = spread(range(len(tiles)), args.tiles)
    for index in tqdm(picks, desc="tiles", unit="tile"):
        canvas, valid = tiles.context(index)
        turned = rotate_context(canvas, valid, size=size, angle_deg=float(rng.uniform(0, 360)), flip=False)
        tile = tiles.arrays(index)
        streets = tile.streets > 127
        if streets.any():
            built = layout_row(tile.streets, tile)
            axes_by_area.setdefault(area_of[tile.id], []).append(built[4])
        if turned is not None:
            covered += 1
            if streets.mean() >= 0.02:
                street_ratio.append((turned["streets"] > 127).mean() / streets.mean())
            if streets.any():
                layouts["as built"].append(built)
                layouts["turned"].append(layout_row(turned["streets"], tile))
        other = tiles.neighbour(index, east=1, south=0)
        if other is None:
            continue
        overlap = np.s_[:, stride:], np.s_[:, : size - stride]
        mine, theirs = tile.population[overlap[0]], other.population[overlap[1]]
        if mine.mean() >= 100:
            population_gap.append(np.abs(mine - theirs).mean(axis=0) / mine.mean())
        streets_differ.append(np.mean(tile.streets[overlap[0]] != other.streets[overlap[1]]))
        landuse_differ.append(np.mean(tile.landuse[overlap[0]] != other.landuse[overlap[1]]))

    print(f"{args.data}: {len(picks)} training tiles, stride {stride} px")
    print(f"turned by any angle (neighbours cover the turned tile): {covered / len(picks):.2f}")
    p10, p50, p90 = np.percentile(street_ratio, [10, 50, 90])
    print(f"street share turned / own ({len(street_ratio)} tiles): 10th {p10:.3f}, median {p50:.3f}, 90th {p90:.3f}")
    gap = np.mean(population_gap, axis=0)
    print(f"population, two tiles' copies of an overlap ({len(population_gap)} pairs): |difference| / mean "
          f"{gap[0]:.2f} at the overlap's west edge, {gap[len(gap) // 2]:.2f} in its middle, {gap[-1]:.2f} at its east edge")
    print(f"pixels that differ in an overlap ({len(streets_differ)} pairs): streets {np.mean(streets_differ):.4f}, "
          f"land use {np.mean(landuse_differ):.4f}")
    print(f"\n| real streets ({len(layouts['turned'])} turned tiles) | junctions | length (m) | circuity (median) | "
          "orientation entropy | length along the tile's axes |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, rows in layouts.items():
        a = np.array(rows, dtype=float)
        print(f"| {name} | {np.nanmean(a[:, 0]):.1f} | {np.nanmean(a[:, 1]):.0f} | {np.nanmedian(a[:, 2]):.3f} | "
              f"{np.nanmean(a[:, 3]):.2f} | {np.nanmean(a[:, 4]):.2f} |")
    print("\n| area | tiles with streets | length along the tile's axes, as built |\n| --- | ---: | ---: |")
    for area, shares in sorted(axes_by_area.items(), key=lambda item: -np.nanmean(item[1])):
        print(f"| {area} | {len(shares)} | {np.nanmean(shares):.2f} |")


if __name__ == "__main__":
    main()
