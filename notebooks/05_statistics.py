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
# # 05 · Statistics: real vs synthesized layouts
#
# The paper ("Statistical Evaluation", after Sawsan 2014) scores each layout by five
# statistics of its graph and compares their distributions over real and synthesized
# layouts (its figure: real orange, synthesized blue):
#
# * topology — connectivity index $t_{ci}$ (mean degree of the vertices whose degree is not
#   2) and intersection density $t_{id}$ (vertices of degree > 2 per patch);
# * geometry — total street length $g_{sl}$, transportation convenience $g_{tc}$ (mean
#   $d_E/d_D$ over random vertex pairs more than 250 m apart; unreachable counts 0) and metric
#   reach $g_{mr}$ (street length reachable within 500 m of network distance).
#
# The paper reads its figure by eye. We also give a table (means, Wasserstein distance,
# Kolmogorov–Smirnov test), condition adherence numbers (street share on water, street
# density per land use, population–street correlation: the paper's visual claims as
# numbers) and the case the paper discusses: a synthesized layout that falls apart into
# pieces because it lacks a bridge-like street, which lowers $t_{ci}$ and $g_{tc}$.
#
# Both sets go through the same extraction (`streetlib.extract`, default method), so a
# difference comes from the generator, not from how graphs are made.

# %% tags=["parameters"]
data_dir = "data/sample"  # dataset built by 01_dataset
profile = "configs/sample.yaml"  # training profile (for its held-out split name)
run_dir = "runs/sample"  # RUN/cgan/last.pt synthesizes the layouts
device = "auto"  # auto, cpu or cuda
n_tiles = 32  # held-out condition tiles (None: all)
n_samples = 8  # synthesized layouts per condition tile
dropout = None  # inference dropout rate (None: the rate G was trained with; the paper samples at 0.95)
seed = 0  # seeds the samples and the metric's random vertex pairs
model = "world"  # the shipped model, scored on its test tiles next to this run's (None: skip)
figures_dir = "figures"  # PNG + PDF of every figure go here

# %%
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from streetlib.adherence import condition_adherence
from streetlib.extract import extract_graph
from streetlib.metrics import PAPER_METRICS, MetricWarning, compare_sets, layout_metrics
from streetlib.notebook import from_repository, show, show_table, spread
from streetlib.plot import draw_graph, plot_metric_distributions, streets_over_land_use
from streetlib.profile import load_profile
from streetlib.repair import repair_connectivity, water_geometry
from streetlib.synthesize import load_synthesizer
from streetlib.tileset import load_manifest, read_tile, tile_ids

from_repository()  # the parameters' paths start at the repository root; JupyterLab runs kernels in notebooks/

warnings.simplefilter("ignore", MetricWarning)
manifest = load_manifest(data_dir)
split = load_profile(profile).loader.select_split
condition_tiles = tile_ids(manifest, split) or tile_ids(manifest)
if n_tiles is not None:
    condition_tiles = spread(condition_tiles, n_tiles)
area_km2 = (manifest["tile_size_px"] * manifest["resolution_m"] / 1000) ** 2
synth = load_synthesizer(Path(run_dir) / "cgan" / "last.pt", device=device)
dropout = synth.dropout_rate(dropout)
print(f"{len(condition_tiles)} held-out tiles ({split}) x {n_samples} samples, dropout {dropout}, tile {area_km2:.2f} km²")

# %% [markdown]
# ## Score every layout
#
# One row per layout: the paper's five statistics (plus extras such as the share of street
# length in the largest connected piece) and the condition adherence numbers.

# %%
rows, graphs = [], {}
for i, tile_id in enumerate(condition_tiles):
    tile = read_tile(data_dir, tile_id, manifest)
    conditions = dict(landuse=tile.landuse, population=tile.population, elevation=tile.elevation, transform=tile.transform)
    layouts = [("real", 0, tile.streets)] + [
        ("synthesized", k, s) for k, s in enumerate(synth.sample(tile, n=n_samples, dropout=dropout, seed=seed + i))
    ]
    for kind, k, raster in layouts:
        G = extract_graph(raster, transform=tile.transform, crs=tile.crs)
        graphs[(tile_id, kind, k)] = (G, raster)
        row = {"tile": tile_id, "set": kind, "sample": k}
        row.update(layout_metrics(G, seed=seed, area_km2=area_km2, extras=True))
        row.update(condition_adherence(raster, resolution_m=manifest["resolution_m"], **conditions))
        rows.append(row)
scores = pd.DataFrame(rows)
real, synthesized = scores[scores["set"] == "real"], scores[scores["set"] == "synthesized"]
print(f"{len(real)} real and {len(synthesized)} synthesized layouts scored")

# %% [markdown]
# ## The paper's figure: distributions of the five statistics

# %%
show(plot_metric_distributions(real, synthesized, bins=15), "05_statistics_distributions", figures_dir=figures_dir)

# %% [markdown]
# ## Comparison table
#
# Means and standard deviations per set; `wasserstein_normalised` is the Wasserstein-1
# distance between the two distributions in units of the real standard deviation (0 = same
# distribution); `ks_pvalue` small means the distributions differ.

# %%
extras = ["dead_end_share", "largest_component_length_share", "orientation_entropy", "block_count"]
table = compare_sets(real, synthesized, metrics=[*PAPER_METRICS, *[m for m in extras if m in scores]])
show_table(table[["real_mean", "real_std", "synthesized_mean", "synthesized_std", "wasserstein_normalised", "ks_pvalue", "real_n", "synthesized_n"]],
           caption="real vs synthesized, paper metrics then extras")

