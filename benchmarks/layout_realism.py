"""Do a model's layouts look like a city? Blocks, junctions, shape and variety against the real tiles.

The five statistics of the paper do not see shape: round loops packed side by side score close to
a grid of blocks. This benchmark adds what the layouts issue asks of a model, per checkpoint, on
tiles of one split that overlap no other (``--split val`` for choosing; ``test`` only for the
shipped model's card):

- junctions (intersections), street length and city blocks (faces of at least 0.4 ha,
  :data:`streetlib.metrics.CITY_BLOCK_AREA_M2`) per tile, each as a ratio of the real tiles' mean;
- street density on residential land (km per km², pooled over the tiles) as a ratio of the real;
- median circuity per tile (:func:`streetlib.metrics.circuity`; loops raise it), mean
  orientation entropy (nats) and the mean share of street length along the tile's axes (within
  5°, :func:`streetlib.metrics.axis_aligned_share`; 0.11 for bearings spread evenly), beside the
  real values;
- sample-to-sample agreement: IoU with 1 px tolerance (:func:`streetlib.quality.street_agreement`)
  between two samples of one tile (lower is more varied), and in brackets its chance level: the
  same with the second sample turned by 180°, which keeps how much street there is and of what
  kind (a grid stays a grid along the same axes) but not where it lies. Dense layouts agree more
  by chance, so a value near its chance level says the samples differ as much as such layouts can.
  On real tiles the turn also moves the streets off the conditions that place them, so there the
  chance level is a floor, not a target; on uniform land, where nothing places them, it is the
  agreement of two unrelated layouts of the same kind;
- on uniform residential land (5,000 persons/km²): the mean pairwise agreement of four seeds,
  against that of pairs of real, mostly residential tiles of the split (a template drawn
  whatever the seed agrees with itself; real tiles of one land use do not), each with its chance
  level as above;
- a uniform residential region of ``--region-km`` (5,000 persons/km², designed as ``streetlib design``
  does, tile by tile with halos): the mean pairwise agreement of its non-overlapping windows of one
  tile, against the same real pairs. A layout that repeats itself across a zone, or that is drawn
  by the distance to the region's border, agrees with itself; ``--region-figure`` draws each
  model's region (PNG and PDF);
- uniform tiles: street pixels on dense (8,000 /km²) over sparse (200 /km²) housing, and on
  commercial land over residential (``benchmarks/condition_response.py``'s tiles);
- how much the layout traces land-use outlines: the share of street pixels within 10 m of a
  change of land use, beside the share of all pixels there (chance). OSM land-use polygons are
  often drawn up to the street, so real streets lie on such edges more often than chance; a G
  that draws only along them draws no street inside a zone.

Samples use the rate G was trained with (``--dropout`` to change it) in every block that has
dropout (``--dropout-where structure`` or ``texture``: the residual or the upsampling blocks alone)
and seeds ``--seed`` + i.
``--erase-landuse`` shows G each populated tile with its land use erased but water and parkland
(:func:`streetlib.train.data.erase_landuse`), the way an unmapped city with a census looks to the
model, and scores what it draws against the real tile: how a model fares where land use is unknown,
measured on areas that choose nothing about the test cities.

Usage::

    .venv/bin/python benchmarks/layout_realism.py --checkpoint world --checkpoint runs/X/cgan/last.pt \\
        --data data/world_model --split val --tiles 120 --json runs/bench/layout_val.json
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from condition_response import uniform_tile  # noqa: E402
from sample_quality import disjoint_tiles  # noqa: E402
from validate_checkpoints import add_encoder_padding_flag, add_street_share_flags, as_asked, load_as_asked  # noqa: E402

from streetlib.legend import COMMERCIAL, RESIDENTIAL  # noqa: E402

#: a real tile counts as "of one land use" for the variety reference when this share of it is residential
RESIDENTIAL_TILE_SHARE = 0.6
UNIFORM_DENSITY = 5000.0
#: the uniform region's grid (m per pixel): the world recipe's
REGION_RESOLUTION_M = 5.0
#: "near a change of land use": within this distance of a pixel whose 3 x 3 neighbourhood holds two classes
EDGE_REACH_M = 10.0


def land_use_edges(landuse: np.ndarray, resolution_m: float) -> np.ndarray:
    """bool (H, W): pixels within :data:`EDGE_REACH_M` of a change of land-use class."""
    from scipy.ndimage import binary_dilation, maximum_filter, minimum_filter

    codes = np.asarray(landuse)
    edge = maximum_filter(codes, size=3) != minimum_filter(codes, size=3)
    reach = int(round(EDGE_REACH_M / resolution_m))
    return binary_dilation(edge, iterations=reach) if reach > 0 and edge.any() else edge


def tile_row(raster: np.ndarray, tile) -> dict[str, float]:
    """The statistics one layout contributes: junctions, length, blocks, shape, residential street km and km²."""
    from streetlib.adherence import street_density_by_land_use
    from streetlib.metrics import axis_aligned_share, intersection_count, layout_extras, total_street_length
    from streetlib.quality import raster_graph

    G = raster_graph(raster, tile)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an empty layout's shape statistics are NaN
        row = {"intersection_count": intersection_count(G), "total_street_length_m": total_street_length(G),
               **layout_extras(G), "axis_aligned": axis_aligned_share(G)}
        density = street_density_by_land_use(raster, tile.landuse, transform=tile.transform)["residential"]
    resolution_m = abs(tile.transform.a)
    residential_km2 = float(np.count_nonzero(tile.landuse == RESIDENTIAL)) * (resolution_m / 1000) ** 2
    street = np.asarray(raster) > 127
    edges = land_use_edges(tile.landuse, resolution_m)
    return {
        "street_px": int(street.sum()),
        "street_px_near_edge": int((street & edges).sum()),
        "px_near_edge_share": float(edges.mean()),
        "junctions": row["intersection_count"],
        "length_m": row["total_street_length_m"],
        "city_blocks": row["city_block_count"],
        "circuity": row["circuity"],
        "orientation_entropy": row["orientation_entropy"],
        "axis_aligned": row["axis_aligned"],
        "residential_km": density * residential_km2 if residential_km2 else 0.0,
        "residential_km2": residential_km2,
    }


def summary(rows: list[dict[str, float]]) -> dict[str, float]:
    """Means (medians for circuity) of :func:`tile_row` over layouts; pooled residential density."""
    def column(key):
        return np.array([r[key] for r in rows], dtype=float)

    area = column("residential_km2").sum()
    return {
        "junctions": float(np.nanmean(column("junctions"))),
        "length_m": float(np.nanmean(column("length_m"))),
        "city_blocks": float(np.nanmean(column("city_blocks"))),
        "circuity_median": float(np.nanmedian(column("circuity"))) if np.isfinite(column("circuity")).any() else math.nan,
        "orientation_entropy": float(np.nanmean(column("orientation_entropy"))),
        "axis_aligned": float(np.nanmean(column("axis_aligned"))),
        "residential_km_per_km2": float(column("residential_km").sum() / area) if area else math.nan,
        "street_near_edge_share": float(column("street_px_near_edge").sum() / max(1.0, column("street_px").sum())),
        "chance_near_edge_share": float(np.mean(column("px_near_edge_share"))),
    }


def pair_agreement(first: np.ndarray, second: np.ndarray, *, turned: bool = False) -> float:
    """IoU (1 px tolerance) of two layouts; ``turned``: the second turned by 180°, their chance level."""
    from streetlib.quality import street_agreement

    return street_agreement(first, np.rot90(second, 2) if turned else second)


def mean_pairwise_agreement(rasters, *, turned: bool = False) -> float:
    """Mean :func:`pair_agreement` over all pairs of ``rasters``."""
    values = [pair_agreement(a, b, turned=turned) for a, b in itertools.combinations(rasters, 2)]
    return float(np.nanmean(values)) if values else math.nan


def short_name(checkpoint: str) -> str:
    """``runs/NAME/cgan/snapshots/step_019000.pt`` -> ``NAME @19000``; a model name as it is."""
    path = Path(checkpoint)
    if path.suffix != ".pt":
        return checkpoint
    run = path.parents[2].name if path.parent.name == "snapshots" else path.parents[1].name
    step = path.stem.removeprefix("step_").lstrip("0")
    return f"{run} @{step}" if path.stem.startswith("step_") else f"{run} {path.stem}"


def uniform_region(synth, *, size_px: int, dropout: float | None, seed: int) -> np.ndarray:
    """uint8 (size_px, size_px) layout of a uniform residential region, designed as ``streetlib design`` does."""
    from rasterio.transform import from_origin

    from streetlib.design import RegionConditions, synthesize_region

    resolution_m = REGION_RESOLUTION_M
    region = RegionConditions(
        landuse=np.full((size_px, size_px), RESIDENTIAL, np.uint8),
        population=np.full((size_px, size_px), UNIFORM_DENSITY, np.float32),
        elevation=np.zeros((size_px, size_px), np.float32),
        transform=from_origin(500_000.0, 5_000_000.0, resolution_m, resolution_m), crs="EPSG:32632")
    return synthesize_region(synth, region, n=1, dropout=dropout, seed=seed, progress=False)[0]


def window_agreement(raster: np.ndarray, window_px: int) -> float:
    """Mean pairwise IoU (1 px tolerance) of the raster's non-overlapping ``window_px`` windows."""
    rows, cols = raster.shape[0] // window_px, raster.shape[1] // window_px
    windows = [raster[i * window_px:(i + 1) * window_px, j * window_px:(j + 1) * window_px]
               for i in range(rows) for j in range(cols)]
    return mean_pairwise_agreement(windows)


