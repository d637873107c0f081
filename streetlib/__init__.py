"""streetlib: street layout design via conditional adversarial learning.

A reproducible implementation of Yang et al. (2023), "Street Layout Design via
Conditional Adversarial Learning": real OpenStreetMap streets and their
conditions (elevation, population density, land use) rasterised into aligned,
georeferenced tiles; a conditional GAN that designs street rasters from
conditions; and an extraction module that turns rasters into planar street
graphs for QGIS, osmnx and CityEngine.
"""

from streetlib.errors import StreetlibError

__version__ = "0.1.0"

__all__ = ["StreetlibError", "__version__"]
