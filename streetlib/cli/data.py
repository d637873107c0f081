"""``streetlib data build RECIPE --out DIR``, ``data download RECIPE``, ``data pack DIR --out FILE.npz`` and ``data show DIR``."""

from __future__ import annotations

import argparse
import dataclasses
import warnings
from pathlib import Path

from streetlib.errors import StreetlibError


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("data", help="build and inspect datasets")
    commands = parser.add_subparsers(dest="data_command", metavar="ACTION", required=True)

    build = commands.add_parser("build", help="build the dataset of a recipe")
    build.add_argument("recipe", help="recipe YAML, e.g. data_recipes/sample.yaml")
    build.add_argument("--out", required=True, help="output directory")
    build.add_argument("--quiet", action="store_true", help="no progress bar")
    build.add_argument(
        "--workers", type=_positive_int, default=None, metavar="N",
        help="local worker processes for the tiles (default: all cores; 1: serial)",
    )
    build.add_argument(
        "--scheduler", default=None, metavar="ADDRESS",
        help="run the tiles on this Dask distributed scheduler instead (e.g. tcp://host:8786; needs streetlib[dask])",
    )
    build.add_argument(
        "--hold-out", default=None, metavar="AREA[,AREA]",
        help="test on these whole areas and train on the others (split method 'areas'), instead of the recipe's split",
    )
    _add_source_options(build)
    build.set_defaults(func=run_build)

    download = commands.add_parser("download", help="download a recipe's remote sources into the cache")
    download.add_argument("recipe", help="recipe YAML, e.g. data_recipes/paper.yaml")
    download.add_argument("--quiet", action="store_true", help="no progress bars")
    _add_source_options(download)
    download.set_defaults(func=run_download)

    pack = commands.add_parser("pack", help="pack a dataset's training tiles into one compressed file for another machine")
    pack.add_argument("dataset", help="dataset directory (has manifest.json)")
    pack.add_argument("--out", required=True, help="the packed file, ending in .npz")
    pack.add_argument("--splits", nargs="+", default=["train", "val"], help="splits to keep (default: train val)")
    pack.add_argument("--coarse-px", type=_positive_int, default=4,
                      help="population and elevation kept at one value per N x N px (default 4)")
    pack.set_defaults(func=run_pack)

    show = commands.add_parser("show", help="figure of a few tiles of a dataset")
    show.add_argument("dataset", help="dataset directory (has manifest.json)")
    show.add_argument("--out", required=True, help="figure path (.png; a .pdf is written beside it)")
    show.add_argument("--tiles", type=int, default=4, help="number of tiles to show (default 4)")
    show.add_argument("--split", default="all", choices=["all", "train", "test"], help="which tiles")
    show.set_defaults(func=run_show)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _add_source_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--data-root", default=None, metavar="DIR",
        help="local folder holding the recipe's remote sources at their 'path' (read instead of downloading; "
        "default $STREETLIB_DATA_ROOT)",
    )
    parser.add_argument(
        "--cache", default=None, metavar="DIR",
        help="download cache (default $STREETLIB_CACHE or ~/.cache/streetlib)",
    )
    parser.add_argument(
        "--offline", action="store_true", default=None,
        help="never download: a source missing locally is an error naming its URL and where to put it",
    )


def run_build(args: argparse.Namespace) -> int:
    from streetlib.dataset import build_dataset
    from streetlib.recipe import load_recipe

    recipe = load_recipe(args.recipe)
    if args.hold_out:
        held_out = tuple(name.strip() for name in args.hold_out.split(",") if name.strip())
        split = dataclasses.replace(recipe.split, method="areas", test_areas=held_out)
        try:
            recipe = dataclasses.replace(recipe, split=split)
        except StreetlibError as error:
            raise StreetlibError(f"--hold-out: {error}") from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        manifest = build_dataset(
            recipe,
            args.out,
            progress=not args.quiet,
            workers=args.workers,
            scheduler=args.scheduler,
            cache_dir=args.cache,
            data_root=args.data_root,
            offline=args.offline,
        )
    for warning in caught:
        if issubclass(warning.category, UserWarning) and str(warning.message).startswith("area "):
            print(f"warning: {warning.message}")
    summary = manifest["summary"]
    flags = ", ".join(summary["flags"]) or "none"
    target = f" (target {summary['target_tiles']})" if summary.get("target_tiles") else ""
    print(
        f"{summary['tiles']} tiles{target} ({summary['train']} train, {summary['test']} test, "
        f"{str(summary['val']) + ' val, ' if 'val' in summary else ''}"
        f"{summary['buffer']} buffer), street pixels {summary['street_fraction']:.1%}, flags: {flags} -> {args.out}"
    )
    return 0


def run_download(args: argparse.Namespace) -> int:
    from streetlib.recipe import load_recipe
    from streetlib.sources.download import FetchOptions, fetch, remote_files

    recipe = load_recipe(args.recipe)
    options = FetchOptions(cache_dir=args.cache, data_root=args.data_root, offline=args.offline,
                           progress=not args.quiet)
    files = remote_files(recipe)
    seen: dict[str, str] = {}
    for area, kind, source in files:
        if source.url in seen:  # the three paper cities share the national files
            continue
        seen[source.url] = str(fetch(source, options, where=f"recipe {args.recipe}: area {area} ({kind})"))
        print(f"{kind:10s} {seen[source.url]}")
    total = sum(Path(p).stat().st_size for p in seen.values())
    print(f"{len(seen)} files, {total / 2**20:.1f} MiB, ready for `streetlib data build {args.recipe}`")
    return 0


def run_pack(args: argparse.Namespace) -> int:
    from streetlib.tileset import load_manifest, pack_dataset

    out = pack_dataset(args.dataset, args.out, splits=tuple(args.splits), coarse_px=args.coarse_px)
    tiles = len(load_manifest(out)["tiles"])
    print(f"{tiles} tiles ({', '.join(args.splits)}) in {out.stat().st_size / 2**20:.1f} MiB -> {out}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    from streetlib.plot import plot_tiles, save_figure

    figure = plot_tiles(args.dataset, n=args.tiles, split=args.split)
    written = save_figure(figure, args.out)
    print("wrote " + ", ".join(str(p) for p in written))
    return 0
