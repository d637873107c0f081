"""Design a whole region: time, memory, seams and connectivity.

    .venv/bin/python benchmarks/design_region.py --checkpoint runs/sample/cgan/last.pt \
        --recipe data_recipes/sample.yaml --bbox 26.930,60.520,26.970,60.540 -n 2

For each layout it reports the time of every stage, the peak resident memory,
the largest connected component's share of street length (real streets,
designed before repair, designed after repair), the share of streets on water,
and a seam score: the density of dead ends inside the bands where windows
overlap, divided by their density elsewhere (1 = no seam; a seam where
neighbouring windows disagree shows as streets stopping dead there, > 1). The
seam score is measured for our region-position dropout masks and for the naive
baseline with masks drawn independently per window.
"""

from __future__ import annotations

import argparse
import resource
import time
import warnings

import numpy as np

from streetlib.config import load_recipe
from streetlib.design import layout_graph, region_conditions, synthesize_region
from streetlib.extract import extract_graph
from streetlib.metrics import MetricWarning, largest_component_length_share
from streetlib.nn.autoencoder import SCALE
from streetlib.stitch import window_origins
from streetlib.synthesize import load_synthesizer


def overlap_bands(length_px: int, window_px: int, overlap_px: int) -> np.ndarray:
    """Boolean mask over ``length_px`` positions: inside a band where two windows overlap."""
    origins = window_origins(length_px, window_px, overlap_px)
    band = np.zeros(length_px, dtype=bool)
    for previous, current in zip(origins, origins[1:]):
        band[current : previous + window_px] = True
    return band


def seam_score(G, transform, shape, window_px: int, overlap_px: int) -> float:
    rows = overlap_bands(shape[0], window_px, overlap_px)
    cols = overlap_bands(shape[1], window_px, overlap_px)
    in_band = rows[:, None] | cols[None, :]
    dead = np.zeros(shape, dtype=bool)
    for node, degree in G.degree():
        if degree == 1:
            col, row = ~transform * (G.nodes[node]["x"], G.nodes[node]["y"])
            r, c = int(row), int(col)
            if 0 <= r < shape[0] and 0 <= c < shape[1]:
                dead[r, c] = True
    inside, outside = dead[in_band].sum() / in_band.sum(), dead[~in_band].sum() / max((~in_band).sum(), 1)
    return float(inside / outside) if outside > 0 else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--recipe", default="data_recipes/sample.yaml")
    parser.add_argument("--bbox", default="26.930,60.520,26.970,60.540", help="west,south,east,north")
    parser.add_argument("--area", default="kouvola")
    parser.add_argument("-n", type=int, default=2)
    parser.add_argument("--overlap", type=int, help="window overlap in px (default: a quarter window, as design)")
    parser.add_argument("--dropout", type=float, default=None, help="default: the rate G was trained with")
    args = parser.parse_args()
    warnings.simplefilter("ignore", MetricWarning)
    warnings.simplefilter("ignore", UserWarning)

    start = time.perf_counter()
    conditions = region_conditions(load_recipe(args.recipe), [float(v) for v in args.bbox.split(",")], area=args.area)
    t_conditions = time.perf_counter() - start
    synth = load_synthesizer(args.checkpoint)
    args.dropout = synth.dropout_rate(args.dropout)
    window = synth.profile.tile_size_px
    step = SCALE * 2**synth.profile.generator.down_blocks
    overlap = args.overlap if args.overlap is not None else max(step, (window // 4) // step * step)
    rows, cols = conditions.shape
    print(f"region {cols} x {rows} px = {conditions.area_km2:.1f} km², window {window} px, overlap {overlap} px")
    real = extract_graph(conditions.streets, transform=conditions.transform, crs=conditions.crs)
    print(f"conditions {t_conditions:.1f} s; real streets: largest component "
          f"{largest_component_length_share(real):.1%} of {sum(d['length'] for *_, d in real.edges(data=True)) / 1000:.1f} km, "
          f"seam score {seam_score(real, conditions.transform, conditions.shape, window, overlap):.2f}")
    print("| masks | layout | synth s | extract+repair s | LCC extracted | LCC repaired | seam score extracted | seam score repaired |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for region_masks in (True, False):
        for k in range(args.n):
            t0 = time.perf_counter()
            raster = synthesize_region(synth, conditions, n=1, dropout=args.dropout, seed=k, overlap_px=overlap,
                                       region_masks=region_masks, progress=False)[0]
            t1 = time.perf_counter()
            G, info = layout_graph(raster, conditions)
            t2 = time.perf_counter()
            unrepaired = extract_graph(raster, transform=conditions.transform, crs=conditions.crs)
            score = seam_score(unrepaired, conditions.transform, conditions.shape, window, overlap)
            print(f"| {'region' if region_masks else 'per window'} | {k} | {t1 - t0:.1f} | {t2 - t1:.1f} | "
                  f"{info['lcc_share_extracted']:.1%} | {info['lcc_share']:.1%} | {score:.2f} | "
                  f"{seam_score(G, conditions.transform, conditions.shape, window, overlap):.2f} |")
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
