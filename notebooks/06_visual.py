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
# # 06 · Visual evaluation: four cases, variability, export
#
# The paper ("Visual Evaluation") shows four cases — each a set of conditions with the
# real layout next to three of 1000 synthesized ones, streets over land-use colours — and
# reads them by eye: streets avoid parkland and rivers, bridges keep a layout across a river
# connected, density follows population. A second figure shows how *where* the inference
# dropout acts controls the variety: dropout 0.95 in the six residual blocks (high-level
# features) changes the structure of the layout, in the upsampling blocks (low-level
# features) only its texture. Finally a layout is exported as a GIS street network.
#
# Our four cases are the held-out tiles with the largest share of residential, commercial,
# parkland and water land use (the paper's fourth case is the river one). The three layouts
# shown are the first three samples by seed, not hand-picked.

# %% tags=["parameters"]
data_dir = "data/sample"  # dataset built by 01_dataset
profile = "configs/sample.yaml"  # training profile (for its held-out split name)
run_dir = "runs/sample"  # RUN/cgan/last.pt synthesizes the layouts; RUN/export/ gets the export
device = "auto"  # auto, cpu or cuda
n_samples = 8  # samples per case for the variability numbers, at least 3
dropout = None  # inference dropout rate (None: the rate G was trained with; the paper samples at 0.95)
seed = 0  # seeds the samples
model = "world"  # the shipped model: its four cases on its test tiles, and the 3D showcase (None: skip)
recipe = "data_recipes/sample.yaml"  # sources of the 3D showcase's region
scene_area = "kouvola"  # which of the recipe's areas
scene_bbox = "26.930,60.522,26.950,60.532"  # west,south,east,north of that region (Kouvola centre, 1.1 km x 1.1 km)
figures_dir = "figures"  # PNG + PDF of every figure go here

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from streetlib import legend
from streetlib.extract import extract_graph
from streetlib.graph import load_graph, save_graph
from streetlib.notebook import from_repository, show, show_table
from streetlib.plot import draw_graph, plot_sample_rows, streets_over_land_use
from streetlib.profile import load_profile
from streetlib.synthesize import load_synthesizer, pairwise_disagreement
from streetlib.tileset import load_manifest, read_tile, tile_ids

from_repository()  # the parameters' paths start at the repository root; JupyterLab runs kernels in notebooks/

manifest = load_manifest(data_dir)
split = load_profile(profile).loader.select_split
candidates = tile_ids(manifest, split) or tile_ids(manifest)
synth = load_synthesizer(Path(run_dir) / "cgan" / "last.pt", device=device)
dropout = synth.dropout_rate(dropout)
tiles = {t: read_tile(data_dir, t, manifest) for t in candidates}

# %% [markdown]
# ## Four cases: real next to three synthesized layouts

# %%
cases = []
for name, code in (("residential", legend.RESIDENTIAL), ("commercial", legend.COMMERCIAL),
                   ("parkland", legend.PARKLAND), ("water", legend.WATER)):
    share = {t: float(np.mean(tiles[t].landuse == code)) for t in candidates if t not in [c for _, c in cases]}
    if share:
        best = max(share, key=share.get)
        cases.append((f"case {len(cases) + 1}: most {name} ({share[best]:.0%})", best))
rows = []
for i, (label, tile_id) in enumerate(cases):
    tile = tiles[tile_id]
    samples = synth.sample(tile, n=max(3, n_samples), dropout=dropout, seed=seed + i)
    rows.append({"label": f"{label}\n{tile_id}", "landuse": tile.landuse, "real": tile.streets, "samples": samples})
show(plot_sample_rows(rows, max_samples=3), "06_visual_cases", figures_dir=figures_dir)

# %% [markdown]
# How much street each case gets, real vs synthesized, per land-use class (km of street per
# km² of that class; a class that covers under 2 % of the tile is left out).

# %%
from streetlib.adherence import street_density_by_land_use

density = []
for row in rows:
    real = street_density_by_land_use(row["real"], row["landuse"], resolution_m=manifest["resolution_m"])
    synthesized = [street_density_by_land_use(s, row["landuse"], resolution_m=manifest["resolution_m"]) for s in row["samples"]]
    for cls in real:
        code = next(c for c, n in legend.LAND_USE.items() if n == cls)
        if np.mean(row["landuse"] == code) < 0.02:
            continue
        density.append({"case": row["label"].split("\n")[0].split(":")[0], "land use": cls, "real": real[cls],
                        "synthesized (mean)": float(np.nanmean([s[cls] for s in synthesized]))})
if density:
    show_table(pd.DataFrame(density).set_index(["case", "land use"]), caption="street density (km/km²) per land use")

# %% [markdown]
# ## Variability: dropout in structure blocks vs texture blocks
#
# Same conditions (case 1), same seeds; dropout `dropout` only in the residual blocks
# (`where="structure"`) or only in the upsampling blocks (`where="texture"`). Below the
# figure, the mean pairwise disagreement of the samples (share of pixels where two samples
# differ) for a range of rates: structure dropout should vary the layout more.

# %%
tile = tiles[cases[0][1]]
variability = []
for where in ("structure", "texture"):
    samples = synth.sample(tile, n=4, dropout=dropout, where=where, seed=seed)
    variability.append({"label": f"dropout {dropout:g} in\n{where} blocks", "landuse": tile.landuse, "real": tile.streets,
                        "samples": samples})
show(plot_sample_rows(variability, max_samples=4), "06_visual_variability", figures_dir=figures_dir)
rates = sorted({0.5, 0.9, float(dropout), 0.99})
table = pd.DataFrame(
    {where: [pairwise_disagreement(synth.sample(tile, n=max(2, n_samples), dropout=r, where=where, seed=seed)) for r in rates]
     for where in ("structure", "texture", "all")},
    index=pd.Index(rates, name="dropout rate"),
)
show_table(table, caption=f"mean pairwise disagreement of {max(2, n_samples)} samples (0 = identical)", precision=4)

