"""How fast the explore app answers a click on Design, and whether it stays responsive meanwhile.

    .venv/bin/python benchmarks/explore_speed.py --bbox 26.93,60.52,26.97,60.54 -n 2 --repeats 3

For each repeat a fresh app (``streetlib.explore``, nothing cached in the app: the region is read
and the model loaded again) is clicked as the Design button does (``Explorer.start``, a worker
thread), and the main thread, which in Jupyter handles the widgets, polls every 10 ms. Reported:
seconds from the click to the first layout on the map and to the last, and the longest the main
thread waited for its 10 ms tick while the design ran (how long the worker held the interpreter;
a widget event waits at most that long). The first repeat also pays for the process's first reads
of the OSM file and the model (the operating system's cache is warm after it).
"""

from __future__ import annotations

import argparse
import os
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--recipe", default="data_recipes/sample.yaml")
    parser.add_argument("--area", default="kouvola")
    parser.add_argument("--bbox", default="26.93,60.52,26.97,60.54")
    parser.add_argument("--model", default="world")
    parser.add_argument("-n", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    import torch

    from streetlib.explorer import explore

    print(f"{os.cpu_count()} CPUs, torch {torch.get_num_threads()} threads; {args.bbox}, {args.n} layouts")
    print("| repeat | first layout on the map (s) | all layouts (s) | longest wait of the widget thread (ms) | status |")
    print("| ---: | ---: | ---: | ---: | --- |")
    for repeat in range(args.repeats):
        app = explore(args.recipe, area=args.area, bbox=args.bbox, model=args.model, n=args.n)
        click = time.perf_counter()
        worker = app.start()
        first, longest, tick = None, 0.0, time.perf_counter()
        while worker.is_alive():
            time.sleep(0.01)
            now = time.perf_counter()
            longest, tick = max(longest, now - tick - 0.01), now
            if first is None and app.layouts:
                first = now - click
        total = time.perf_counter() - click
        first = total if first is None else first
        print(f"| {repeat + 1} | {first:.1f} | {total:.1f} | {1000 * longest:.0f} | {app.status.value[:60]} |")


if __name__ == "__main__":
    main()
