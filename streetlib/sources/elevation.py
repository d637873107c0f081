"""Elevation from DEM files: GeoTIFF (also cloud-optimised), SRTM ``.hgt`` or zipped ``.hgt``, read by GDAL.

Only the window of each file that covers the area (or tile) is read: a
Copernicus GLO-30 tile is 3600 x 3600 float32 pixels, and a 2.56 km tile needs
about 100 x 100 of them. :func:`read_dem_windows` reads an area's windows once;
:func:`elevation_from_windows` resamples them onto each tile grid (bilinear),
so a parallel build ships small arrays to its workers instead of file paths.

:func:`copernicus_glo30_url` names the public Copernicus GLO-30 COG tiles on
AWS (``copernicus-dem-30m``): one 1° x 1° tile per file, named by its lower
(south-west) corner, e.g. ``Copernicus_DSM_COG_10_S34_00_E151_00_DEM`` covers
lat -34..-33, lon 151..152. Tiles that are all sea do not exist.
"""

from __future__ import annotations

import dataclasses
import math
import zipfile
from pathlib import Path

import numpy as np
import rasterio
from rasterio.errors import RasterioIOError
from rasterio.transform import Affine, array_bounds
from rasterio.warp import Resampling, reproject, transform_bounds
from rasterio.windows import Window, from_bounds

from streetlib.errors import StreetlibError

COPERNICUS_GLO30_BUCKET = "https://copernicus-dem-30m.s3.amazonaws.com"

#: source pixels read beyond the requested bounds, so bilinear interpolation at the edge has its neighbours
_PAD_PX = 3


@dataclasses.dataclass(frozen=True)
class DemWindow:
    """The part of one DEM file that covers an area: values and georeference."""

    path: str
    data: np.ndarray  # (rows, cols), the file's dtype
    transform: Affine
    crs: str
    nodata: float | None


def gdal_path(path: str) -> str:
    """The GDAL path of a DEM file: ``.zip`` archives are read through ``/vsizip/``.

    The raster inside is the archive's one ``.hgt``/``.tif`` member (or its
    only member), so a cached ``N50E011hgt.zip`` holding ``N50E011.hgt`` works.
    """
    if not path.endswith(".zip"):
        return path
    inner = Path(path).name[: -len(".zip")]
    try:
        with zipfile.ZipFile(path) as archive:
            names = [n for n in archive.namelist() if not n.endswith("/")]
    except (zipfile.BadZipFile, OSError):
        return f"/vsizip/{path}/{inner}"  # let GDAL report the error
    rasters = [n for n in names if n.lower().endswith((".hgt", ".tif", ".tiff", ".dem"))]
    if len(rasters) == 1:
        inner = rasters[0]
    elif len(names) == 1:
        inner = names[0]
    return f"/vsizip/{path}/{inner}"


def read_dem_windows(
    paths: tuple[str, ...], bounds: tuple[float, float, float, float], crs: str
) -> tuple[DemWindow, ...]:
    """Read the window of each DEM file that covers ``bounds``.

    Parameters
    ----------
    paths : DEM files (GeoTIFF, ``.hgt``, ``.hgt.zip``)
    bounds : (minx, miny, maxx, maxy) of the area in ``crs`` (metres)
    crs : the area's CRS

    Returns
    -------
    tuple of DemWindow, in ``paths`` order; files that do not meet ``bounds`` are left out.
    """
    windows = []
    for path in paths:
        try:
            with rasterio.open(gdal_path(path)) as src:
                window = _window(src, bounds, crs)
                if window is None:
                    continue
                windows.append(
                    DemWindow(
                        path=path,
                        data=src.read(1, window=window),
                        transform=src.window_transform(window),
                        crs=src.crs.to_string(),
                        nodata=src.nodata,
                    )
                )
        except RasterioIOError as error:
            raise StreetlibError(f"cannot read DEM {path}: {error}") from None
    return tuple(windows)


def _window(src, bounds, crs) -> Window | None:
    if not src.transform.is_rectilinear:
        return Window(0, 0, src.width, src.height)
    left, bottom, right, top = transform_bounds(crs, src.crs, *bounds, densify_pts=21)
    window = from_bounds(left, bottom, right, top, transform=src.transform)
    col0 = math.floor(min(window.col_off, window.col_off + window.width)) - _PAD_PX
    row0 = math.floor(min(window.row_off, window.row_off + window.height)) - _PAD_PX
    col1 = math.ceil(max(window.col_off, window.col_off + window.width)) + _PAD_PX
    row1 = math.ceil(max(window.row_off, window.row_off + window.height)) + _PAD_PX
    col0, row0, col1, row1 = max(col0, 0), max(row0, 0), min(col1, src.width), min(row1, src.height)
    if col1 <= col0 or row1 <= row0:
        return None
    return Window(col0, row0, col1 - col0, row1 - row0)


def elevation_from_windows(
    windows: tuple[DemWindow, ...], transform: Affine, shape: tuple[int, int], crs: str
) -> np.ndarray:
    """Resample DEM windows onto a tile grid (bilinear).

    Later windows fill only pixels the earlier ones left empty.

    Returns
    -------
    ndarray of float32, shape ``shape``, metres; NaN where no window has data.
    """
    out = np.full(shape, np.nan, dtype=np.float32)
    for window in windows:
        band = np.full(shape, np.nan, dtype=np.float32)
        reproject(
            source=window.data,
            src_transform=window.transform,
            src_crs=window.crs,
            src_nodata=window.nodata,
            destination=band,
            dst_transform=transform,
            dst_crs=crs,
            dst_nodata=np.nan,
            resampling=Resampling.bilinear,
        )
        empty = np.isnan(out)
        out[empty] = band[empty]
    return out


def elevation_on_grid(
    paths: tuple[str, ...], transform: Affine, shape: tuple[int, int], crs: str
) -> np.ndarray:
    """Resample DEM files onto a tile grid (bilinear), reading only the window each file needs.

    Parameters
    ----------
    paths : DEM files; later files fill only pixels the earlier ones left empty
    transform, shape, crs : the destination grid (metres)

    Returns
    -------
    ndarray of float32, shape ``shape``, metres above sea level; NaN where no
    file has data.
    """
    bounds = array_bounds(shape[0], shape[1], transform)
    west, south, east, north = bounds[0], bounds[1], bounds[2], bounds[3]
    return elevation_from_windows(read_dem_windows(paths, (west, south, east, north), crs), transform, shape, crs)


def copernicus_glo30_url(lat: int, lon: int) -> str:
    """URL of the Copernicus GLO-30 COG whose south-west corner is (``lat``, ``lon``) degrees."""
    name = f"Copernicus_DSM_COG_10_{'N' if lat >= 0 else 'S'}{abs(lat):02d}_00_{'E' if lon >= 0 else 'W'}{abs(lon):03d}_00_DEM"
    return f"{COPERNICUS_GLO30_BUCKET}/{name}/{name}.tif"


def copernicus_glo30_urls(bbox: tuple[float, float, float, float]) -> list[str]:
    """URLs of the GLO-30 tiles covering (west, south, east, north) degrees, south-west first.

    Some may not exist (all-sea tiles have no file).
    """
    west, south, east, north = bbox
    return [
        copernicus_glo30_url(lat, lon)
        for lat in range(math.floor(south), math.ceil(north))
        for lon in range(math.floor(west), math.ceil(east))
    ]