def evaluate(synth, tiles, *, samples: int, dropout: float | None, seed: int, region_px: int = 0,
             erase_landuse: bool = False, where: str = "all") -> dict[str, float]:
    """One model on the tiles (and on uniform tiles): the summary, agreement and uniform-tile numbers.

    ``erase_landuse``: G sees each tile's land use erased as training's ``loader.landuse_dropout``
    erases it (a city nobody mapped, with its population); the layouts are scored against the real tile.
    ``synth`` asks each tile the street share ``--street-share`` names (:func:`validate_checkpoints.as_asked`);
    the region is asked nothing."""
    from tqdm.auto import tqdm

    from streetlib.train.data import erase_landuse as erase

    rows, agreement, chance = [], [], []
    for i, tile in enumerate(tqdm(tiles, desc="layouts", unit="tile", leave=False)):
        seen = dataclasses.replace(tile, landuse=erase(tile.landuse, tile.population)) if erase_landuse else tile
        rasters = synth.sample(seen, n=samples, dropout=dropout, where=where, seed=seed + i)
        rows += [dict(tile_row(r, tile), tile=i) for r in rasters]
        if samples >= 2:
            agreement.append(pair_agreement(rasters[0], rasters[1]))
            chance.append(pair_agreement(rasters[0], rasters[1], turned=True))
    size = synth.profile.tile_size_px
    out = summary(rows)
    out["rows"] = rows
    out["sample_agreement"] = float(np.nanmean(agreement)) if agreement else math.nan
    out["sample_agreement_chance"] = float(np.nanmean(chance)) if chance else math.nan

    def share(code, density, n=8, start=seed):
        rasters = synth.sample(uniform_tile(size, code, density, 0.0), n=n, dropout=dropout, where=where, seed=start)
        return rasters, float((rasters > 127).mean())

    uniform, _ = share(RESIDENTIAL, UNIFORM_DENSITY, n=4)
    out["uniform_seed_agreement"] = mean_pairwise_agreement(uniform)
    out["uniform_seed_agreement_chance"] = mean_pairwise_agreement(uniform, turned=True)
    _, dense = share(RESIDENTIAL, 8000.0)
    _, sparse = share(RESIDENTIAL, 200.0)
    _, commercial = share(COMMERCIAL, 0.0)
    out["uniform_dense_over_sparse"] = dense / sparse if sparse else math.nan
    out["uniform_commercial_over_residential"] = commercial / dense if dense else math.nan
    if region_px:
        region = uniform_region(synth, size_px=region_px, dropout=dropout, seed=seed)
        out["uniform_region_window_agreement"] = window_agreement(region, size)
        out["uniform_region"] = region
    return out


