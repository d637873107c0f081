"""Elevation from DEM files: GeoTIFF, SRTM ``.hgt`` or zipped ``.hgt``, read by GDAL."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rasterio
from rasterio.errors import RasterioIOError
from rasterio.transform import Affine
from rasterio.warp import Resampling, reproject

from streetlib.errors import StreetlibError


def gdal_path(path: str) -> str:
    """The GDAL path of a DEM file: ``.zip`` archives are read through ``/vsizip/``."""
    if path.endswith(".zip"):
        inner = Path(path).name[: -len(".zip")]
        return f"/vsizip/{path}/{inner}"
    return path


def elevation_on_grid(
    paths: tuple[str, ...], transform: Affine, shape: tuple[int, int], crs: str
) -> np.ndarray:
    """Resample DEM files onto a tile grid (bilinear).

    Parameters
    ----------
    paths : DEM files; later files fill only pixels the earlier ones left empty
    transform, shape, crs : the destination grid (metres)

    Returns
    -------
    ndarray of float32, shape ``shape``, metres above sea level; NaN where no
    file has data.
    """
    out = np.full(shape, np.nan, dtype=np.float32)
    for path in paths:
        try:
            with rasterio.open(gdal_path(path)) as src:
                band = np.full(shape, np.nan, dtype=np.float32)
                reproject(
                    source=rasterio.band(src, 1),
                    destination=band,
                    dst_transform=transform,
                    dst_crs=crs,
                    dst_nodata=np.nan,
                    src_nodata=src.nodata,
                    resampling=Resampling.bilinear,
                )
        except RasterioIOError as error:
            raise StreetlibError(f"cannot read DEM {path}: {error}") from None
        empty = np.isnan(out)
        out[empty] = band[empty]
    return out
