"""Does the cGAN learn? Synthesized layouts vs real ones on the paper's five metrics, next to two nulls.

For the held-out tiles of a dataset (default: the test split of the
checkpoint's dataset):

- **real**: the tiles' own street rasters;
- **synthesized**: ``--samples`` layouts per tile from its conditions
  (:func:`streetlib.synthesize.synthesize`, dropout ``--dropout`` in ``--where``);
- **null: grid**: a regular street grid, 3 px streets, with a random offset per
  tile, whose spacing gives the real tiles' mean block count (so "the real mean
  block size", measured the same way, after extraction);
- **null: random train tile**: for each held-out tile, the street raster of a
  random training tile (seeded).

Every raster, real ones included, goes through the same extraction
(:func:`streetlib.extract.extract_graph`, default method) and
:func:`streetlib.metrics.layout_metrics` (seeded); each set is compared with
the real set by :func:`streetlib.metrics.compare_sets` (Wasserstein-1 divided
by the real standard deviation, and the two-sample KS statistic). Lower is
closer. A metric counts as *beaten* when the synthesized set is closer than a
null on that statistic.

Condition adherence (:func:`streetlib.adherence.condition_adherence`: share
of street length on water, street density per land-use class, Spearman
correlation of street density with population and slope) of every set against
the held-out tile's own conditions: the real streets give what obeying them
looks like, the nulls what ignoring them looks like.

Options for the synthesized set: ``--last-weights`` samples the last step's G
of a checkpoint that also holds a moving average of it (the default samples
the average); ``--threshold`` binarizes them at another grey level than 127;
``--repair dead-ends|design`` scores repaired graphs
(:func:`streetlib.repair.repair_connectivity`: dead ends joined, and for
``design`` pieces bridged as ``streetlib design`` does); ``--street-share area``, for a model
trained with ``generator.street_share_input``, asks each tile for the median real street share of
its area's scored tiles (one number per city, what a designer would give; the default asks nothing),
``--street-share allocate`` that number spread over the area's tiles as a layout told nothing
spreads its street (``validate_checkpoints.allocated_shares``), ``fit`` the share the street-share
fit gives each tile's conditions (:mod:`streetlib.amount`) and ``fit-spread`` the area's number spread
as the fit spreads it (``validate_checkpoints.as_asked``).

Also measures diversity: mean pairwise pixel disagreement of 8 samples per
tile for each dropout rate, in all / structure / texture blocks.

Usage::

    .venv/bin/python benchmarks/sample_quality.py --checkpoint runs/sample/cgan/last.pt
    .venv/bin/python benchmarks/sample_quality.py --checkpoint runs/world/cgan/last.pt --data data/world128 \\
        --out runs/world/sample_quality
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from validate_checkpoints import add_street_share_flags, as_asked  # noqa: E402

from streetlib.quality import condition_shares, land_use_street_pixels  # noqa: E402

SETS = ("synthesized", "null: grid", "null: random train tile")
ADHERENCE_PREFIX = "adherence_"
#: --repair choices: the repair's target share of street length in the largest piece (None: no repair)
REPAIRS = {"none": None, "dead-ends": 0.0, "design": 0.95}


def grid_raster(size: int, spacing_px: float, offset: tuple[float, float], width_px: int = 3) -> np.ndarray:
    """A regular street grid (uint8 255/0), lines every ``spacing_px`` from ``offset``."""
    image = np.zeros((size, size), np.uint8)
    half = width_px // 2
    for axis, start in enumerate(offset):
        for position in np.arange(start, size, spacing_px):
            p = int(round(position))
            lo, hi = max(0, p - half), min(size, p + half + 1)
            if axis == 0:
                image[:, lo:hi] = 255
            else:
                image[lo:hi, :] = 255
    return image


def metrics_of(raster: np.ndarray, tile, seed: int, area_km2: float, repair: str = "none", threshold: float = 127) -> dict:
    """The paper's metrics of a raster's extracted (and optionally repaired) graph, and its adherence to ``tile``'s conditions."""
    from streetlib.adherence import condition_adherence
    from streetlib.extract import extract_graph
    from streetlib.metrics import layout_extras, layout_metrics
    from streetlib.repair import repair_connectivity, water_geometry

    G = extract_graph(raster, transform=tile.transform, crs=tile.crs, threshold=threshold)
    if REPAIRS[repair] is not None and G.number_of_edges():
        G = repair_connectivity(G, water=water_geometry(tile.landuse, tile.transform), target_share=REPAIRS[repair])
    row = layout_metrics(G, seed=seed, area_km2=area_km2)
    row.update(layout_extras(G))
    row["_street_pixels"] = land_use_street_pixels(raster, tile.landuse, threshold)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # correlations are undefined on flat or empty tiles: NaN
        adherence = condition_adherence(raster, landuse=tile.landuse, population=tile.population,
                                        elevation=tile.elevation, transform=tile.transform)
    row.update({ADHERENCE_PREFIX + key: value for key, value in adherence.items()})
    return row


