"""Score saved checkpoints of a run on its validation areas, for choosing the model to ship.

Each checkpoint (its moving average of G when it has one) draws one layout per tile of
``--split`` (``--tiles`` of them, spread evenly), scored by ``streetlib.quality.validation_score``
as training does, plus the mean explained share of the rasters (blobs and smears lower it). The
choice rule: the lowest score among the checkpoints whose explained share is at least
``--min-explained``.

Usage::

    .venv/bin/python benchmarks/validate_checkpoints.py --data data/world_model runs/world/snapshots/*.pt
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def add_encoder_padding_flag(parser: argparse.ArgumentParser) -> None:
    """``--encoder-output-padding``, for every benchmark that loads checkpoints (see :func:`load_as_asked`)."""
    parser.add_argument("--encoder-output-padding", choices=("zeros", "reflect"), default=None,
                        help="override the padding of the encoder's last conv (default: as each checkpoint was "
                             "trained); reflect on a model trained with zeros, a diagnostic, removes the frame F_s "
                             "has at every border")


def load_as_asked(checkpoint: str, encoder_output_padding: str | None):
    """``load_synthesizer(checkpoint)``, its encoder's last padding overridden only when one is given."""
    from streetlib.synthesize import load_synthesizer

    synth = load_synthesizer(checkpoint)
    if encoder_output_padding:
        synth.encoder.output_padding = encoder_output_padding
    return synth


def scored_tiles(data: str, split: str, n: int, seed: int):
    """``n`` tiles spread over ``split``, the real layouts' scores (as validation draws them, seed
    ``seed`` + index) and each tile's area: what every checkpoint is scored against."""
    from streetlib.quality import raster_scores
    from streetlib.tileset import load_manifest, read_tile, spread, tile_areas, tile_ids

    manifest = load_manifest(data)
    chosen = spread(tile_ids(manifest, split), n)
    tiles = [read_tile(data, i, manifest) for i in chosen]
    return tiles, [raster_scores(t.streets, t, seed=seed + i) for i, t in enumerate(tiles)], tile_areas(manifest, chosen)


def asked_shares(tiles, areas, how: str) -> dict[int, float]:
    """The street share to ask of each tile (by ``id``): its real one (``tile``), or the median of
    its area's (``area``); shares are of the tile's pixels that are street (as scoring thresholds them)."""
    from streetlib.quality import STREET_THRESHOLD

    own = [float(np.mean(t.streets > STREET_THRESHOLD)) for t in tiles]
    if how == "tile":
        return {id(t): v for t, v in zip(tiles, own)}
    median = {a: float(np.median([v for v, b in zip(own, areas) if b == a])) for a in set(areas)}
    return {id(t): median[a] for t, a in zip(tiles, areas)}


def allocated_shares(synth, tiles, areas, seed: int = 0) -> dict[int, float]:
    """The per-city street share spread over a city's tiles as the conditions spread it (``--street-share
    allocate``): each tile asked its share of a layout drawn told nothing, scaled so that the city's tiles
    ask, on average, the median real share of that city's tiles (the one number of ``area``). The per-tile
    form, on tiles that do not touch, of what ``design --street-share`` does over a region
    (:func:`streetlib.regions.allocate_street_share`, per 40 m cell over a sliding tile window)."""
    from streetlib.quality import STREET_THRESHOLD

    told = asked_shares(tiles, areas, "area")
    drawn = [float(np.mean(synth.sample(t, n=1, seed=seed + i) > STREET_THRESHOLD)) for i, t in enumerate(tiles)]
    mean = {a: float(np.mean([d for d, b in zip(drawn, areas) if b == a])) for a in set(areas)}
    return {id(t): float(np.clip(d * told[id(t)] / max(mean[a], 1e-6), 0.0, 1.0))
            for t, d, a in zip(tiles, drawn, areas)}


