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
# # 07 · Explore: design layouts for a region, on a map
#
# The first six notebooks reproduce the paper. This one is for trying the model on a place:
# a region's conditions from a recipe and a bbox, a few designed layouts, each one on a map
# over the region's land use and real streets, then the explore app, which does the same
# with controls: draw a rectangle or type a bbox, choose the model, the number of layouts,
# the seed and the dropout, click **Design**, compare the statistics, **Export**.
#
# The maps have no tile layer, so they work offline. `make lab` opens this notebook in
# JupyterLab; `make reproduce` runs it headless (the widgets then do not render, the
# designs and the export still run).

# %% tags=["parameters"]
recipe = "data_recipes/sample.yaml"  # the sources of the region
area = "kouvola"  # which of the recipe's areas
bbox = "26.93,60.52,26.97,60.54"  # west,south,east,north in degrees (Kouvola centre, 2.2 x 2.2 km)
model = "world"  # the shipped model, or a checkpoint path (runs/sample/cgan/last.pt after make reproduce)
n_layouts = 2  # layouts per design
seed = 0  # layout k uses seed + k
out_dir = "outputs/explore"  # where Export writes
figures_dir = "figures"  # PNG + PDF of every figure go here

# %%
from IPython.display import display

import streetlib
from streetlib.design import parse_bbox
from streetlib.explorer import statistics_table
from streetlib.notebook import from_repository, show, show_table
from streetlib.plot import plot_layout_statistics
from streetlib.recipe import load_recipe

from_repository()  # the parameters' paths start at the repository root; JupyterLab runs kernels in notebooks/

print(streetlib.__doc__)

# %% [markdown]
# ## A region, its layouts, their statistics
#
# `region_conditions` rasterises the recipe's sources over the bbox on one metric grid (the
# local UTM zone); `iter_layouts` designs one layout after the other, each extracted to a
# street graph and repaired; `real_summary` gives the same statistics of the region's real
# OSM streets, extracted the same way.

# %%
conditions = streetlib.region_conditions(load_recipe(recipe), parse_bbox(bbox), area=area)
synth = streetlib.load_synthesizer(model)
layouts = list(streetlib.iter_layouts(synth, conditions, n=n_layouts, seed=seed, progress=False))
table = streetlib.write_metrics(out_dir, layouts, streetlib.real_summary(conditions))
show_table(statistics_table(table), caption="the paper's five statistics (length in km)")
show(plot_layout_statistics(table), "07_explore_statistics", figures_dir=figures_dir)

# %% [markdown]
# Each layout has `explore()`, as a GeoDataFrame has: a map of it over the land use and the
# real streets (layers switch on and off at the top right).

# %%
display(layouts[0].explore())

# %% [markdown]
# ## The app
#
# The same, interactive. Design runs in the background, so the map stays responsive, and each
# layout appears as soon as it is extracted.

# %%
app = streetlib.explore(recipe, area=area, bbox=bbox, model=model, n=n_layouts, seed=seed, out_dir=out_dir)
app.design()  # what the Design button does; headless runs need it, in JupyterLab it fills the app at once
app.export()
display(app)
