"""Design a whole region: time, memory, seams and connectivity.

    .venv/bin/python benchmarks/design_region.py --checkpoint runs/sample/cgan/last.pt \
        --recipe data_recipes/sample.yaml --bbox 26.930,60.520,26.970,60.540 -n 2

For each layout it reports the time of every stage, the peak resident memory,
the largest connected component's share of street length (real streets,
designed before repair, designed after repair), the street pixel share, and a
seam score: the density of dead ends inside bands along the borders where
tiles meet, divided by their density elsewhere (1 = no seam; a seam where
neighbouring tiles disagree shows as streets stopping dead there, > 1).

Two ways of generating the region are compared: ours (``synthesize_region``:
tiles that agree with one pass, :mod:`streetlib.regions`; scored on bands
``--band`` px wide centred on its tile borders, tiles of ``--core`` px) and
the naive baseline it replaced (windows of the model's tile size overlapping
by a quarter, each generated on its own with its own dropout masks and
instance-norm statistics, crossfaded; scored on its overlap bands).
``--figure PATH`` draws real streets, ours and the baseline side by side over
land use (our tile borders red, the baseline's overlap bands blue).
"""

from __future__ import annotations

import argparse
import resource
import time
import warnings

import numpy as np
import torch

from streetlib.design import encode_region, layout_graph, region_conditions, synthesize_region
from streetlib.extract import extract_graph
from streetlib.metrics import MetricWarning, largest_component_length_share
from streetlib.plot import save_figure, streets_over_land_use
from streetlib.recipe import load_recipe
from streetlib.regions import window_origins
from streetlib.synthesize import load_synthesizer


def overlap_bands(length_px: int, window_px: int, overlap_px: int) -> np.ndarray:
    """Boolean mask over ``length_px`` positions: inside a band where two windows overlap."""
    origins = window_origins(length_px, window_px, overlap_px)
    band = np.zeros(length_px, dtype=bool)
    for previous, current in zip(origins, origins[1:]):
        band[current : previous + window_px] = True
    return band