def table_row(name: str, r: dict[str, float], real: dict[str, float]) -> str:
    """One markdown row: ratios to the real tiles' means, then the shape and variety numbers."""
    def ratio(key):
        return "-" if name == "real" or not real[key] else f"{r[key] / real[key]:.2f}"

    def plain(key, fmt="{:.2f}"):
        return "-" if not math.isfinite(r.get(key, math.nan)) else fmt.format(r[key])

    return (f"| {name} | {ratio('junctions')} | {ratio('length_m')} | {ratio('city_blocks')} | "
            f"{ratio('residential_km_per_km2')} | {plain('circuity_median', '{:.3f}')} | {plain('orientation_entropy')} | "
            f"{plain('sample_agreement')} ({plain('sample_agreement_chance')}) | "
            f"{plain('uniform_seed_agreement')} ({plain('uniform_seed_agreement_chance')}) | "
            f"{plain('uniform_region_window_agreement')} | {plain('uniform_dense_over_sparse')} | "
            f"{plain('uniform_commercial_over_residential')} | {plain('street_near_edge_share')} "
            f"({plain('chance_near_edge_share')}) | {plain('axis_aligned')} |")


def print_by_area(manifest: dict, ids: list[str], real: list[dict], rows: dict[str, list[dict]]) -> None:
    """Per area: tiles, mapped land-use share and population (means over its tiles), the real junctions
    and length per tile (``real``: :func:`tile_row` of each real tile), and each model's junctions and
    length as ratios of the real."""
    entries = {t["id"]: t for t in manifest["tiles"]}
    areas = [entries[i]["area"] for i in ids]
    names = list(rows)
    print("\n| area | tiles | land use mapped | persons/km² | real junctions | real length (m) | "
          + " | ".join(f"{n}: junctions / real | {n}: length / real" for n in names) + " |")
    print("| --- |" + " ---: |" * (5 + 2 * len(names)))
    for area in sorted(set(areas)):
        mine = [k for k, a in enumerate(areas) if a == area]
        junctions = np.mean([real[k]["junctions"] for k in mine])
        length = np.mean([real[k]["length_m"] for k in mine])
        mapped = np.mean([entries[ids[k]]["landuse_mapped_fraction"] for k in mine])
        people = np.mean([entries[ids[k]]["mean_population_density"] for k in mine])
        cells = []
        for n in names:
            model = [r for r in rows[n] if r["tile"] in mine]
            cells += [f"{np.mean([r['junctions'] for r in model]) / junctions:.2f}" if junctions else "-",
                      f"{np.mean([r['length_m'] for r in model]) / length:.2f}" if length else "-"]
        print(f"| {area} | {len(mine)} | {mapped:.2f} | {people:.0f} | {junctions:.1f} | {length:.0f} | " + " | ".join(cells) + " |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", required=True, action="append",
                        help="a shipped model name (world) or a cGAN checkpoint; repeat to compare")
    parser.add_argument("--data", required=True, help="the dataset whose split is scored")
    parser.add_argument("--split", default="val", help="val for choosing (default); test only to report")
    parser.add_argument("--tiles", type=int, default=120, help="tiles spread evenly over the split's disjoint tiles")
    parser.add_argument("--samples", type=int, default=2)
    parser.add_argument("--dropout", type=float, default=None, help="default: the rate G was trained with")
    parser.add_argument("--dropout-where", choices=("all", "structure", "texture"), default="all",
                        help="the blocks sampled with dropout: all, the residual (structure) or the upsampling (texture)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--region-km", type=float, default=5.12,
                        help="side of the uniform region (km; 0 = none); measured in whole tiles")
    parser.add_argument("--region-figure", help="draw each model's uniform region into this PNG (and PDF)")
    parser.add_argument("--by-area", action="store_true",
                        help="also a table per area: its mapped land share, real junctions, each model's ratios")
    add_encoder_padding_flag(parser)
    parser.add_argument("--erase-landuse", action="store_true",
                        help="G sees every populated tile's land use erased but water and parkland (as "
                             "loader.landuse_dropout trains it): a mapped area seen as an unmapped city would be")
    add_street_share_flags(parser)
    parser.add_argument("--json", help="write the numbers here")
    args = parser.parse_args(argv)
    if args.dropout_where != "all" and args.region_km > 0:
        parser.error("--dropout-where scores tiles only: add --region-km 0 (regions are sampled with dropout everywhere)")

    import torch

    from streetlib.tileset import load_manifest, read_tile, spread, tile_areas, tile_ids

    torch.set_num_threads(args.threads)
    manifest = load_manifest(args.data)
    ids = disjoint_tiles(manifest, tile_ids(manifest, args.split))
    ids = spread(ids, args.tiles)
    tiles = [read_tile(args.data, i, manifest) for i in ids]
    areas = tile_areas(manifest, ids)
    real_rows = [tile_row(t.streets, t) for t in tiles]
    real = summary(real_rows)
    residential = [t.streets for t in tiles if np.mean(t.landuse == RESIDENTIAL) >= RESIDENTIAL_TILE_SHARE][:8]
    real["sample_agreement"] = real["sample_agreement_chance"] = math.nan
    real["uniform_seed_agreement"] = mean_pairwise_agreement(residential)  # pairs of real residential tiles
    real["uniform_seed_agreement_chance"] = mean_pairwise_agreement(residential, turned=True)
    real["uniform_region_window_agreement"] = real["uniform_seed_agreement"]
    results = {"real": real}
    for checkpoint in args.checkpoint:
        synth = as_asked(load_as_asked(checkpoint, args.encoder_output_padding), tiles, areas, args.street_share,
                         seed=args.seed + 10_000, fit=args.street_share_fit)
        tile_px = synth.profile.tile_size_px
        region_px = max(2, round(args.region_km * 1000 / REGION_RESOLUTION_M / tile_px)) * tile_px if args.region_km > 0 else 0
        results[checkpoint] = evaluate(synth, tiles, samples=args.samples, dropout=args.dropout, seed=args.seed,
                                       region_px=region_px, erase_landuse=args.erase_landuse, where=args.dropout_where)
    regions = {name: r.pop("uniform_region") for name, r in results.items() if "uniform_region" in r}
    rows = {name: r.pop("rows") for name, r in results.items() if "rows" in r}
    if args.region_figure and regions:
        from streetlib.plot import plot_samples, save_figure

        fig = plot_samples(np.stack(list(regions.values())), labels=[short_name(name) for name in regions],
                           title=f"uniform residential land, {UNIFORM_DENSITY:.0f} persons/km², seed {args.seed}")
        fig.set_size_inches(4.5 * len(regions), 4.9)  # thin strokes of a 1,024 px region need the room
        fig.tight_layout()
        save_figure(fig, args.region_figure)

    print(f"{len(tiles)} disjoint {args.split} tiles of {args.data}, {args.samples} samples each; "
          f"real residential tiles for the variety reference: {len(residential)}\n")
    header = ("| model | junctions / real | length / real | city blocks / real | residential density / real | "
              "circuity (median) | orientation entropy | two samples: IoU (chance) | uniform land, 4 seeds: IoU (chance) | "
              "uniform region, its tiles: IoU | "
              "dense / sparse | commercial / residential | street px near a land-use edge (chance) | "
              "length along the tile's axes |")
    print(header)
    print("| --- |" + " ---: |" * (header.count("|") - 2))
    for name, r in results.items():
        print(table_row(name, r, real))
    print(f"\nreal per tile: {real['junctions']:.1f} junctions, {real['length_m']:.0f} m, {real['city_blocks']:.2f} city "
          f"blocks, {real['residential_km_per_km2']:.1f} km/km² on residential land")
    if args.by_area:
        print_by_area(manifest, ids, real_rows, rows)
    if args.json:
        from streetlib.atomic import write_json_atomic

        write_json_atomic(args.json, {"tiles": len(tiles), "split": args.split, "results": results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
