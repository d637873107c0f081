"""How well the junction term's count (streetlib.train.losses.junction_share) stands for the junctions
of the extracted street graph, or with ``--count dead-ends`` how the count of ends along the same rays
(streetlib.train.losses.dead_end_share) goes with the graph's dead ends and its largest piece: on real
tiles, tile by tile; for each checkpoint, its layouts' count and graph statistics over the real tiles'.

    .venv/bin/python benchmarks/junction_proxy.py --data data/world_model --split train --tiles 200 \
        --checkpoint world --checkpoint runs/bench/cand_zs_seed3_24000.pt
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--tiles", type=int, default=160)
    parser.add_argument("--radius-px", type=int, action="append", help="ray lengths to compare (default 5, 4, 6)")
    parser.add_argument("--checkpoint", action="append", default=[], help="a model to measure at the first radius")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--count", choices=("junctions", "dead-ends"), default="junctions")
    parser.add_argument("--street-share", choices=("none", "area"), default="none",
                        help="what a share-input checkpoint is told (validate_checkpoints.py's --street-share)")
    args = parser.parse_args(argv)

    import numpy as np
    import torch
    from scipy.stats import pearsonr, spearmanr
    from validate_checkpoints import AskedShare, asked_shares, load_as_asked, scored_tiles

    from streetlib.quality import STREET_THRESHOLD, raster_scores
    from streetlib.train.losses import dead_end_share, junction_share

    torch.set_num_threads(args.threads)
    radii = args.radius_px or [5, 4, 6]
    tiles, real_rows, areas = scored_tiles(args.data, args.split, args.tiles, 0)
    share_of = junction_share if args.count == "junctions" else dead_end_share
    label = "junction" if args.count == "junctions" else "dead-end"
    # what the count stands for in the extracted graph: junctions; or the share of its nodes that are dead
    # ends (degree 1; validate_checkpoints.py's "dead ends / real") and the share of the street length in the
    # largest piece, which breaking a street into pieces lowers
    if args.count == "junctions":
        graph = {"junctions": lambda r: r["intersection_count"]}
    else:
        graph = {"dead-end share of nodes": lambda r: r["dead_end_share"],
                 "largest piece": lambda r: r["largest_component_length_share"]}

    def counts(rasters: list[np.ndarray], radius_px: int, **options) -> np.ndarray:
        street = torch.tensor(np.stack(rasters)[:, None] > STREET_THRESHOLD, dtype=torch.float32)
        return share_of(street, radius_px, **options).numpy()

    # dead ends also counted inside the tile alone: a street that leaves the tile runs on beyond it
    inside = {"border_ends": False} if args.count == "dead-ends" else None

    def column(rows, name) -> np.ndarray:
        return np.array([graph[name](r) for r in rows], dtype=float)

    real_rasters = [t.streets for t in tiles]
    first = next(iter(graph))
    print(f"{len(tiles)} tiles of {args.split} in {args.data}; real {first} per tile {np.nanmean(column(real_rows, first)):.1f}\n")
    per_junction = args.count == "junctions"  # the pixels one junction holds, as "A junction term" reports
    print("| rays (px) | " + " | ".join(f"Pearson, Spearman with {name}" for name in graph) + f" | {label} share, mean |"
          + (" junction pixels per junction |" if per_junction else ""))
    print("| ---: | " + " | ".join("---:" for _ in graph) + " | ---: |" + (" ---: |" if per_junction else ""))
    real_shares = {radius: counts(real_rasters, radius) for radius in radii}
    for radius, share in real_shares.items():
        cells = []
        for name in graph:
            values = column(real_rows, name)
            kept = np.isfinite(values)
            cells.append(f"{pearsonr(share[kept], values[kept])[0]:.3f}, {spearmanr(share[kept], values[kept])[0]:.3f}")
        cells.append(f"{share.mean():.4f}")
        if per_junction:
            cells.append(f"{share.sum() * tiles[0].streets.size / max(column(real_rows, first).sum(), 1):.0f}")
        print(f"| {radius} | " + " | ".join(cells) + " |")
    if args.checkpoint:
        real_street = np.mean([r["street_pixel_share"] for r in real_rows])
        real_share = real_shares[radii[0]].sum()
        real_inside = counts(real_rasters, radii[0], **inside).sum() if inside else None
        shares = None if args.street_share == "none" else asked_shares(tiles, areas, args.street_share)
        heads = ["junctions / real"] if args.count == "junctions" else [f"{name}: drawn (real)" for name in graph]
        print(f"\nasked {args.street_share}\n\n| checkpoint | " + " | ".join(heads)
              + f" | {label} share / real (rays of {radii[0]} px)" + (" | inside the tile / real" if inside else "")
              + " | street share / real |")
        print("| --- | " + " | ".join("---:" for _ in graph) + " | ---: |" + (" ---: |" if inside else "") + " ---: |")
        for path in args.checkpoint:
            synth = load_as_asked(path, None)
            synth = AskedShare(synth, shares) if shares is not None else synth
            drawn = [synth.sample(t, n=1, seed=i)[0] for i, t in enumerate(tiles)]
            rows = [raster_scores(r, t, seed=i) for i, (r, t) in enumerate(zip(drawn, tiles))]
            # for junctions the totals' ratio, as in "A junction term"; for dead ends and pieces per tile means
            if args.count == "junctions":
                cells = [f"{column(rows, first).sum() / column(real_rows, first).sum():.2f}"]
            else:
                cells = [f"{np.nanmean(column(rows, name)):.2f} ({np.nanmean(column(real_rows, name)):.2f})" for name in graph]
            street = np.mean([r["street_pixel_share"] for r in rows]) / real_street
            cells.append(f"{counts(drawn, radii[0]).sum() / real_share:.2f}")
            if inside:
                cells.append(f"{counts(drawn, radii[0], **inside).sum() / real_inside:.2f}")
            print(f"| {path} | " + " | ".join(cells) + f" | {street:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
