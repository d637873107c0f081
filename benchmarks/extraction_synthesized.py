"""Extraction on synthesized rasters, which is what `streetlib design` and the statistics read.

A model's rasters have ragged strokes of uneven width, specks and small holes, and no truth
graph. Each raster is extracted with the default method, ``method="paper"`` and skimage +
sknw (the round trip's baseline), and each graph is scored against its own raster by
``streetlib.fidelity.raster_fidelity``: the share of street pixels the graph explains when
drawn again at the stroke width (as a mean over rasters, and pooled over all street pixels:
the mean weighs a nearly empty raster, whose few pixels may all be specks, like a full one),
the share of its length off the streets, spurs and small loops per km; with the milliseconds
per tile.

Rasters: ``--samples`` layouts per tile of each model on the tiles of its test areas: the
16 that ship with a model (``streetlib.models.load_test_tiles``), or with ``--data`` the disjoint
tiles of that dataset's test split (up to ``--max-tiles``). ``--figure`` draws a few rasters
with each method's graph on them.

Usage::

    .venv/bin/python benchmarks/extraction_synthesized.py --model world --figure docs/extraction_synthesized.png
    .venv/bin/python benchmarks/extraction_synthesized.py --model world --model runs/sample/cgan/last.pt \\
        --data data/world_model --max-tiles 60
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from extraction_roundtrip import baseline_graph, baseline_raw  # noqa: E402

from streetlib.extract import extract_graph  # noqa: E402
from streetlib.fidelity import raster_fidelity  # noqa: E402

METHODS = {
    "streetlib (default)": lambda r, t: extract_graph(r, transform=t.transform, crs=t.crs),
    # how much of a model's street pixels are specks the default drops by design
    "streetlib, specks kept (min_speck_px=0)": lambda r, t: extract_graph(r, transform=t.transform, crs=t.crs, min_speck_px=0),
    'paper (method="paper")': lambda r, t: extract_graph(r, transform=t.transform, crs=t.crs, method="paper"),
    "skimage + sknw": lambda r, t: baseline_graph(baseline_raw(r), t.transform, t.crs),
}


def held_out_tiles(model: str, data: str | None, max_tiles: int):
    from streetlib.models import load_test_tiles
    from streetlib.tileset import load_manifest, read_tile, spread, tile_ids

    if data is None:
        return load_test_tiles(model if model in ("world",) else "world")
    from sample_quality import disjoint_tiles

    manifest = load_manifest(data)
    ids = disjoint_tiles(manifest, tile_ids(manifest, "test"))
    return [read_tile(data, i, manifest) for i in spread(ids, max_tiles)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", action="append", required=True, help="shipped model name or cGAN checkpoint; repeatable")
    parser.add_argument("--data", help="take the test tiles of this dataset instead of the model's bundled ones")
    parser.add_argument("--max-tiles", type=int, default=60)
    parser.add_argument("--samples", type=int, default=2)
    parser.add_argument("--figure", help="PNG (+ PDF) of four rasters with each method's graph")
    parser.add_argument("--out", help="per-raster rows as CSV")
    args = parser.parse_args(argv)

    from streetlib.synthesize import load_synthesizer

    tiles = held_out_tiles(args.model[0], args.data, args.max_tiles)
    baseline_raw(np.zeros((16, 16), np.uint8))  # numba compiles sknw once, untimed
    rows, shown = [], []
    for model in args.model:
        synth = load_synthesizer(model)
        for i, tile in enumerate(tiles):
            for k, raster in enumerate(synth.sample(tile, n=args.samples, seed=i)):
                graphs = {}
                for name, extract in METHODS.items():
                    start = time.perf_counter()
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        G = extract(raster, tile)
                    ms = 1000 * (time.perf_counter() - start)
                    graphs[name] = G
                    rows.append({"model": model, "tile": tile.id, "sample": k, "method": name, "ms": ms,
                                 **raster_fidelity(raster, G, transform=tile.transform)})
                if model == args.model[0] and k == 0 and len(shown) < 4 and (raster > 127).mean() > 0.05:
                    shown.append((tile, raster, graphs))
    table = pd.DataFrame(rows)
    if args.out:
        table.to_csv(args.out, index=False)
    print(f"{len(tiles)} tiles x {args.samples} samples per model\n")
    print("| model | method | explained share: mean over rasters | pooled by street pixel | off-street share | "
          "spurs / km | small loops / km | km per tile | ms per tile |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for (model, method), t in table.groupby(["model", "method"], sort=False):
        streets = t.dropna(subset=["explained_share"])
        pooled = (streets["explained_share"] * streets["street_px"]).sum() / streets["street_px"].sum()
        print(f"| {model} | {method} | {t['explained_share'].mean():.3f} | {pooled:.3f} | {t['off_street_share'].mean():.4f} | "
              f"{t['spurs_per_km'].mean():.2f} | {t['small_loops_per_km'].mean():.2f} | {t['length_km'].mean():.2f} | "
              f"{t['ms'].median():.1f} |")
    if args.figure and shown:
        import matplotlib.pyplot as plt

        from streetlib.plot import draw_graph, save_figure

        fig, axes = plt.subplots(len(shown), 1 + len(METHODS), figsize=(3.0 * (1 + len(METHODS)), 3.1 * len(shown)),
                                 squeeze=False)
        for row, (tile, raster, graphs) in enumerate(shown):
            rows_px, cols_px = raster.shape
            t = tile.transform
            extent = (t.c, t.c + cols_px * t.a, t.f + rows_px * t.e, t.f)
            axes[row, 0].imshow(raster, cmap="gray", extent=extent, interpolation="nearest")
            axes[row, 0].set_ylabel(tile.id, fontsize=7)
            for col, (name, G) in enumerate(graphs.items(), start=1):
                ax = axes[row, col]
                ax.imshow(raster, cmap="gray", extent=extent, interpolation="nearest", alpha=0.45)
                draw_graph(ax, G, colour="tab:red", linewidth=1.0)
                ax.set_xlim(extent[0], extent[1])
                ax.set_ylim(extent[2], extent[3])
                nodes = [n for n, d in G.degree() if d != 2]
                ax.scatter([G.nodes[n]["x"] for n in nodes], [G.nodes[n]["y"] for n in nodes], s=5, c="tab:blue", zorder=3)
                if row == 0:
                    ax.set_title(name, fontsize=8)
            for ax in axes[row]:
                ax.set_xticks([])
                ax.set_yticks([])
            if row == 0:
                axes[row, 0].set_title("synthesized raster", fontsize=8)
        fig.suptitle(f"extraction on rasters of {args.model[0]} (test tiles): graph red, vertices blue", fontsize=9)
        fig.tight_layout()
        save_figure(fig, args.figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
