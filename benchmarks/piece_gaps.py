"""How far the pieces of a layout lie from its largest piece, area by area, on the real tiles and on each
checkpoint's layouts; and what the bridge term's paths (streetlib.train.losses.bridge_mask) would join, and
how many of their pixels lie on water.

    .venv/bin/python benchmarks/piece_gaps.py --data data/world_model --tiles 160 --street-share area \
        --checkpoint training/scratch_structure_zpkjt_resume.pt

Pieces are the 8-connected pieces of the thresholded raster, shares are of street pixels. "gap" is the
straight distance (px) from a piece to the largest piece; pieces under 20 px are left out, as the term
leaves them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

GAPS_PX = (3, 6, 12)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--tiles", type=int, default=160)
    parser.add_argument("--checkpoint", action="append", default=[])
    parser.add_argument("--street-share", choices=("none", "area"), default="none",
                        help="what a share-input checkpoint is told (validate_checkpoints.py's --street-share)")
    parser.add_argument("--reach-px", type=float, default=12.0, help="the bridge term's reach")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args(argv)

    import numpy as np
    import torch
    from scipy import ndimage
    from validate_checkpoints import AskedShare, asked_shares, load_as_asked, scored_tiles

    from streetlib import legend
    from streetlib.quality import STREET_THRESHOLD
    from streetlib.train.losses import bridge_mask, largest_piece_share, street_pieces

    torch.set_num_threads(args.threads)
    tiles, _, areas = scored_tiles(args.data, args.split, args.tiles, 0)
    real_shares = [largest_piece_share(t.streets > STREET_THRESHOLD) for t in tiles]

    def largest_share(street: np.ndarray) -> float:  # a tile without street has no largest piece to report
        return largest_piece_share(street) if street.any() else np.nan

    def row(name: str, rasters: list[np.ndarray]) -> None:
        for area in sorted(set(areas)):
            outside, near, shares, joined, bridge_px, wet_px = 0.0, np.zeros(len(GAPS_PX)), [], [], [], 0
            for raster, real_share, a, tile in zip(rasters, real_shares, areas, tiles):
                if a != area:
                    continue
                street = raster > STREET_THRESHOLD
                labels, sizes = street_pieces(street)
                shares.append(sizes.max() / sizes.sum() if sizes.size else np.nan)
                bridge = bridge_mask(raster / 255.0, args.reach_px, real_piece_share=real_share)
                joined.append(largest_share(street | bridge))
                bridge_px.append(bridge.sum())
                wet_px += (bridge & (tile.landuse == legend.WATER)).sum()
                if sizes.size < 2:
                    continue
                largest = int(np.argmax(sizes)) + 1
                gap = ndimage.distance_transform_edt(labels != largest)
                for piece in np.flatnonzero(sizes >= 20) + 1:
                    if piece != largest:
                        share = sizes[piece - 1] / sizes.sum()
                        outside += share
                        near += share * (gap[labels == piece].min() <= np.array(GAPS_PX))
            n = areas.count(area)
            cells = [f"{outside / n:.3f}"] + [f"{v / outside:.2f}" if outside else "-" for v in near]
            wet = f"{wet_px / sum(bridge_px):.3f}" if sum(bridge_px) else "-"
            print(f"| {name} | {area} | " + " | ".join(cells) + f" | {np.nanmedian(shares):.2f} | "
                  f"{np.nanmedian(joined):.2f} | {np.mean(bridge_px):.1f} | {wet} |")

    print(f"{len(tiles)} tiles of {args.split}; asked {args.street_share}; bridges of at most {args.reach_px:g} px\n")
    print("| layouts | area | street outside the largest piece, per tile | of it within " +
          " | within ".join(f"{g} px" for g in GAPS_PX) + " | largest piece, median | with the bridges | bridge px per tile | of them on water |")
    print("| --- | --- | " + " | ".join("---:" for _ in range(len(GAPS_PX) + 5)) + " |")
    row("real", [t.streets for t in tiles])
    shares = None if args.street_share == "none" else asked_shares(tiles, areas, args.street_share)
    for path in args.checkpoint:
        synth = load_as_asked(path, None)
        synth = AskedShare(synth, shares) if shares is not None else synth
        row(path, [synth.sample(t, n=1, seed=i)[0] for i, t in enumerate(tiles)])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
