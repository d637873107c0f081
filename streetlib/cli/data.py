"""``streetlib data build RECIPE --out DIR`` and ``streetlib data show DIR``."""

from __future__ import annotations

import argparse
import warnings


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("data", help="build and inspect datasets")
    commands = parser.add_subparsers(dest="data_command", metavar="ACTION", required=True)

    build = commands.add_parser("build", help="build the dataset of a recipe")
    build.add_argument("recipe", help="recipe YAML, e.g. data_recipes/sample.yaml")
    build.add_argument("--out", required=True, help="output directory")
    build.add_argument("--quiet", action="store_true", help="no progress bar")
    build.set_defaults(func=run_build)

    show = commands.add_parser("show", help="figure of a few tiles of a dataset")
    show.add_argument("dataset", help="dataset directory (has manifest.json)")
    show.add_argument("--out", required=True, help="figure path (.png; a .pdf is written beside it)")
    show.add_argument("--tiles", type=int, default=4, help="number of tiles to show (default 4)")
    show.add_argument("--split", default="all", choices=["all", "train", "test"], help="which tiles")
    show.set_defaults(func=run_show)


def run_build(args: argparse.Namespace) -> int:
    from streetlib.config import load_recipe
    from streetlib.dataset import build_dataset

    recipe = load_recipe(args.recipe)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        manifest = build_dataset(recipe, args.out, progress=not args.quiet)
    for warning in caught:
        if issubclass(warning.category, UserWarning) and str(warning.message).startswith("area "):
            print(f"warning: {warning.message}")
    summary = manifest["summary"]
    flags = ", ".join(summary["flags"]) or "none"
    print(
        f"{summary['tiles']} tiles ({summary['train']} train, {summary['test']} test, {summary['buffer']} buffer), "
        f"street pixels {summary['street_fraction']:.1%}, flags: {flags} -> {args.out}"
    )
    return 0


def run_show(args: argparse.Namespace) -> int:
    from streetlib.plot import plot_tiles, save_figure

    figure = plot_tiles(args.dataset, n=args.tiles, split=args.split)
    written = save_figure(figure, args.out)
    print("wrote " + ", ".join(str(p) for p in written))
    return 0