class AskedShare:
    """A synthesizer that asks each tile for the street share ``shares[id(tile)]``, and tiles it has no
    share for (uniform tiles) for nothing."""

    def __init__(self, synth, shares: dict[int, float]):
        self.synth, self.shares = synth, shares

    def sample(self, tile, **kwargs):
        kwargs.pop("street_share", None)
        return self.synth.sample(tile, street_share=self.shares.get(id(tile)), **kwargs)

    def __getattr__(self, name):
        return getattr(self.synth, name)


class FitAsked(AskedShare):
    """A synthesizer that asks every tile, real or uniform, the share a least-squares fit of the street share
    on the conditions gives its own conditions (``street_share_from_conditions.py``), times
    ``factors[id(tile)]`` where one is given."""

    def __init__(self, synth, weights: np.ndarray, factors: dict[int, float] | None = None):
        self.synth, self.weights, self.factors = synth, weights, factors or {}

    def share(self, tile) -> float:
        from street_share_from_conditions import fitted, tile_features

        bands = tile if isinstance(tile, dict) else vars(tile)
        guess = float(fitted(self.weights, tile_features(bands["landuse"], bands["population"], bands["elevation"])[None])[0])
        return float(np.clip(guess * self.factors.get(id(tile), 1.0), 0.0, 1.0))

    def sample(self, tile, **kwargs):
        kwargs.pop("street_share", None)
        return self.synth.sample(tile, street_share=self.share(tile), **kwargs)


#: what ``--street-share`` may ask of each tile
STREET_SHARE_CHOICES = ("none", "area", "tile", "allocate", "fit", "fit-spread")
STREET_SHARE_HELP = (
    "for models trained with generator.street_share_input, the street share asked of each tile: none (the "
    "conditions alone, the default), area (the median real share of the scored tiles of its area: one number "
    "per city, as a designer would set it), tile (its own real share, an upper bound on what the input can do), "
    "allocate (the area's number spread over its tiles as a layout told nothing spreads its street), fit (the "
    "share a least-squares fit on the conditions gives the tile, uniform tiles too: --street-share-fit) or "
    "fit-spread (the area's number spread over its tiles as that fit spreads it)")


def add_street_share_flags(parser: argparse.ArgumentParser) -> None:
    """``--street-share`` and ``--street-share-fit``, for every benchmark that asks a model the amount."""
    parser.add_argument("--street-share", choices=STREET_SHARE_CHOICES, default="none", help=STREET_SHARE_HELP)
    parser.add_argument("--street-share-fit", metavar="JSON",
                        help="with fit and fit-spread: the fit street_share_from_conditions.py --write kept")