def adherence_table(rows: dict[str, list[dict]]) -> list[str]:
    """Markdown rows: per adherence number, its mean over the tiles of each set (NaN-aware)."""
    import pandas as pd

    frames = {name: pd.DataFrame(r) for name, r in rows.items()}
    keys = [k for k in frames["real"].columns if k.startswith(ADHERENCE_PREFIX) and frames["real"][k].notna().any()]
    lines = ["| condition adherence (mean per tile) | " + " | ".join(frames) + " |",
             "| --- | " + " | ".join("---:" for _ in frames) + " |"]
    for key in keys:
        cells = [f"{frames[name][key].mean():.3g}" if key in frames[name] else "-" for name in frames]
        lines.append(f"| {key[len(ADHERENCE_PREFIX):]} | " + " | ".join(cells) + " |")
    return lines


def paired_table(rows: dict[str, list[dict]], metrics) -> tuple[list[str], int]:
    """Markdown rows of the per-tile error of each set, and on how many metrics synthesized beats both nulls.

    Per-tile error of a set on a metric: the median over held-out tiles of
    |metric(the set's layout for tile i) - metric(real tile i)|, divided by the
    real standard deviation (a synthesized tile's error is the mean over its
    samples). Distribution distances cannot tell a model that follows each
    tile's conditions from one that draws the right mix at random; this can:
    the nulls do not see the conditions.
    """
    import pandas as pd

    real = pd.DataFrame(rows["real"])
    frames = {name: pd.DataFrame(rows[name]) for name in SETS}
    lines = ["| metric (per-tile error / σ, median) | " + " | ".join(SETS) + " |",
             "| --- | " + " | ".join("---:" for _ in SETS) + " |"]
    beaten = 0
    for metric in metrics:
        truth, sigma = real[metric].to_numpy(float), float(real[metric].std())
        errors = {}
        for name in SETS:
            values = frames[name][metric].to_numpy(float)
            per_tile = values.reshape(len(truth), -1) if name == "synthesized" else values[:, None]
            errors[name] = float(np.nanmedian(np.nanmean(np.abs(per_tile - truth[:, None]), axis=1)) / sigma)
        s, g, r = (errors[name] for name in SETS)
        beaten += s < g and s < r
        lines.append(f"| {metric} | " + " | ".join(f"{errors[name]:.3f}" for name in SETS) + " |")
    return lines, beaten


