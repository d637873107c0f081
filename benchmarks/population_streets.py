"""Does population reach the streets on real tiles? Street share of residential land by population density.

On uniform tiles every model draws about as many streets on dense housing as on sparse
(`layout_realism.py`'s "dense / sparse", 8,000 against 200 persons/km²), although F_s carries
population (`feature_probe.py`). This asks the two questions behind that: how strongly do the
training data themselves tie street density to population on residential land (what G could learn),
and does a model follow population inside real tiles, where a uniform tile is out of distribution?

Residential pixels are put in population-density bins (persons/km²: below 500, 500-2,000,
2,000-5,000, 5,000 and more); the table gives, per bin, the residential pixels and the share of them
that are street pixels (> 127), real and for each ``--checkpoint`` (``--samples`` layouts per tile at
the rate G was trained with, seeds from 0). "dense / sparse" is the top bin's share over the bottom
bin's, pooled over the tiles' pixels, and its median over the areas with at least ``--min-px``
residential pixels in both bins (pooling mixes cities whose streets differ for other reasons). With
``--by-area`` the shares per bin of each area follow. ``--population-scale F``
adds, per checkpoint, the layouts G draws when it sees each tile's population multiplied by F and
the same land use, binned by the tile's own density: a G that reads population draws more streets
at F > 1 in every bin; one that reads only what goes with population in real cities (the land-use
and building pattern) draws the same. ``--erase-landuse`` adds, per checkpoint, the layouts G draws
when it sees each tile's land use erased but water and parkland
(:func:`streetlib.train.data.erase_landuse`, as training's ``loader.landuse_dropout`` does), at each
population scale, binned on the real residential pixels: whether population places the streets
where land use is unknown, as in most of the test cities.

Usage::

    .venv/bin/python benchmarks/population_streets.py --data data/world_model --split train --tiles 3000
    .venv/bin/python benchmarks/population_streets.py --data data/world_model --split val --tiles 160 \\
        --checkpoint world --checkpoint runs/scratch_structure/cgan/snapshots/step_012000.pt
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from streetlib.legend import RESIDENTIAL  # noqa: E402
from streetlib.quality import STREET_THRESHOLD  # noqa: E402

#: bin edges, persons/km²
DENSITY_EDGES = (0.0, 500.0, 2000.0, 5000.0, np.inf)
N_BINS = len(DENSITY_EDGES) - 1


def bin_labels() -> list[str]:
    """Readable names of the density bins."""
    edges = DENSITY_EDGES
    return [f"< {edges[1]:,.0f}"] + [f"{a:,.0f}-{b:,.0f}" for a, b in zip(edges[1:-2], edges[2:-1])] + [f">= {edges[-2]:,.0f}"]


def residential_street_counts(streets: np.ndarray, landuse: np.ndarray, population: np.ndarray) -> np.ndarray:
    """Per density bin: (residential pixels, street pixels among them), shape (bins, 2), int64.

    ``streets``: uint8 (H, W), street where > ``STREET_THRESHOLD``; ``landuse``: uint8 codes; ``population``:
    float32 persons/km² on the same grid.

    >>> streets = np.array([[255, 0], [0, 0]], np.uint8)
    >>> codes = np.full((2, 2), RESIDENTIAL, np.uint8)
    >>> residential_street_counts(streets, codes, np.array([[100.0, 100.0], [9000.0, 9000.0]], np.float32)).tolist()
    [[2, 1], [0, 0], [0, 0], [2, 0]]
    """
    residential = landuse == RESIDENTIAL
    which = np.digitize(population[residential], DENSITY_EDGES[1:-1])
    pixels = np.bincount(which, minlength=N_BINS)
    street = np.bincount(which, weights=streets[residential] > STREET_THRESHOLD, minlength=N_BINS)
    return np.stack([pixels, street], axis=1).astype(np.int64)


def _per_area() -> defaultdict[str, np.ndarray]:
    """Counts of :func:`residential_street_counts` summed per area, zero where an area has none yet."""
    return defaultdict(lambda: np.zeros((N_BINS, 2), np.int64))


def shares(counts: np.ndarray) -> np.ndarray:
    """Street share per bin (nan where a bin has no residential pixel)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts[:, 0] > 0, counts[:, 1] / counts[:, 0], np.nan)


