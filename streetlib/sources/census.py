"""ABS Mesh Blocks: boundaries joined with Census person counts, and their category as land use.

The 2021 Australian Census publishes its smallest areas, Mesh Blocks, in two
files: the digital boundaries (ASGS Edition 3, ``MB_2021_AUST_SHP_GDA2020.zip``,
with the code ``MB_CODE21`` and the category ``MB_CAT21``) and the Mesh Block
counts (``Mesh Block Counts, 2021.xlsx``, one worksheet per state part, header
``MB_CODE_2021, MB_CATEGORY_NAME_2021, AREA_ALBERS_SQKM, Dwelling, Person,
State``; the same columns as a CSV are accepted too). :func:`read_mesh_blocks`
joins them on the code: density is persons / polygon area in persons per km²
(area in a local equal-area projection), and the category becomes a land-use
code of :mod:`streetlib.legend` (the paper's legend is exactly the Mesh Block
categories).

The ``.xlsx`` is read with pandas (``read_excel``, openpyxl): every worksheet,
the rows below its header row.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Sequence
from pathlib import Path

import geopandas as gpd
import numpy as np
import pandas as pd
import pyproj

from streetlib import legend
from streetlib.errors import StreetlibError

BBox = tuple[float, float, float, float]

#: non-spatial or special Mesh Block categories (no usual address, shipping, ...) fall back to "other"
_CATEGORY_CODES = {name.casefold(): code for name, code in legend.ABS_MESH_BLOCK_CATEGORY.items()}


def land_use_codes(categories: Sequence[object]) -> np.ndarray:
    """Land-use code of each Mesh Block category name (case-insensitive).

    Returns
    -------
    ndarray of uint8; ``legend.OTHER`` for names not in
    :data:`streetlib.legend.ABS_MESH_BLOCK_CATEGORY` (and for missing ones).
    """
    return np.array(
        [_CATEGORY_CODES.get(str(c).strip().casefold(), legend.OTHER) if c is not None else legend.OTHER
         for c in categories],
        dtype=np.uint8,
    )


def read_mesh_blocks(
    boundaries: str,
    *,
    persons_column: str,
    counts: str | None = None,
    code_column: str | None = None,
    counts_code_column: str | None = None,
    category_column: str | None = None,
    layer: str | None = None,
    bbox: BBox | None = None,
) -> gpd.GeoDataFrame:
    """Census polygons with persons, density and (optionally) land use.

    Parameters
    ----------
    boundaries : vector file of the polygons (Shapefile, GeoPackage, a zip of them)
    persons_column : column with person counts: in ``counts`` when given, else in ``boundaries``
    counts : CSV or ``.xlsx`` table of counts joined on ``code_column`` = ``counts_code_column``
    category_column : column of ``boundaries`` with the Mesh Block category (``MB_CAT21``)
    layer : layer of a multi-layer ``boundaries`` file
    bbox : (west, south, east, north) in degrees; only polygons meeting it are read
        (the ABS file covers all of Australia)

    Returns
    -------
    GeoDataFrame in the boundaries' CRS with columns ``persons``,
    ``density_per_km2`` (persons / km²), ``code`` (uint8 land-use code, when
    ``category_column`` is given) and ``geometry``; polygons without geometry
    (the ABS's non-spatial Mesh Blocks) are dropped.
    """
    import pyogrio

    try:
        info = pyogrio.read_info(boundaries, layer=layer)
    except Exception as error:
        raise StreetlibError(f"cannot read census polygons {boundaries}: {error}") from None
    wanted = [c for c in (code_column, category_column, None if counts else persons_column) if c]
    missing = [c for c in wanted if c not in list(info["fields"])]
    if missing:
        raise StreetlibError(
            f"census polygons {boundaries} have no column {missing[0]!r} (columns: {', '.join(info['fields'])})"
        )
    if info["crs"] is None:
        raise StreetlibError(f"census polygons {boundaries} have no CRS; save them with one (ABS: EPSG:7844)")
    box = None
    if bbox is not None:
        # pyogrio filters in the file's CRS
        box = pyproj.Transformer.from_crs("EPSG:4326", info["crs"], always_xy=True).transform_bounds(*bbox)
    try:
        frame = gpd.read_file(boundaries, layer=layer, bbox=box, columns=wanted)
    except Exception as error:
        raise StreetlibError(f"cannot read census polygons {boundaries}: {error}") from None
    frame = frame[frame.geometry.notna() & ~frame.geometry.is_empty].reset_index(drop=True)
    if counts is not None:
        assert code_column is not None and counts_code_column is not None
        table = read_counts(counts, counts_code_column, persons_column)
        codes = frame[code_column].map(_normalise_code)
        persons = codes.map(table)
        if len(frame) and persons.notna().sum() == 0:
            raise StreetlibError(
                f"no {code_column} of {boundaries} matches a {counts_code_column} of {counts}: "
                "are they the same census year and the right columns?"
            )
        persons = persons.fillna(0.0).to_numpy(dtype=float)
    else:
        persons = pd.to_numeric(frame[persons_column], errors="coerce").fillna(0.0).to_numpy(dtype=float)
    area_km2 = _equal_area_km2(frame)
    with np.errstate(divide="ignore", invalid="ignore"):
        density = np.where(area_km2 > 0, persons / area_km2, 0.0)
    columns: dict[str, object] = {"persons": persons, "density_per_km2": density}
    if category_column is not None:
        columns["code"] = land_use_codes(frame[category_column].tolist())
    return gpd.GeoDataFrame(columns, geometry=frame.geometry.values, crs=frame.crs)


def _equal_area_km2(frame: gpd.GeoDataFrame) -> np.ndarray:
    """Polygon areas in km², in a Lambert azimuthal equal-area projection centred on the data."""
    if frame.empty:
        return np.zeros(0)
    west, south, east, north = pyproj.Transformer.from_crs(frame.crs, "EPSG:4326", always_xy=True).transform_bounds(
        *frame.total_bounds
    )
    laea = pyproj.CRS.from_proj4(f"+proj=laea +lat_0={(south + north) / 2} +lon_0={(west + east) / 2} +datum=WGS84 +units=m")
    return frame.geometry.to_crs(laea).area.to_numpy() / 1e6


def _normalise_code(value: object) -> str | None:
    """Mesh Block codes as strings of digits: '10000010000', whether read as text, int or float."""
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return None
    text = str(value).strip()
    match = re.fullmatch(r"(\d+)(?:\.0*)?", text)
    return match[1] if match else text


# --------------------------------------------------------------------------- counts table


def read_counts(path: str, code_column: str, persons_column: str) -> pd.Series:
    """Person counts by code from a CSV or ``.xlsx`` table.

    For a workbook every worksheet is read and the rows below the header row
    (the first row holding both column names) are kept where the code cell
    holds a code; ABS workbooks put notes above the header and a footer below
    the data, and split large states over several sheets.

    Returns
    -------
    Series of float persons indexed by code (str); the last row wins for a
    repeated code.
    """
    stat = os.stat(path)
    return _read_counts_cached(str(Path(path).resolve()), stat.st_size, stat.st_mtime_ns, code_column, persons_column)


@functools.lru_cache(maxsize=4)
def _read_counts_cached(path: str, _size: int, _mtime: int, code_column: str, persons_column: str) -> pd.Series:
    # cached: the three paper cities share one national counts workbook
    if path.lower().endswith(".xlsx"):
        table = _read_counts_workbook(path, code_column, persons_column)
    else:
        try:
            table = pd.read_csv(path, dtype={code_column: str}, usecols=[code_column, persons_column])
        except ValueError as error:
            raise StreetlibError(f"counts table {path}: {error}") from None
        except Exception as error:
            raise StreetlibError(f"cannot read counts table {path}: {error}") from None
    values = pd.to_numeric(table[persons_column], errors="coerce").fillna(0.0).astype(float)
    index = table[code_column].map(_normalise_code)
    return pd.Series(values.to_numpy(), index=index.to_numpy()).groupby(level=0).last()


def _read_counts_workbook(path: str, code_column: str, persons_column: str) -> pd.DataFrame:
    """The code and persons columns of every worksheet, below its header row, where the code is a code."""
    try:
        sheets = pd.read_excel(path, sheet_name=None, header=None, dtype=str, engine="openpyxl")
    except Exception as error:  # zipfile.BadZipFile, openpyxl's InvalidFileException, OSError
        raise StreetlibError(f"cannot read workbook {path}: {error}") from None
    parts = []
    for sheet in sheets.values():
        is_header = sheet.apply(lambda row: code_column in row.values and persons_column in row.values, axis=1)
        if not is_header.any():
            continue
        at = int(is_header.to_numpy().argmax())
        body = sheet.iloc[at + 1 :].set_axis(sheet.iloc[at].to_list(), axis=1)
        codes = body[code_column].map(_normalise_code)
        is_code = codes.str.isdigit().fillna(False).astype(bool)
        parts.append(pd.DataFrame({code_column: codes, persons_column: body[persons_column]})[is_code])
    if not parts:
        raise StreetlibError(f"counts workbook {path} has no header row with {code_column!r} and {persons_column!r}")
    return pd.concat(parts, ignore_index=True)
