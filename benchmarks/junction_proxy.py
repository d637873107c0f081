"""How well the junction term's count (streetlib.train.losses.junction_share) stands for the junctions
of the extracted street graph: on real tiles, tile by tile; for each checkpoint, its layouts' count and
junctions over the real tiles'.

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
    args = parser.parse_args(argv)

    import numpy as np
    import torch
    from scipy.stats import pearsonr, spearmanr
    from validate_checkpoints import load_as_asked, scored_tiles

    from streetlib.quality import STREET_THRESHOLD, raster_scores
    from streetlib.train.losses import junction_share

    torch.set_num_threads(args.threads)
    radii = args.radius_px or [5, 4, 6]
    tiles, real_rows, _ = scored_tiles(args.data, args.split, args.tiles, 0)
    junctions = np.array([r["intersection_count"] for r in real_rows])

    def counts(rasters: list[np.ndarray], radius_px: int) -> np.ndarray:
        street = torch.tensor(np.stack(rasters)[:, None] > STREET_THRESHOLD, dtype=torch.float32)
        return junction_share(street, radius_px).numpy()

    real_rasters = [t.streets for t in tiles]
    print(f"{len(tiles)} tiles of {args.split} in {args.data}; real junctions per tile {junctions.mean():.1f}\n")
    print("| rays (px) | Pearson | Spearman | junction share, mean | junction pixels per junction |")
    print("| ---: | ---: | ---: | ---: | ---: |")
    real_shares = {radius: counts(real_rasters, radius) for radius in radii}
    for radius, share in real_shares.items():
        per_junction = share.sum() * tiles[0].streets.size / max(junctions.sum(), 1)
        print(f"| {radius} | {pearsonr(share, junctions)[0]:.3f} | {spearmanr(share, junctions)[0]:.3f} | "
              f"{share.mean():.4f} | {per_junction:.0f} |")
    if args.checkpoint:
        real_street = np.mean([r["street_pixel_share"] for r in real_rows])
        real_share = real_shares[radii[0]].sum()
        print(f"\n| checkpoint | junctions / real | junction share / real (rays of {radii[0]} px) | street share / real |")
        print("| --- | ---: | ---: | ---: |")
        for path in args.checkpoint:
            synth = load_as_asked(path, None)
            drawn = [synth.sample(t, n=1, seed=i)[0] for i, t in enumerate(tiles)]
            rows = [raster_scores(r, t, seed=i) for i, (r, t) in enumerate(zip(drawn, tiles))]
            drawn_junctions = sum(r["intersection_count"] for r in rows)
            street = np.mean([r["street_pixel_share"] for r in rows]) / real_street
            print(f"| {path} | {drawn_junctions / junctions.sum():.2f} | {counts(drawn, radii[0]).sum() / real_share:.2f} | {street:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