def disjoint_tiles(manifest: dict, ids: list[str]) -> list[str]:
    """The tiles of ``ids`` on a grid one tile apart: with a stride under the tile size, neighbours overlap."""
    size = manifest["tile_size_px"]
    step = max(1, size // (manifest["recipe"].get("stride_px") or size))
    keep = []
    for tile_id in ids:
        row, col = (int(v) for v in tile_id.rsplit("_", 2)[1:])
        if row % step == 0 and col % step == 0:
            keep.append(tile_id)
    return keep


def target_lines(rows: dict[str, list[dict]], tables, beats: dict[str, int], paired_beats: int) -> list[str]:
    """The shipped model's targets (docs/model.md), each measured, met or not."""
    from streetlib.metrics import PAPER_METRICS

    synth, grid = tables["synthesized"], tables["null: grid"]
    small = int((synth.loc[list(PAPER_METRICS), "wasserstein_normalised"] <= 0.5).sum())
    over_grid = int(sum(synth.loc[m, "wasserstein_normalised"] < grid.loc[m, "wasserstein_normalised"]
                        and synth.loc[m, "ks_statistic"] < grid.loc[m, "ks_statistic"] for m in PAPER_METRICS))
    shares = {name: condition_shares(sum(r["_street_pixels"] for r in rows[name])) for name in ("real", "synthesized")}
    piece = float(np.nanmedian([r["largest_component_length_share"] for r in rows["synthesized"]]))
    dead = {name: float(np.nanmean([r["dead_end_share"] for r in rows[name]])) for name in ("real", "synthesized")}
    water = {name: shares[name]["water_share_of_streets"] for name in shares}
    park = {name: shares[name]["street_share_parkland"] / shares[name]["street_share_residential"] for name in shares}

    def verdict(ok: bool) -> str:
        return "**met**" if ok else "missed"

    return [
        "| target | measured | |",
        "| --- | --- | --- |",
        f"| per tile: closer than both nulls on >= 4 of 5 | {paired_beats}/5 | {verdict(paired_beats >= 4)} |",
        f"| by distribution: W1/σ <= 0.5 on >= 4 of 5 | {small}/5 | {verdict(small >= 4)} |",
        f"| by distribution: closer than the grid (W1/σ and KS) on >= 4 of 5 | {over_grid}/5 | {verdict(over_grid >= 4)} |",
        f"| (closer than both nulls, W1/σ / KS) | {beats['wasserstein_normalised']}/5, {beats['ks_statistic']}/5 | |",
        f"| largest piece >= 80 % of a tile's street length (median) | {piece:.0%} | {verdict(piece >= 0.8)} |",
        f"| dead-end share within 1.5x of the real | {dead['synthesized']:.3f} vs {dead['real']:.3f} "
        f"({dead['synthesized'] / dead['real']:.2f}x) | {verdict(dead['synthesized'] <= 1.5 * dead['real'] and dead['real'] <= 1.5 * dead['synthesized'])} |",
        f"| share of streets on water <= 2x the real | {water['synthesized']:.4f} vs {water['real']:.4f} "
        f"({water['synthesized'] / water['real']:.1f}x) | {verdict(water['synthesized'] <= 2 * water['real'])} |",
        f"| street density on parkland < half of residential | {park['synthesized']:.2f} (real {park['real']:.2f}) "
        f"| {verdict(park['synthesized'] < 0.5)} |",
    ]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", required=True, help="cGAN checkpoint (runs/NAME/cgan/last.pt)")
    parser.add_argument("--data", help="dataset (default: the checkpoint profile's data)")
    parser.add_argument("--split", default="test")
    parser.add_argument("--samples", type=int, default=2, help="synthesized layouts per held-out tile")
    parser.add_argument("--disjoint", action="store_true",
                        help="only held-out tiles that overlap no other (a dataset built with a stride under the tile size)")
    parser.add_argument("--dropout", type=float, default=None, help="default: the rate G was trained with")
    parser.add_argument("--where", default="all")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--diversity-rates", type=float, nargs="*", default=[0.0, 0.5, 0.8, 0.9, 0.95, 0.99])
    parser.add_argument("--diversity-tiles", type=int, default=8)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--last-weights", action="store_true",
                        help="sample the last step's G, not the moving average a checkpoint may hold")
    parser.add_argument("--repair", choices=sorted(REPAIRS), default="none",
                        help="repair the synthesized graphs: dead-ends (join dead ends pointing at a street) "
                             "or design (also bridge pieces, as streetlib design does)")
    parser.add_argument("--threshold", type=float, default=127,
                        help="extraction threshold for the synthesized rasters (the others are 0/255)")
    add_street_share_flags(parser)
    parser.add_argument("--out", help="directory for the tables (JSON + CSV) and a figure")
    args = parser.parse_args(argv)

    import torch
    from tqdm.auto import tqdm

    from streetlib.design import check_street_share
    from streetlib.metrics import PAPER_METRICS, compare_sets
    from streetlib.synthesize import diversity, load_synthesizer
    from streetlib.tileset import load_manifest, read_tile, tile_areas, tile_ids

    torch.set_num_threads(args.threads)
    started = time.perf_counter()
    synth = load_synthesizer(args.checkpoint, average=not args.last_weights)
    args.dropout = synth.dropout_rate(args.dropout)
    data = args.data or synth.profile.data
    manifest = load_manifest(data)
    held_ids = tile_ids(manifest, args.split)
    if args.disjoint:
        held_ids = disjoint_tiles(manifest, held_ids)
    held_out = [read_tile(data, t, manifest) for t in held_ids]
    if args.street_share != "none":
        check_street_share(synth, 0.0)
        synth = as_asked(synth, held_out, tile_areas(manifest, held_ids), args.street_share, seed=args.seed + 10_000,
                         fit=args.street_share_fit)
    train_ids = tile_ids(manifest, "train")
    size = manifest["tile_size_px"]
    area_km2 = (size * manifest["resolution_m"] / 1000.0) ** 2
    rng = np.random.default_rng(args.seed)

    rows: dict[str, list[dict]] = {"real": [], **{name: [] for name in SETS}}
    for i, tile in enumerate(tqdm(held_out, desc="real + synthesized", unit="tile")):
        rows["real"].append(metrics_of(tile.streets, tile, args.seed + i, area_km2))
        samples = synth.sample(tile, n=args.samples, dropout=args.dropout, where=args.where, seed=args.seed + i)
        for sample in samples:
            rows["synthesized"].append(metrics_of(sample, tile, args.seed + i, area_km2, args.repair, args.threshold))
        other = read_tile(data, train_ids[int(rng.integers(len(train_ids)))], manifest)
        rows["null: random train tile"].append(metrics_of(other.streets, tile, args.seed + i, area_km2))

    # the grid spacing whose block count matches the real mean (searched on a few offsets)
    target_blocks = float(np.mean([r["block_count"] for r in rows["real"]]))
    probe = held_out[0]
    best = None
    for spacing in np.arange(8.0, size / 1.5, 2.0):
        blocks = np.mean([
            metrics_of(grid_raster(size, spacing, (o, o)), probe, 0, area_km2)["block_count"]
            for o in (spacing / 4, spacing / 2)
        ])
        if best is None or abs(blocks - target_blocks) < best[1]:
            best = (float(spacing), abs(blocks - target_blocks), float(blocks))
    spacing = best[0]
    for i, tile in enumerate(tqdm(held_out, desc="grid null", unit="tile")):
        offset = tuple(float(v) for v in rng.uniform(0, spacing, 2))
        rows["null: grid"].append(metrics_of(grid_raster(size, spacing, offset), tile, args.seed + i, area_km2))

    tables = {name: compare_sets(rows["real"], rows[name]) for name in SETS}
    print(f"\ncheckpoint {args.checkpoint}; data {data} ({args.split}: {len(held_out)} tiles, "
          f"{args.samples} samples each, dropout {args.dropout:g} in {args.where}, asked {args.street_share}); grid spacing {spacing:g} px "
          f"= {spacing * manifest['resolution_m']:g} m ({best[2]:.1f} blocks vs real mean {target_blocks:.1f})\n")
    print("| metric | real mean | synthesized mean | W1/σ synthesized | W1/σ grid | W1/σ random train tile "
          "| KS synthesized | KS grid | KS random train tile |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    beats = {"wasserstein_normalised": 0, "ks_statistic": 0}
    for metric in PAPER_METRICS:
        s, g, r = (tables[name].loc[metric] for name in SETS)
        for stat in beats:
            if s[stat] < g[stat] and s[stat] < r[stat]:
                beats[stat] += 1
        print(f"| {metric} | {s['real_mean']:.4g} | {s['synthesized_mean']:.4g} | "
              f"{s['wasserstein_normalised']:.3f} | {g['wasserstein_normalised']:.3f} | {r['wasserstein_normalised']:.3f} | "
              f"{s['ks_statistic']:.3f} | {g['ks_statistic']:.3f} | {r['ks_statistic']:.3f} |")
    print(f"\nsynthesized closer than both nulls: {beats['wasserstein_normalised']}/5 metrics on W1/σ, "
          f"{beats['ks_statistic']}/5 on KS")
    paired, paired_beats = paired_table(rows, PAPER_METRICS)
    print("\nper tile: each layout against the real layout of the same held-out tile\n")
    print("\n".join(paired))
    print(f"\nsynthesized closer than both nulls per tile: {paired_beats}/5 metrics")
    print("\nadherence to the held-out tile's own conditions (streetlib.adherence; the nulls' streets ignore them)\n")
    print("\n".join(adherence_table(rows)))

    print("\n" + "\n".join(target_lines(rows, tables, beats, paired_beats)))

    tiles_for_diversity = held_out[:: max(1, len(held_out) // args.diversity_tiles)][: args.diversity_tiles]
    spread = {}
    for where in ("all", "structure", "texture"):
        spread[where] = diversity(synth, tiles_for_diversity, rates=args.diversity_rates, where=where, n=8, seed=args.seed)
    print(f"\ndiversity: mean pairwise pixel disagreement of 8 samples, {len(tiles_for_diversity)} held-out tiles "
          "(street fraction of the samples in brackets)\n")
    print("| dropout | " + " | ".join(spread) + " |")
    print("| ---: | " + " | ".join("---:" for _ in spread) + " |")
    for rate in args.diversity_rates:
        cells = [f"{spread[w][rate]['disagreement']:.4f} ({spread[w][rate]['street_fraction']:.3f})" for w in spread]
        print(f"| {rate:g} | " + " | ".join(cells) + " |")
    print(f"\n{time.perf_counter() - started:.0f} s")

    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        for name, table in tables.items():
            table.to_csv(out / f"compare_{name.replace(': ', '_').replace(' ', '_')}.csv")
        (out / "summary.json").write_text(json.dumps({
            "checkpoint": str(args.checkpoint), "data": str(data), "split": args.split, "tiles": len(held_out),
            "samples_per_tile": args.samples, "dropout": args.dropout, "where": args.where,
            "weights": "last" if args.last_weights else "average if present", "repair": args.repair,
            "threshold": args.threshold, "street_share": args.street_share,
            "grid_spacing_px": spacing, "beats_both_nulls": beats, "beats_both_nulls_per_tile": paired_beats,
            "diversity": {w: {str(k): v for k, v in d.items()} for w, d in spread.items()},
            "rows": {name: [{k: v for k, v in r.items() if not k.startswith("_")} for r in set_rows]
                     for name, set_rows in rows.items()},
        }, indent=1, default=float) + "\n")
        from streetlib.plot import plot_metric_distributions, save_figure

        save_figure(plot_metric_distributions(rows["real"], rows["synthesized"]), out / "distributions.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
