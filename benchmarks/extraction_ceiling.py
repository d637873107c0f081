"""How well can any extraction score on the round-trip tiles? An oracle's intersection F1.

The round trip (``benchmarks/extraction_roundtrip.py``) scores an extracted
graph against the OSM centre lines. At 5 m/px with 3 px strokes, true
intersections closer than a stroke apart fuse into one blob of street pixels:
no extraction can tell them apart. This oracle knows the truth exactly but is
held to that resolution: it clusters the true intersections (single linkage,
``--merge-m``, default one stroke, 15 m) and puts one intersection at each
cluster's centroid. Its F1 against the truth, with the round trip's one-to-one
matching, is an optimistic ceiling (it ignores the other things a stroke
hides: dead ends that touch a street, parallel streets that fuse).

It also reports the share of true street length that a stroke holds once
(:func:`held_once_share`: dual carriageways, slip roads, parallel service
streets), the part of the length error no extraction recovers, and sorts the
true intersections the default extraction misses by what is around them.

    .venv/bin/python benchmarks/extraction_ceiling.py [--quick]
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter

import numpy as np
from extraction_roundtrip import benchmark_tiles, held_once_share, merged_centroids
from scipy.spatial import cKDTree

from streetlib.fidelity import match_points, node_xy, point_scores

MISS_REASONS = (
    "within 20 m of the tile border",
    "another true intersection < 15 m away (one blob)",
    "another true intersection 15-25 m away",
    "an extracted intersection 20-30 m away",
    "other",
)


def missed_reasons(tile) -> Counter:
    """Why the default extraction misses true intersections (one-to-one matching within 20 m)."""
    from streetlib.extract import extract_graph

    G = extract_graph(tile.image, transform=tile.transform, crs=tile.crs)
    true_xy, pred_xy = node_xy(tile.truth, "intersection"), node_xy(G, "intersection")
    counts = Counter(matched=0)
    if not len(true_xy):
        return counts
    matched = set(match_points(true_xy, pred_xy, 20.0)[0])
    nearest_pred = cKDTree(pred_xy).query(true_xy)[0] if len(pred_xy) else np.full(len(true_xy), np.inf)
    nearest_true = cKDTree(true_xy).query(true_xy, k=2)[0][:, 1] if len(true_xy) > 1 else np.full(len(true_xy), np.inf)
    minx, miny, maxx, maxy = tile.bounds
    for i, (x, y) in enumerate(true_xy):
        if i in matched:
            counts["matched"] += 1
        elif min(x - minx, maxx - x, y - miny, maxy - y) < 20.0:
            counts[MISS_REASONS[0]] += 1
        elif nearest_true[i] < 15.0:
            counts[MISS_REASONS[1]] += 1
        elif nearest_true[i] < 25.0:
            counts[MISS_REASONS[2]] += 1
        elif nearest_pred[i] < 30.0:
            counts[MISS_REASONS[3]] += 1
        else:
            counts[MISS_REASONS[4]] += 1
    return counts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="three shared cities, two tiles each")
    parser.add_argument("--merge-m", type=float, default=15.0, help="merge true intersections closer than this")
    parser.add_argument("--max-per-city", type=int, default=6)
    args = parser.parse_args(argv)
    tiles = benchmark_tiles(args.quick, args.max_per_city)
    rows, reasons = [], Counter()
    for tile in tiles:
        reasons += missed_reasons(tile)
        true_xy = node_xy(tile.truth, "intersection")
        oracle = merged_centroids(true_xy, args.merge_m)
        rows.append((point_scores(true_xy, oracle, 10.0)["f1"], point_scores(true_xy, oracle, 20.0)["f1"],
                     held_once_share(tile.truth, 15.0)))
    f10, f20, hidden = np.array(rows).T
    print(f"{len(tiles)} tiles; oracle merging true intersections closer than {args.merge_m:g} m: "
          f"intersection F1@10 m {f10.mean():.3f}, F1@20 m {f20.mean():.3f} (means over tiles); "
          f"true length a stroke holds once (within 15 m of a longer true street it does not meet): "
          f"{hidden.mean():.1%} (mean over tiles)")
    total = sum(reasons.values())
    print(f"\ntrue intersections the default extraction matches within 20 m, and why it misses the others "
          f"({total} true intersections, all tiles):")
    for reason in ("matched", *MISS_REASONS):
        print(f"- {reason}: {reasons[reason] / total:.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
