"""Time the dataset build of a recipe: tiles per second and peak memory.

    .venv/bin/python benchmarks/dataset_build.py [--recipe data_recipes/sample.yaml] [--repeats 3] [--workers 1]

Prints a Markdown table row set for benchmarks/RESULTS.md. Peak memory is the
process's maximum resident set size (includes the Python interpreter and
imported libraries, about 300 MB of it).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import tempfile
import time
import warnings

from streetlib.dataset import build_dataset
from streetlib.recipe import load_recipe


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recipe", default="data_recipes/sample.yaml")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=1, help="tile workers (default 1: serial)")
    args = parser.parse_args()
    recipe = load_recipe(args.recipe)
    seconds, tiles = [], 0
    warnings.simplefilter("ignore", UserWarning)
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            manifest = build_dataset(recipe, out, progress=False, workers=args.workers)
            seconds.append(time.perf_counter() - start)
            tiles = manifest["summary"]["tiles"]
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    best, median = min(seconds), statistics.median(seconds)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"| recipe | workers | tiles | tile px | build s (median of {args.repeats}) | tiles/s | peak RSS MB |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    print(f"| {recipe.name} | {args.workers} | {tiles} | {recipe.tile_size_px} | {median:.1f} (best {best:.1f}) | "
          f"{tiles / median:.1f} | {peak_mb:.0f} |")


if __name__ == "__main__":
    main()