def as_asked(synth, tiles, areas, how: str, seed: int = 0, fit: str | None = None):
    """``synth``, wrapped to ask each of ``tiles`` the street share ``--street-share how`` names (``fit``:
    the ``--street-share-fit`` file)."""
    if how == "none":
        return synth
    if how in ("area", "tile"):
        return AskedShare(synth, asked_shares(tiles, areas, how))
    if how == "allocate":
        return AskedShare(synth, allocated_shares(synth, tiles, areas, seed=seed))
    from street_share_from_conditions import read_fit

    if fit is None:
        raise SystemExit(f"--street-share {how} needs --street-share-fit (street_share_from_conditions.py --write)")
    fitted = FitAsked(synth, read_fit(fit))
    if how == "fit":
        return fitted
    told = asked_shares(tiles, areas, "area")
    guess = [fitted.share(t) for t in tiles]
    mean = {a: float(np.mean([g for g, b in zip(guess, areas) if b == a])) for a in set(areas)}
    return FitAsked(synth, fitted.weights, {id(t): told[id(t)] / max(mean[a], 1e-6) for t, a in zip(tiles, areas)})


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoints", nargs="+")
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--tiles", type=int, default=160)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--min-explained", type=float, default=0.95)
    parser.add_argument("--dropout", type=float, default=None, help="sampling rate (default: the rate G was trained with)")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--by-statistic", action="store_true",
                        help="also W1/sigma of each of the five statistics, and street length against the real "
                             "on the tiles whose real length is in its lower, middle and upper third, and their rank "
                             "correlation tile by tile")
    parser.add_argument("--by-area", action="store_true",
                        help="also, area by area, junctions and street length per tile against the real, the score "
                             "against the area's own real tiles, the tiles without a junction, and the area-balanced "
                             "score (the mean of the areas' scores); with --split train: how well a model fits the "
                             "cities it was trained on")
    parser.add_argument("--sheet", metavar="PNG", help="with --by-area: a figure (PNG and PDF) of one tile per area "
                        "(the eight areas with the most tiles, the tile nearest the area's median real street length): "
                        "the real streets and each checkpoint's layout, the one the scores read")
    add_street_share_flags(parser)
    add_encoder_padding_flag(parser)
    args = parser.parse_args(argv)

    import torch

    from streetlib.quality import validation_score

    torch.set_num_threads(args.threads)
    tiles, real, areas = scored_tiles(args.data, args.split, args.tiles, args.seed)
    rows = []
    for path in args.checkpoints:
        synth = as_asked(load_as_asked(path, args.encoder_output_padding), tiles, areas, args.street_share,
                         seed=args.seed + 10_000, fit=args.street_share_fit)
        s = validation_score(synth, tiles, seed=args.seed, real_rows=real, dropout=args.dropout,
                             areas=areas if args.by_area else None)
        rows.append((path, synth, s))
    print(f"{len(tiles)} tiles of {args.split} in {args.data}\n")
    print("| checkpoint | step | score | KS | explained share | junctions per tile | tiles without a junction |"
          " largest piece | dead ends / real | streets on water | street share of parkland | of residential |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    eligible = [r for r in rows if r[2]["explained_share"] >= args.min_explained]
    best = min(eligible or rows, key=lambda r: r[2]["score"])
    for path, _, s in rows:
        step = int(torch.load(path, weights_only=True, map_location="cpu")["step"])
        mark = " **chosen**" if path == best[0] else ""
        print(f"| {label(path)}{mark} | {step} | {s['score']:.3f} | {s['ks']:.3f} | {s['explained_share']:.3f} | "
              f"{s['synthesized_mean_intersection_count']:.1f} | {s['junction_free_share']:.3f} | "
              f"{s['largest_piece_median']:.2f} | {s['dead_end_ratio']:.2f} | {s['water_share_of_streets']:.4f} | "
              f"{s['street_share_parkland']:.3f} | {s['street_share_residential']:.3f} |")
    print(f"\nchosen: {best[0]} (lowest score with explained share >= {args.min_explained}); real junctions per "
          f"tile {rows[0][2]['real_mean_intersection_count']:.1f}, tiles without a junction "
          f"{rows[0][2]['real_junction_free_share']:.3f}")
    if args.by_statistic:
        print_by_statistic(rows, real)
    if args.by_area:
        print_by_area(rows, real, areas)
        if args.sheet:
            print("sheet: " + ", ".join(str(p) for p in area_sheet(rows, tiles, real, areas, args.seed, args.sheet)))
    return 0


def print_by_statistic(rows, real) -> None:
    """Which statistic a score comes from, and whether a model follows each tile's amount of street.

    A tile's thirds are by its real street length; each model's layout of a tile is compared with
    that tile's real one (one layout per tile, in the same order as ``real``)."""
    from scipy.stats import spearmanr

    from streetlib.metrics import PAPER_METRICS, PAPER_SYMBOLS

    real_length = np.array([r["total_street_length_m"] for r in real])
    thirds = np.array_split(np.argsort(real_length, kind="stable"), 3)
    print("\n| checkpoint | " + " | ".join(f"W1/σ {PAPER_SYMBOLS[m]}" for m in PAPER_METRICS)
          + " | length / real: sparsest third | middle third | densest third | length: Spearman with the real |")
    print("| --- |" + " ---: |" * (len(PAPER_METRICS) + 4))
    for path, _, s in rows:
        length = np.array([r["total_street_length_m"] for r in s["synthesized_rows"]])
        ratios = [np.nanmean(length[t]) / real_length[t].mean() for t in thirds]
        rho = spearmanr(length, real_length, nan_policy="omit").statistic
        print(f"| {label(path)} | " + " | ".join(f"{s[f'w1_{m}']:.3f}" for m in PAPER_METRICS) + " | "
              + " | ".join(f"{r:.2f}" for r in ratios) + f" | {rho:.2f} |")
    print("\nreal mean length per third (m): " + ", ".join(f"{real_length[t].mean():.0f}" for t in thirds))


def print_by_area(rows, real, areas) -> None:
    """Junctions and street length per tile over the real, the validation score, and the share of
    tiles without a junction, over all tiles and area by area (most tiles first), one layout per tile."""
    from streetlib.quality import junction_free_share

    names = areas_by_size(areas)
    where = {"all": np.ones(len(areas), bool), **{name: np.array([a == name for a in areas]) for name in names}}
    print("\n| checkpoint | measure | " + " | ".join(f"{n} ({where[n].sum()})" for n in where) + " |")
    print("| --- | --- |" + " ---: |" * len(where))
    for metric, measure, digits in (("intersection_count", "junctions", 1), ("total_street_length_m", "length", 0)):
        truth = np.array([r[metric] for r in real], float)
        print(f"| real | {measure} per tile | " + " | ".join(f"{truth[m].mean():.{digits}f}" for m in where.values())
              + " |")
        for path, _, s in rows:
            drawn = np.array([r.get(metric, np.nan) for r in s["synthesized_rows"]], float)
            print(f"| {label(path)} | {measure} / real | " + " | ".join(
                f"{np.nanmean(drawn[m]) / truth[m].mean():.2f}" if truth[m].mean() else "-" for m in where.values()) + " |")
    for path, _, s in rows:  # each area's real tiles set the scale (σ) its distances are measured in
        print(f"| {label(path)} | score | " + " | ".join(f"{v:.3f}" for v in [s["score"]] + [
            s["area_scores"][name] for name in names]) + " |")
    for name, layouts in [("real", real)] + [(label(path), s["synthesized_rows"]) for path, _, s in rows]:
        print(f"| {name} | tiles without a junction | " + " | ".join(
            f"{junction_free_share([layouts[i] for i in np.flatnonzero(m)]):.2f}" for m in where.values()) + " |")
    print("\narea-balanced score (the mean of the areas' scores, each area weighing the same; an area without "
          "real streets has no scale and is left out): " + ", ".join(
              f"{label(path)} {s['area_balanced_score']:.3f}" for path, _, s in rows))


def areas_by_size(areas: list[str]) -> list[str]:
    """The distinct areas, most tiles first (ties by name)."""
    return sorted(set(areas), key=lambda a: (-areas.count(a), a))


def label(path: str) -> str:
    """A checkpoint's name for a table or figure: ``RUN STEP`` for a run's snapshot, else the file's name."""
    parts = Path(path).parts
    if len(parts) >= 4 and parts[-2] == "snapshots":
        return f"{parts[-4]} {int(Path(path).stem.split('_')[-1])}"
    return Path(path).name


def area_sheet(rows, tiles, real, areas, seed: int, out: str) -> list[Path]:
    """One tile per area, real streets beside each checkpoint's layout (drawn with the scores' seeds)."""
    from streetlib.plot import plot_sample_rows, save_figure

    length = np.array([r["total_street_length_m"] for r in real])
    names = areas_by_size(areas)[:8]
    sheet = []
    for name in names:
        members = np.flatnonzero(np.array(areas) == name)
        i = int(members[np.argmin(np.abs(length[members] - np.median(length[members])))])
        sheet.append({"label": f"{name} ({real[i]['intersection_count']:.0f} junctions)", "landuse": tiles[i].landuse,
                      "real": tiles[i].streets,
                      "samples": np.stack([synth.sample(tiles[i], n=1, seed=seed + i)[0] for _, synth, _ in rows])})
    fig = plot_sample_rows(sheet, max_samples=len(rows), titles=[label(path) for path, _, _ in rows], per_line=2)
    return save_figure(fig, out)


if __name__ == "__main__":
    sys.exit(main())
