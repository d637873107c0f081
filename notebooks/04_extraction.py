# ---
# jupyter:
#   jupytext:
#     cell_metadata_filter: tags,-all
#     formats: ipynb,py:percent
#     notebook_metadata_filter: kernelspec,jupytext,-jupytext.text_representation.jupytext_version
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 04 · Extraction: street image → street graph
#
# The paper ("Street Layout Graph Extraction") turns a synthesized street image into a
# planar graph in six steps: threshold at 127; morphological dilation (removes tiny
# holes, stray segments, doubled streets); Zhang–Suen skeleton, (a); a skeleton pixel is a
# vertex if it has one neighbour, more than two, or two that are not in line with it, (b);
# edges join adjacent vertices, giving $G_s$, (c); the longest edge of every isosceles
# right triangle at a corner is dropped, (d); redundant vertices are removed and their
# edges merged, (e)–(f).
#
# `streetlib.extract.extract_steps` keeps every intermediate. `method="paper"` runs exactly
# these steps; the default `method="streetlib"` adds repairs for the ways they fail on real
# streets (border forks, X crossings that skeletonise into two T junctions, spurs at thick
# junctions, pixel staircases). We draw the steps for a synthesized image, then measure how
# faithful each method is where the truth is known: real tiles, whose street raster was burnt
# from OpenStreetMap centre lines, extracted and compared with the graph of those lines.

# %% tags=["parameters"]
data_dir = "data/sample"  # dataset built by 01_dataset
profile = "configs/sample.yaml"  # training profile (only for its held-out split name)
run_dir = "runs/sample"  # RUN/cgan/last.pt synthesizes the image of the figure
device = "auto"  # auto, cpu or cuda
n_samples = 8  # synthesized candidates for the figure; the one with most street is drawn
n_tiles = 12  # real tiles in the round-trip table
dropout = None  # inference dropout rate (None: the rate G was trained with; the paper samples at 0.95)
seed = 0  # seeds the synthesized image and the choice of tiles
figures_dir = "figures"  # PNG + PDF of every figure go here

# %%
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from streetlib.dataset import tile_street_graphs
from streetlib.extract import extract_graph, extract_steps
from streetlib.fidelity import compare_graphs
from streetlib.notebook import from_repository, show, show_table, spread
from streetlib.plot import plot_extraction_steps
from streetlib.profile import load_profile
from streetlib.synthesize import load_synthesizer
from streetlib.tileset import load_manifest, read_tile, tile_ids

from_repository()  # the parameters' paths start at the repository root; JupyterLab runs kernels in notebooks/

manifest = load_manifest(data_dir)
split = load_profile(profile).loader.select_split
held_out = tile_ids(manifest, split) or tile_ids(manifest)

# %% [markdown]
# ## The paper's figure: steps (a)–(f) on a synthesized image
#
# The conditions of one held-out tile, `n_samples` synthesized layouts, the one with the
# most street pixels drawn through every step (paper method; the street graph of the
# default method is summarised below it).

# %%
synth = load_synthesizer(Path(run_dir) / "cgan" / "last.pt", device=device)
dropout = synth.dropout_rate(dropout)
rng = np.random.default_rng(seed)
tile = read_tile(data_dir, held_out[int(rng.integers(len(held_out)))], manifest)
samples = synth.sample(tile, n=n_samples, dropout=dropout, seed=seed)
image = samples[int(np.argmax((samples > 127).sum(axis=(1, 2))))]
paper_steps = extract_steps(image, transform=tile.transform, crs=tile.crs, method="paper")
show(plot_extraction_steps(paper_steps, image=image, landuse=tile.landuse,
                           title=f"extraction of a layout synthesized for {tile.id} (method='paper')"),
     "04_extraction_steps", figures_dir=figures_dir)
ours = extract_graph(image, transform=tile.transform, crs=tile.crs)
print(f"paper method: {paper_steps.graph.number_of_nodes()} vertices, {paper_steps.graph.number_of_edges()} edges; "
      f"streetlib method: {ours.number_of_nodes()} vertices, {ours.number_of_edges()} edges")

# %% [markdown]
# ## Round trip on real tiles
#
# For `n_tiles` tiles: the true graph of the OSM centre lines clipped to the tile
# (`streetlib.graph.graph_from_lines`), the tile's street raster extracted by both methods,
# and `streetlib.fidelity.compare_graphs`: APLS (path-length similarity, 1 = identical),
# intersection F1 within 10 m and 20 m, dead-end F1, and the relative error of total street
# length. `benchmarks/extraction_roundtrip.py` runs the same comparison on more cities.

# %%
picked = spread(sorted(tile_ids(manifest), key=lambda t: rng.random()), n_tiles)
truth = tile_street_graphs(data_dir, picked, manifest)
rows = []
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for tile_id, G_true in truth.items():
        real = read_tile(data_dir, tile_id, manifest)
        bounds = next(t["bounds"] for t in manifest["tiles"] if t["id"] == tile_id)
        for method in ("paper", "streetlib"):
            G = extract_graph(real.streets, transform=real.transform, crs=real.crs, method=method)
            rows.append({"tile": tile_id, "method": method, **compare_graphs(G_true, G, bounds=tuple(bounds))})
roundtrip = pd.DataFrame(rows)
columns = ["apls", "intersection_f1_10m", "intersection_f1_20m", "dead_end_f1", "length_error"]
if len(roundtrip):
    summary = roundtrip.groupby("method")[columns].mean()
    summary["tiles"] = roundtrip.groupby("method")["tile"].nunique()
    show_table(summary, caption=f"round-trip fidelity, mean over {summary['tiles'].max()} real tiles (1 = perfect; length error signed)")
    show_table(roundtrip.set_index(["tile", "method"])[columns], caption="per tile")
else:
    print("no tile of this dataset has a local OSM file to compare with (areas given by place/bbox)")

# %% [markdown]
# ## Round-trip scores per tile
#
# Each dot is a tile; a method above the diagonal is the more faithful on that tile.

# %%
import matplotlib.pyplot as plt

fig, axes = plt.subplots(1, 3, figsize=(10, 3.3))
for ax, column in zip(axes, ["apls", "intersection_f1_20m", "length_error"]):
    if len(roundtrip):
        wide = roundtrip.pivot(index="tile", columns="method", values=column)
        ax.scatter(wide["paper"], wide["streetlib"], s=14)
        lo = float(np.nanmin(wide.to_numpy())) if np.isfinite(wide.to_numpy()).any() else 0.0
        hi = float(np.nanmax(wide.to_numpy())) if np.isfinite(wide.to_numpy()).any() else 1.0
        ax.plot([lo, hi], [lo, hi], color="0.6", linewidth=0.8)
    ax.set_xlabel(f"{column}, method='paper'")
    ax.set_ylabel(f"{column}, method='streetlib'")
fig.tight_layout()
show(fig, "04_extraction_roundtrip", figures_dir=figures_dir)
