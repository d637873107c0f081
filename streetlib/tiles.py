"""The tile grid: square tiles over an area in a metric CRS, each with its own
affine transform.

Tiles are ``tile_size_px`` square at ``resolution_m`` metres per pixel, laid
from the area's south-west corner with a stride of ``stride_px``; only tiles
that lie wholly inside the area's bounds are made. The CRS is the area's UTM
zone by default (true metres) or Web Mercator (EPSG:3857), which reproduces the
paper's tiles exactly, including its scale stretch of 1/cos(latitude).
"""

from __future__ import annotations

import dataclasses
import math

import pyproj
from pyproj.aoi import AreaOfInterest
from pyproj.database import query_utm_crs_info
from rasterio.transform import Affine, from_origin

from streetlib.errors import StreetlibError

WEB_MERCATOR = "EPSG:3857"


@dataclasses.dataclass(frozen=True)
class Tile:
    """One tile: a georeferenced square of ``size_px`` x ``size_px`` pixels.

    ``bounds`` are (minx, miny, maxx, maxy) in ``crs`` units (metres);
    ``transform`` maps (col, row) pixel corners to CRS coordinates, north up.
    """

    id: str
    area: str
    crs: str
    transform: Affine
    size_px: int
    col: int  # position in the area's grid, in strides
    row: int

    @property
    def resolution_m(self) -> float:
        return self.transform.a

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        extent = self.size_px * self.resolution_m
        west, north = self.transform.c, self.transform.f
        return (west, north - extent, west + extent, north)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.size_px, self.size_px)


def local_crs(bbox_lonlat: tuple[float, float, float, float], crs: str = "utm") -> str:
    """The metric CRS of an area.

    Parameters
    ----------
    bbox_lonlat : (west, south, east, north) in degrees, EPSG:4326
    crs : "utm" (the UTM zone of the bbox centre), "web_mercator" or "EPSG:<code>"

    Returns
    -------
    str
        An authority string such as ``"EPSG:32635"``.
    """
    if crs == "web_mercator":
        return WEB_MERCATOR
    if crs != "utm":
        return pyproj.CRS.from_user_input(crs).to_string()
    west, south, east, north = bbox_lonlat
    lon, lat = (west + east) / 2, (south + north) / 2
    infos = query_utm_crs_info(
        datum_name="WGS 84", area_of_interest=AreaOfInterest(lon, lat, lon, lat)
    )
    if not infos:
        raise StreetlibError(f"no UTM zone covers lon {lon:.4f}, lat {lat:.4f}; set crs: EPSG:<code> in the recipe")
    return f"{infos[0].auth_name}:{infos[0].code}"


def project_bounds(
    bbox_lonlat: tuple[float, float, float, float], crs: str
) -> tuple[float, float, float, float]:
    """(west, south, east, north) in degrees -> (minx, miny, maxx, maxy) in ``crs``.

    The projected box is the largest axis-aligned box inside the projected
    lon/lat rectangle, so that every tile made from it has data.
    """
    west, south, east, north = bbox_lonlat
    to_crs = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    # densify edges: a lon/lat rectangle is curved in UTM
    n = 21
    lons = [west + (east - west) * i / (n - 1) for i in range(n)]
    lats = [south + (north - south) * i / (n - 1) for i in range(n)]
    left = [to_crs.transform(west, lat) for lat in lats]
    right = [to_crs.transform(east, lat) for lat in lats]
    bottom = [to_crs.transform(lon, south) for lon in lons]
    top = [to_crs.transform(lon, north) for lon in lons]
    return (
        max(x for x, _ in left),
        max(y for _, y in bottom),
        min(x for x, _ in right),
        min(y for _, y in top),
    )


def make_tiles(
    area: str,
    bounds: tuple[float, float, float, float],
    crs: str,
    *,
    tile_size_px: int,
    resolution_m: float,
    stride_px: int | None = None,
) -> list[Tile]:
    """Lay a grid of tiles inside ``bounds``.

    Parameters
    ----------
    area : name of the area; tile ids are ``{area}_{row:03d}_{col:03d}``
    bounds : (minx, miny, maxx, maxy) in ``crs`` units (metres)
    crs : a metric CRS, e.g. from :func:`local_crs`
    tile_size_px : tile side in pixels
    resolution_m : pixel size in metres
    stride_px : step between tile origins in pixels (default: no overlap)

    Returns
    -------
    list of Tile, row-major from the south-west corner; empty when the bounds are
    smaller than one tile.
    """
    stride_m = (stride_px or tile_size_px) * resolution_m
    extent_m = tile_size_px * resolution_m
    minx, miny, maxx, maxy = bounds
    n_cols = math.floor((maxx - minx - extent_m) / stride_m + 1e-9) + 1
    n_rows = math.floor((maxy - miny - extent_m) / stride_m + 1e-9) + 1
    tiles = []
    for row in range(max(n_rows, 0)):
        for col in range(max(n_cols, 0)):
            west = minx + col * stride_m
            north = miny + row * stride_m + extent_m
            tiles.append(
                Tile(
                    id=f"{area}_{row:03d}_{col:03d}",
                    area=area,
                    crs=crs,
                    transform=from_origin(west, north, resolution_m, resolution_m),
                    size_px=tile_size_px,
                    col=col,
                    row=row,
                )
            )
    return tiles
