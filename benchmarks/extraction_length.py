"""Where the extraction loses street length: the default with one repair step switched off at a time.

On the round-trip tiles (``benchmarks/extraction_roundtrip.py``: real OSM streets burned at 3 px,
5 m/px), each variant of ``streetlib.extract``'s default is scored against both truths: the raw
one (total length error) and the held-once one (median absolute length error per tile,
intersection F1 within 20 m). A step that loses length shows as a length error closer to 0 when
it is switched off; the price of switching it off shows in the F1, and whether the length it
loses is real shows in the shares of true length near an extracted street and of extracted length
near a true one.

    .venv/bin/python benchmarks/extraction_length.py [--quick] [--variants default no-spurs ...]
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent))
from extraction_roundtrip import benchmark_tiles, held_once_scores  # noqa: E402

from streetlib.extract import extract_graph  # noqa: E402
from streetlib.fidelity import length_share_near, node_scores  # noqa: E402

#: within a stroke's half-width and a bit: where the length a step adds is real (both shares rise) or not
NEAR_M = 5.0
VARIANTS = {
    "default": {},
    "no-spurs": {"min_spur_m": 0.0},
    "no-end-snapping": {"snap_border_px": 0},
    "no-junction-merging": {"cluster_junctions": False, "junction_merge_m": 0.0},
    "no-junction-shift": {"junction_shift_m": 0.0},
    "no-smoothing": {"smooth_iterations": 0},
    "no-simplification": {"simplify_m": 0.0},
    "simplify-1m": {"simplify_m": 1.0},
    "simplify-1.5m": {"simplify_m": 1.5},
    "no-hole-or-speck-removal": {"min_hole_px": 0, "min_speck_px": 0},
    "holes-under-2px": {"min_hole_px": 2},
    "holes-under-8px": {"min_hole_px": 8},
    "junction-merge-15m": {"junction_merge_m": 15.0},
    "previous-default": {"min_hole_px": 8, "junction_merge_m": 15.0},
    "no-smoothing-simplify-1.5m": {"smooth_iterations": 0, "simplify_m": 1.5},
    "no-smoothing-simplify-3.5m": {"smooth_iterations": 0, "simplify_m": 3.5},
    "no-smoothing-no-simplification": {"smooth_iterations": 0, "simplify_m": 0.0},
    "junction-merge-20m": {"junction_merge_m": 20.0},
    "junction-shift-25m": {"junction_shift_m": 25.0},
    "spurs-25m": {"min_spur_m": 25.0},
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="three shared cities, two tiles each")
    parser.add_argument("--max-per-city", type=int, default=6)
    parser.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    args = parser.parse_args(argv)

    tiles = benchmark_tiles(args.quick, args.max_per_city)
    rows = []
    for tile in tiles:
        true_length = sum(float(d["length"]) for *_, d in tile.truth.edges(data=True))
        for name in args.variants:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                G = extract_graph(tile.image, transform=tile.transform, crs=tile.crs, **VARIANTS[name])
            length = sum(float(d["length"]) for *_, d in G.edges(data=True))
            vertices = int(shapely.get_num_coordinates([d["geometry"] for *_, d in G.edges(data=True)]).sum())
            rows.append({"tile": tile.name, "variant": name, "length_true_m": true_length, "length_pred_m": length, "vertices": vertices,
                         "f1_20m": node_scores(tile.truth, G, kind="intersection", radius_m=20.0)["f1"],
                         "true_found": length_share_near(tile.truth, G, NEAR_M),
                         "extracted_real": length_share_near(G, tile.truth, NEAR_M),
                         **held_once_scores(tile, G)})
    table = pd.DataFrame(rows)
    print(f"{len(tiles)} tiles\n")
    print("| variant | raw truth: length error | F1@20 m | held-once truth: median abs length error | F1@20 m | "
          f"length vs default | true length within {NEAR_M:g} m of extracted | extracted within {NEAR_M:g} m of true | "
          "vertices per km |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    default_length = table.loc[table["variant"] == "default", "length_pred_m"].sum()
    for name in args.variants:
        t = table[table["variant"] == name]
        raw = t["length_pred_m"].sum() / t["length_true_m"].sum() - 1
        print(f"| {name} | {100 * raw:+.1f} % | {t['f1_20m'].mean():.3f} | "
              f"{100 * np.abs(t['held_length_error']).median():.1f} % | {t['held_intersection_f1_20m'].mean():.3f} | "
              f"{100 * (t['length_pred_m'].sum() / default_length - 1):+.2f} % | {t['true_found'].mean():.3f} | "
              f"{t['extracted_real'].mean():.3f} | {t['vertices'].sum() / t['length_pred_m'].sum() * 1000:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
