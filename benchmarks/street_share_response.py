"""How a model trained with ``generator.street_share_input`` follows the street share it is asked for.

Each checkpoint draws one layout of each of ``--tiles`` tiles of ``--split`` (spread evenly, the
validation's seeds: ``--seed`` + index) asked nothing, and asked each share of ``--shares``; the
table gives the street share drawn (pixels above the scoring threshold) per area, asked against drawn, and, asked each
tile's own real share, G's soft share (the mean of its output on a 0-1 scale, what the amount term holds)
and the rank correlation of drawn with real over the tiles. ``--sheet`` draws
the tile nearest each of the two largest areas' median real share, at every share asked (PNG and
PDF).

Usage::

    .venv/bin/python benchmarks/street_share_response.py --data data/world_model \
        --checkpoint runs/scratch_structure_zpk/cgan/snapshots/step_004000.pt --sheet docs/street_share_response.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def drawn_shares(synth, tile, seed: int, share: float | None) -> tuple[float, float]:
    """(thresholded, soft) street share of one layout: the share of its pixels scored as street, and
    the mean of G's output on a 0-1 scale, which the amount term holds; they differ where G's
    strokes or background are grey."""
    from streetlib.encoding import target_to_streets
    from streetlib.quality import STREET_THRESHOLD

    raw = synth.generate(tile, n=1, seed=seed, street_share=share)
    thresholded = (target_to_streets(raw.unsqueeze(1))[0] > STREET_THRESHOLD).mean()
    return float(thresholded), float(((raw[0] + 1) / 2).mean())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", action="append", required=True)
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--tiles", type=int, default=160)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--shares", type=float, nargs="+", default=[0.05, 0.1, 0.15, 0.2, 0.3])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--sheet", metavar="PNG", help="a figure (PNG and PDF) of two tiles at every share asked")
    args = parser.parse_args(argv)

    import numpy as np
    import torch
    from scipy.stats import spearmanr
    from tqdm import tqdm
    from validate_checkpoints import areas_by_size, label

    from streetlib.plot import plot_sample_rows, save_figure
    from streetlib.quality import STREET_THRESHOLD
    from streetlib.synthesize import load_synthesizer
    from streetlib.tileset import load_manifest, read_tile, spread, tile_areas, tile_ids

    torch.set_num_threads(args.threads)
    manifest = load_manifest(args.data)
    chosen = spread(tile_ids(manifest, args.split), args.tiles)
    tiles = [read_tile(args.data, i, manifest) for i in chosen]
    areas = np.array(tile_areas(manifest, chosen))
    real = np.array([np.mean(t.streets > STREET_THRESHOLD) for t in tiles])
    names = areas_by_size(list(areas))
    print(f"{len(tiles)} tiles of {args.split} in {args.data}; street share per tile (mean), one layout per tile\n")
    print("| checkpoint | asked | " + " | ".join(f"{a} ({np.sum(areas == a)})" for a in names) + " | all |")
    print("| --- | --- |" + " ---: |" * (len(names) + 1))
    print("| real | | " + " | ".join(f"{real[areas == a].mean():.3f}" for a in names) + f" | {real.mean():.3f} |")
    for path in args.checkpoint:
        synth = load_synthesizer(path)
        asks = [("nothing", None)] + [(f"{s:g}", s) for s in args.shares]
        per_tile = {name: [share] * len(tiles) for name, share in asks} | {"own": [float(r) for r in real]}
        both = {name: np.array([drawn_shares(synth, t, args.seed + i, s) for i, (t, s) in enumerate(zip(tiles, shares))])
                for name, shares in tqdm(per_tile.items(), desc=Path(path).name, unit="share")}
        drawn = {name: values[:, 0] for name, values in both.items()} | {"own, soft": both["own"][:, 1]}
        for name, values in drawn.items():
            asked = {"own": "each tile's own real share", "own, soft": "the same, G's soft share"}.get(name, name)
            print(f"| {label(path)} | {asked} | " + " | ".join(f"{values[areas == a].mean():.3f}" for a in names)
                  + f" | {values.mean():.3f} |")
        rho_own, rho_nothing = spearmanr(drawn["own"], real)[0], spearmanr(drawn["nothing"], real)[0]
        print(f"\n{label(path)}: rank correlation of drawn with real share over the tiles, asked each tile's own "
              f"{rho_own:.2f}, asked nothing {rho_nothing:.2f}\n")
        if args.sheet:
            sheet = []
            for area in names[:2]:
                members = np.flatnonzero(areas == area)
                i = int(members[np.argmin(np.abs(real[members] - np.median(real[members])))])
                samples = [synth.sample(tiles[i], n=1, seed=args.seed + i, street_share=s)[0] for _, s in asks]
                sheet.append({"label": f"{area} (real share {real[i]:.2f})", "landuse": tiles[i].landuse,
                              "real": tiles[i].streets, "samples": np.stack(samples)})
            fig = plot_sample_rows(sheet, max_samples=len(asks), titles=[f"asked {n}" for n, _ in asks])
            print("sheet: " + ", ".join(str(p) for p in save_figure(fig, args.sheet)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