# %% [markdown]
# ## Condition adherence
#
# The paper's visual claims — no streets on water, sparse streets in parks, dense streets
# where people live — as numbers (`streetlib.adherence`): share of street length on water,
# street density (km/km²) per land-use class, Spearman correlation of street density with
# population density over 160 m cells. A good generator matches the real column.

# %%
adherence = [c for c in scores.columns if c.startswith(("water_", "street_density_", "population_street", "slope_street"))]
adherence = [c for c in adherence if scores[c].notna().any()]
show_table(compare_sets(real, synthesized, metrics=adherence)[["real_mean", "synthesized_mean", "wasserstein", "real_n", "synthesized_n"]],
           caption="condition adherence, real vs synthesized (NaN: class absent from the tiles)")

# %% [markdown]
# ## Falls apart without bridges
#
# The paper: "some of the synthesized street layouts lack a bridge-like structure ... the
# layout is divided into two separate pieces ... Consequently, we observe a reduction in both
# connectivity index and transportation convenience." We pick the synthesized layout whose
# largest connected piece holds the smallest share of its street length (among layouts with
# at least 1 km of street), draw its pieces in colours, and repair it with
# `streetlib.repair.repair_connectivity` (dead ends joined, pieces bridged; new links red) to
# show how much of the loss the missing links explain.

# %%
candidates = synthesized[synthesized["total_street_length_m"] >= 1000]
if candidates.empty:
    candidates = synthesized
worst = candidates.sort_values(["largest_component_length_share", "total_street_length_m"], ascending=[True, False]).iloc[0]
tile = read_tile(data_dir, worst["tile"], manifest)
G_broken, raster = graphs[(worst["tile"], "synthesized", int(worst["sample"]))]
G_real, _ = graphs[(worst["tile"], "real", 0)]
G_repaired = repair_connectivity(G_broken, water=water_geometry(tile.landuse, tile.transform))
case = pd.DataFrame({
    "real": layout_metrics(G_real, seed=seed, area_km2=area_km2, extras=True),
    "synthesized": layout_metrics(G_broken, seed=seed, area_km2=area_km2, extras=True),
    "synthesized, repaired": layout_metrics(G_repaired, seed=seed, area_km2=area_km2, extras=True),
}).loc[[*PAPER_METRICS, "largest_component_length_share", "dead_end_share"]]
fig, axes = plt.subplots(1, 4, figsize=(13, 3.6))
axes[0].imshow(streets_over_land_use(tile.streets, tile.landuse), interpolation="nearest")
axes[0].set_title(f"real {tile.id}", fontsize=9)
axes[1].imshow(streets_over_land_use(raster, tile.landuse), interpolation="nearest")
axes[1].set_title(f"synthesized (sample {int(worst['sample'])})", fontsize=9)
draw_graph(axes[2], G_broken, landuse=tile.landuse, transform=tile.transform, by_component=True)
axes[2].set_title(f"its graph: largest piece {worst['largest_component_length_share']:.0%} of length", fontsize=9)
draw_graph(axes[3], G_repaired, landuse=tile.landuse, transform=tile.transform, highlight="repair")
axes[3].set_title("repaired (new links red)", fontsize=9)
for ax in axes[:2]:
    ax.set_xticks([])
    ax.set_yticks([])
fig.tight_layout()
show(fig, "05_statistics_no_bridges", figures_dir=figures_dir)
show_table(case, caption="the case: metrics of the real layout, the broken synthesized one, and after repair")

# %% [markdown]
# Across the whole synthesized set: layouts in more pieces have lower connectivity and
# convenience (each dot a layout).

# %%
fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
for ax, metric in zip(axes, ["connectivity_index", "transportation_convenience"]):
    for kind, colour in (("real", "tab:orange"), ("synthesized", "tab:blue")):
        part = scores[scores["set"] == kind]
        ax.scatter(part["largest_component_length_share"], part[metric], s=10, alpha=0.6, color=colour, label=kind)
    ax.set_xlabel("share of street length in the largest piece")
    ax.set_ylabel(metric)
axes[0].legend(frameon=False, fontsize="small")
fig.tight_layout()
show(fig, "05_statistics_pieces", figures_dir=figures_dir)

# %% [markdown]
# ## The shipped model on cities it never saw
#
# The same statistics for the shipped model on the 16 tiles of its test areas that ship with
# it (`streetlib.models.load_test_tiles`), `n_samples` layouts each, next to this run's model on the
# same tiles (`streetlib.quality.validation_score`: W1/σ and KS per metric, lower is closer;
# the share of each land-use class that is street, against the real share).

# %%
from streetlib.models import load_test_tiles
from streetlib.quality import validation_score

if model:
    tested = load_test_tiles(model)
    judged = {name: validation_score(s, tested, samples=n_samples, seed=seed)
              for name, s in ((f"shipped ({model})", load_synthesizer(model)), ("this run", synth))}
    first = next(iter(judged.values()))
    show(plot_metric_distributions(pd.DataFrame(first["real_rows"]), pd.DataFrame(first["synthesized_rows"]), bins=12),
         f"05_statistics_{model}_distributions", figures_dir=figures_dir)
    keys = [*(f"w1_{m}" for m in PAPER_METRICS), *(f"ks_{m}" for m in PAPER_METRICS), "largest_piece_median",
            "dead_end_ratio", "water_share_of_streets", "street_share_residential", "street_share_parkland"]
    columns = {name: [r[k] for k in keys] for name, r in judged.items()}
    real_piece = float(pd.DataFrame(first["real_rows"])["largest_component_length_share"].median())
    columns["real"] = [None] * 10 + [real_piece, 1.0] + [first[f"real_{k}"] for k in keys[-3:]]
    show_table(pd.DataFrame(columns, index=keys), caption=f"{len(tested)} test tiles of the shipped model, {n_samples} layouts each")