# %% [markdown]
# ## Export: one designed layout as Shapefile and GeoPackage
#
# The synthesized layout with the most street length (case 1 first, then the other cases),
# extracted to a street graph (`streetlib.extract`, default method) in its tile's CRS,
# written with `streetlib.graph.save_graph` as an ESRI Shapefile (edges + `_nodes`) and a
# GeoPackage (layers `edges`, `nodes`) that QGIS, ArcGIS or CityEngine open directly, then
# read back from the GeoPackage and drawn.

# %%
export_dir = Path(run_dir) / "export"
best = None
for (_, tile_id), row in zip(cases, rows):
    case_tile = tiles[tile_id]
    for sample in row["samples"]:
        graph = extract_graph(sample, transform=case_tile.transform, crs=case_tile.crs)
        length = sum(d["length"] for *_, d in graph.edges(data=True))
        if best is None or length > best[0]:
            best = (length, sample, graph, case_tile)
    if best is not None and best[0] > 0:
        break
length, layout, G, export_tile = best
fig, axes = plt.subplots(1, 2, figsize=(9, 4.4))
axes[0].imshow(streets_over_land_use(layout, export_tile.landuse), interpolation="nearest")
axes[0].set_title(f"synthesized for {export_tile.id}", fontsize=9)
axes[0].set_xticks([])
axes[0].set_yticks([])
if G.number_of_edges():
    written = save_graph(G, export_dir / "layout.shp") + save_graph(G, export_dir / "layout.gpkg")
    back = load_graph(export_dir / "layout.gpkg")
    print("\n".join(f"{p} ({p.stat().st_size / 1024:.1f} KiB)" for p in written))
    print(f"read back: {back.number_of_nodes()} vertices, {back.number_of_edges()} edges, "
          f"{sum(d['length'] for *_, d in back.edges(data=True)) / 1000:.2f} km, CRS {back.graph.get('crs')}")
    assert back.number_of_edges() == G.number_of_edges()
    draw_graph(axes[1], back, landuse=export_tile.landuse, transform=export_tile.transform)
    axes[1].set_title(f"exported graph (layout.gpkg, {back.graph.get('crs')})", fontsize=9)
else:
    print(f"WARNING: no synthesized layout has a street to export; is the model in {run_dir} trained enough?")
    axes[1].text(0.5, 0.5, "no street in any sample:\nnothing exported", ha="center", va="center")
    axes[1].set_axis_off()
fig.tight_layout()
show(fig, "06_visual_export", figures_dir=figures_dir)

# %% [markdown]
# ## The shipped model: four cases on cities it never saw
#
# The same four cases, chosen the same way among the test-area tiles that ship with the shipped
# model (`streetlib.models.load_test_tiles`), and three of its layouts each.

# %%
from streetlib.models import load_test_tiles

if model:
    shipped = load_synthesizer(model)
    tested = {t.id: t for t in load_test_tiles(model)}
    picked, shipped_rows = [], []
    for name, code in (("residential", legend.RESIDENTIAL), ("commercial", legend.COMMERCIAL),
                       ("parkland", legend.PARKLAND), ("water", legend.WATER)):
        share = {i: float(np.mean(t.landuse == code)) for i, t in tested.items() if i not in picked}
        best = max(share, key=share.get)
        picked.append(best)
        t = tested[best]
        shipped_rows.append({"label": f"most {name} ({share[best]:.0%})\n{best}", "landuse": t.landuse, "real": t.streets,
                             "samples": shipped.sample(t, n=3, seed=seed + len(picked))})
    show(plot_sample_rows(shipped_rows, max_samples=3), f"06_visual_{model}_cases", figures_dir=figures_dir)

# %% [markdown]
# ## A 3D city: a designed region next to its real streets
#
# The paper's showcase builds virtual environments from its layouts in a commercial program;
# here `streetlib.scene` builds them with open tools: streets as ribbons by (guessed) road class
# draped on the terrain, blocks split into lots with buildings whose height follows land use and
# population density, water and parks. Left the region's real streets, right the shipped model's
# design of the same region (`streetlib design`'s steps: tile-by-tile synthesis, extraction,
# repair). Both scenes are also written as glTF (`.glb`) with a viewer page in `RUN/export/`.

# %%
from streetlib.design import guess_road_classes, layout_graph, region_conditions, synthesize_region
from streetlib.plot import plot_scenes
from streetlib.recipe import load_recipe
from streetlib.scene import build_scene, write_scene, write_viewer

if model:
    region = region_conditions(load_recipe(recipe), tuple(float(v) for v in scene_bbox.split(",")), area=scene_area)
    real_graph = extract_graph(region.streets, transform=region.transform, crs=region.crs)
    for edge, name in guess_road_classes(real_graph).items():
        real_graph.edges[edge]["road_class"] = name
    designed, _ = layout_graph(synthesize_region(shipped, region, n=1, seed=seed, progress=False)[0], region)
    scenes = {"real": build_scene(real_graph, region, seed=seed), "designed": build_scene(designed, region, seed=seed)}
    for name, scene in scenes.items():
        glb = write_scene(scene, Path(run_dir) / "export" / f"scene_{name}.glb")
        write_viewer(glb, glb.with_suffix(".html"))
        print(f"{glb} ({glb.stat().st_size / 2**20:.1f} MB): {scene.metadata['buildings']} buildings, "
              f"{scene.metadata['blocks']} blocks")
    show(plot_scenes(list(scenes.values()), ["real streets", f"designed by the shipped model ({model})"]),
         "06_visual_scene", figures_dir=figures_dir)
