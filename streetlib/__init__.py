"""streetlib: street layout design via conditional adversarial learning.

A reproducible implementation of Yang et al. (2023), "Street Layout Design via
Conditional Adversarial Learning": real OpenStreetMap streets and their
conditions (elevation, population density, land use) rasterised into aligned,
georeferenced tiles; a conditional GAN that designs street rasters from
conditions; and an extraction module that turns rasters into planar street
graphs for QGIS, osmnx and CityEngine.

What a notebook calls, at the top level (each imported on first use, so that
``import streetlib`` stays fast):

explore(recipe, area=, bbox=, model=, ...)
    the interactive app: a map, controls, statistics, export (:mod:`streetlib.explorer`)
region_conditions(recipe, bbox, area=)
    a region's land use, population and elevation rasters from a recipe (:mod:`streetlib.design`)
load_conditions(directory)
    the same from ``landuse.tif``, ``population.tif``, ``elevation.tif``
load_synthesizer(model_or_checkpoint)
    a trained model, ``"world"`` by default (:mod:`streetlib.synthesize`)
iter_layouts(synth, conditions, n=, seed=, ...)
    designed layouts one by one, each a ``Layout`` with ``.graph``, ``.summary``, ``.explore()``
design_region(synth, conditions, out_dir, n=, ...)
    design and write what ``streetlib design`` writes
real_summary(conditions), write_metrics(out_dir, layouts, real)
    the statistics of the real streets; ``metrics.csv``
extract_graph(raster, transform=, crs=)
    a street raster to a planar street graph (:mod:`streetlib.extract`)
layout_metrics(G, area_km2=)
    the paper's five statistics of one graph (:mod:`streetlib.metrics`)
save_graph(G, path), load_graph(path)
    GeoPackage, Shapefile, GeoJSON, GraphML (:mod:`streetlib.graph`)
"""

from __future__ import annotations

import importlib

from streetlib.errors import StreetlibError

__version__ = "0.1.0"

#: public name -> the module that defines it
_LAZY = {
    "explore": "streetlib.explorer",
    "region_conditions": "streetlib.design",
    "load_conditions": "streetlib.design",
    "iter_layouts": "streetlib.design",
    "design_region": "streetlib.design",
    "real_summary": "streetlib.design",
    "write_metrics": "streetlib.design",
    "load_synthesizer": "streetlib.synthesize",
    "extract_graph": "streetlib.extract",
    "layout_metrics": "streetlib.metrics",
    "save_graph": "streetlib.graph",
    "load_graph": "streetlib.graph",
}

__all__ = ["StreetlibError", "__version__", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'streetlib' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