def border_bands(length_px: int, core_px: int, band_px: int) -> np.ndarray:
    """Boolean mask over ``length_px`` positions: within ``band_px / 2`` of a border between tile cores."""
    band = np.zeros(length_px, dtype=bool)
    for border in range(core_px, length_px, core_px):
        band[max(0, border - band_px // 2) : border + band_px // 2] = True
    return band


def seam_score(G, transform, rows: np.ndarray, cols: np.ndarray) -> float:
    in_band = rows[:, None] | cols[None, :]
    dead = np.zeros(in_band.shape, dtype=bool)
    for node, degree in G.degree():
        if degree == 1:
            col, row = ~transform * (G.nodes[node]["x"], G.nodes[node]["y"])
            r, c = int(row), int(col)
            if 0 <= r < in_band.shape[0] and 0 <= c < in_band.shape[1]:
                dead[r, c] = True
    inside, outside = dead[in_band].sum() / in_band.sum(), dead[~in_band].sum() / max((~in_band).sum(), 1)
    return float(inside / outside) if outside > 0 else float("nan")


def crossfade_weights(window_px: int, overlap_px: int) -> np.ndarray:
    """1 inside the window, a cosine ramp over ``overlap_px`` at each edge, never 0."""
    ramp = np.ones(window_px)
    t = (np.arange(overlap_px) + 0.5) / overlap_px
    ramp[:overlap_px] = 0.5 - 0.5 * np.cos(np.pi * t)
    ramp[-overlap_px:] = ramp[:overlap_px][::-1]
    ramp = np.maximum(ramp, 1e-3)
    return np.outer(ramp, ramp)


def crossfaded_windows(synth, conditions, *, rate: float, seed: int, window_px: int, overlap_px: int) -> np.ndarray:
    """The baseline: each window generated alone (own masks, own statistics), outputs crossfaded."""
    rows, cols = conditions.shape
    encoded = encode_region(synth, conditions)
    height, width = encoded.shape[1:]
    weights = crossfade_weights(window_px, overlap_px)
    total, weight_sum = np.zeros((height, width)), np.zeros((height, width))
    for r in window_origins(height, window_px, overlap_px):
        for c in window_origins(width, window_px, overlap_px):
            masks = torch.Generator().manual_seed(seed * 1_000_003 + r * 7919 + c)
            with torch.no_grad(), synth.generator.sampling(rate, "all" if rate > 0 else "none", masks):
                y = synth.generator(synth.encoder(encoded[:, r : r + window_px, c : c + window_px][None]))
            total[r : r + window_px, c : c + window_px] += weights * (y[0, 0].numpy() + 1) / 2
            weight_sum[r : r + window_px, c : c + window_px] += weights
    return np.round((total / weight_sum)[:rows, :cols].clip(0, 1) * 255).astype(np.uint8)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--recipe", default="data_recipes/sample.yaml")
    parser.add_argument("--bbox", default="26.930,60.520,26.970,60.540", help="west,south,east,north")
    parser.add_argument("--area", default="kouvola")
    parser.add_argument("-n", type=int, default=2)
    parser.add_argument("--core", type=int, help="our tile core in px (default: the model's tile size)")
    parser.add_argument("--band", type=int, help="seam band width in px (default: the baseline's overlap)")
    parser.add_argument("--dropout", type=float, default=None, help="default: the rate G was trained with")
    parser.add_argument("--figure", help="save real / ours / crossfade (layout 0) over land use here (PNG + PDF)")
    args = parser.parse_args()
    warnings.simplefilter("ignore", MetricWarning)
    warnings.simplefilter("ignore", UserWarning)

    start = time.perf_counter()
    conditions = region_conditions(load_recipe(args.recipe), [float(v) for v in args.bbox.split(",")], area=args.area)
    t_conditions = time.perf_counter() - start
    synth = load_synthesizer(args.checkpoint)
    rate = synth.dropout_rate(args.dropout)
    window = synth.profile.tile_size_px
    step = synth.step_px
    overlap = max(step, (window // 4) // step * step)
    core, band = args.core or window, args.band or overlap
    rows, cols = conditions.shape
    ours_bands = border_bands(rows, core, band), border_bands(cols, core, band)
    baseline_bands = overlap_bands(rows, window, overlap), overlap_bands(cols, window, overlap)
    print(f"region {cols} x {rows} px = {conditions.area_km2:.1f} km², ours: tiles of {core} px, scored on "
          f"{band} px bands at their borders; baseline: {window} px windows overlapping by {overlap} px; dropout {rate}")
    real = extract_graph(conditions.streets, transform=conditions.transform, crs=conditions.crs)
    print(f"conditions {t_conditions:.1f} s; real streets: {np.mean(conditions.streets > 127):.1%} of pixels, "
          f"largest component {largest_component_length_share(real):.1%} of "
          f"{sum(d['length'] for *_, d in real.edges(data=True)) / 1000:.1f} km, seam score "
          f"{seam_score(real, conditions.transform, *ours_bands):.2f} (our bands) / "
          f"{seam_score(real, conditions.transform, *baseline_bands):.2f} (baseline bands)")
    print("| method | layout | synth s | extract+repair s | street px | LCC extracted | LCC repaired "
          "| seam score extracted | seam score repaired |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    first = {}
    for method in ("ours", "crossfade"):
        for k in range(args.n):
            t0 = time.perf_counter()
            if method == "ours":
                raster = synthesize_region(synth, conditions, n=1, dropout=rate, seed=k, core_px=core, progress=False)[0]
            else:
                raster = crossfaded_windows(synth, conditions, rate=rate, seed=k, window_px=window, overlap_px=overlap)
            t1 = time.perf_counter()
            first.setdefault(method, raster)
            G, info = layout_graph(raster, conditions)
            t2 = time.perf_counter()
            unrepaired = extract_graph(raster, transform=conditions.transform, crs=conditions.crs)
            bands = ours_bands if method == "ours" else baseline_bands
            print(f"| {method} | {k} | {t1 - t0:.1f} | {t2 - t1:.1f} | {np.mean(raster > 127):.1%} | "
                  f"{info['lcc_share_extracted']:.1%} | {info['lcc_share']:.1%} | "
                  f"{seam_score(unrepaired, conditions.transform, *bands):.2f} | "
                  f"{seam_score(G, conditions.transform, *bands):.2f} |", flush=True)
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    if args.figure:
        save_figure(seam_figure(conditions, first, core, window, overlap), args.figure)


def seam_figure(conditions, rasters: dict, core_px: int, window_px: int, overlap_px: int):
    """Real streets, ours and the crossfade over land use, with each method's tile borders drawn."""
    import matplotlib.pyplot as plt

    panels = [("real streets", conditions.streets, [], []), ("ours: tiles that agree", rasters["ours"],
              list(range(core_px, max(conditions.shape), core_px)), []),
              ("baseline: crossfaded windows", rasters["crossfade"], [],
               window_origins(max(conditions.shape), window_px, overlap_px)[1:])]
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.4), constrained_layout=True)
    for ax, (title, raster, borders, overlaps) in zip(axes, panels):
        ax.imshow(streets_over_land_use(raster, conditions.landuse), interpolation="nearest")
        for b in borders:
            ax.axhline(b, color="tab:red", lw=0.6, alpha=0.6)
            ax.axvline(b, color="tab:red", lw=0.6, alpha=0.6)
        for o in overlaps:
            for edge in (o, o + overlap_px):
                ax.axhline(edge, color="tab:blue", lw=0.4, alpha=0.4)
                ax.axvline(edge, color="tab:blue", lw=0.4, alpha=0.4)
        ax.set(title=title, xticks=[], yticks=[], xlim=(0, conditions.shape[1]), ylim=(conditions.shape[0], 0))
    return fig


if __name__ == "__main__":
    main()