def dense_over_sparse(by_area: dict[str, np.ndarray], min_px: int) -> tuple[float, float, int]:
    """Top bin's share over the bottom bin's: pooled, median over qualifying areas, how many areas qualify."""
    pooled = shares(sum(by_area.values()))
    ratios = [s[-1] / s[0] for c in by_area.values() if c[0, 0] >= min_px and c[-1, 0] >= min_px
              and (s := shares(c))[0] > 0]
    return float(pooled[-1] / pooled[0]), float(np.median(ratios)) if ratios else float("nan"), len(ratios)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="train")
    parser.add_argument("--tiles", type=int, default=3000, help="tiles spread evenly over the split")
    parser.add_argument("--checkpoint", action="append", default=[],
                        help="a shipped model name (world) or a cGAN checkpoint; repeat to compare")
    parser.add_argument("--samples", type=int, default=2)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--min-px", type=int, default=5000, help="residential pixels an area needs in both extreme bins")
    parser.add_argument("--by-area", action="store_true")
    parser.add_argument("--population-scale", type=float, nargs="*", default=[],
                        help="also sample each checkpoint with the population multiplied by these factors")
    parser.add_argument("--erase-landuse", action="store_true",
                        help="also sample each checkpoint with the land use erased but water and parkland")
    args = parser.parse_args(argv)

    import torch
    from tqdm.auto import tqdm

    from streetlib.synthesize import load_synthesizer
    from streetlib.tileset import load_manifest, read_tile, spread, tile_ids
    from streetlib.train.data import erase_landuse

    torch.set_num_threads(args.threads)
    manifest = load_manifest(args.data)
    area_of = {t["id"]: t["area"] for t in manifest["tiles"]}
    counts: dict[str, defaultdict[str, np.ndarray]] = {"real": _per_area()}
    tiles, n_tiles = [], 0  # tiles kept only when a model samples them: the training split is ~2 GB of bands
    for tile_id in tqdm(spread(tile_ids(manifest, args.split), args.tiles), desc="reading", unit="tile", leave=False):
        tile = read_tile(args.data, tile_id, manifest)
        if not (tile.landuse == RESIDENTIAL).any():
            continue
        n_tiles += 1
        counts["real"][area_of[tile.id]] += residential_street_counts(tile.streets, tile.landuse, tile.population)
        if args.checkpoint:
            tiles.append(tile)
    names = []
    variants = [(scale, erased) for erased in ((False, True) if args.erase_landuse else (False,))
                for scale in [1.0, *args.population_scale]]
    # erased once per tile, not per checkpoint and scale: erasing reads the tile's own population
    erased_landuse = [erase_landuse(t.landuse, t.population) for t in tiles] if args.erase_landuse else []
    for checkpoint in args.checkpoint:
        synth = load_synthesizer(checkpoint)
        for scale, erased in variants:
            name = checkpoint + (", land use erased" if erased else "") + (f", population x {scale:g}" if scale != 1.0 else "")
            names.append(name)
            by_area = counts[name] = _per_area()
            for i, tile in enumerate(tqdm(tiles, desc=Path(name).name, unit="tile", leave=False)):
                seen = dataclasses.replace(tile, population=tile.population * np.float32(scale))
                if erased:
                    seen = dataclasses.replace(seen, landuse=erased_landuse[i])
                for raster in synth.sample(seen, n=args.samples, seed=i):
                    by_area[area_of[tile.id]] += residential_street_counts(raster, tile.landuse, tile.population)

    labels = bin_labels()
    pooled_px = sum(counts["real"].values())[:, 0]
    print(f"{n_tiles} {args.split} tiles with residential land ({args.data}, {len(counts['real'])} areas)\n")
    print("| streets | " + " | ".join(f"{b} /km² ({px:,} px)" for b, px in zip(labels, pooled_px))
          + " | dense / sparse, pooled | dense / sparse, median over areas |")
    print("| --- |" + " ---: |" * (N_BINS + 2))
    for name, by_area in counts.items():
        pooled, median, n_areas = dense_over_sparse(by_area, args.min_px)
        row = " | ".join(f"{s:.3f}" for s in shares(sum(by_area.values())))
        print(f"| {name} | {row} | {pooled:.2f} | {median:.2f} ({n_areas} areas) |")
    if args.by_area:
        print("\n| area | streets | " + " | ".join(labels) + " |")
        print("| --- | --- |" + " ---: |" * N_BINS)
        for area, c in sorted(counts["real"].items()):
            print(f"| {area} | real | " + " | ".join(f"{s:.3f} ({px:,} px)" for s, px in zip(shares(c), c[:, 0])) + " |")
            for name in names:
                print(f"| | {name} | " + " | ".join(f"{s:.3f}" for s in shares(counts[name][area])) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
