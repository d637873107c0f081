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

The ``.xlsx`` is read with the standard library (:func:`read_xlsx_rows`): an
Office Open XML workbook is a zip of XML sheets, and only cell values are
needed, so no spreadsheet dependency is added.
"""

from __future__ import annotations

import functools
import os
import re
import xml.etree.ElementTree as ElementTree
import zipfile
from pathlib import Path
from typing import Iterator, Sequence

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
        codes, persons = [], []
        header: list[str] | None = None
        for sheet, row in read_xlsx_rows(path):
            if header is None or header[0] != sheet:
                if code_column in row and persons_column in row:
                    header = [sheet, *row]
                continue
            columns = header[1:]
            record = dict(zip(columns, row))
            code = _normalise_code(record.get(code_column))
            if code and code.isdigit():
                codes.append(code)
                persons.append(record.get(persons_column))
        if header is None:
            raise StreetlibError(f"counts workbook {path} has no header row with {code_column!r} and {persons_column!r}")
        table = pd.DataFrame({code_column: codes, persons_column: persons})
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


_MAIN = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"


def read_xlsx_rows(path: str) -> Iterator[tuple[str, list[str]]]:
    """Cell values of every worksheet of an ``.xlsx`` file, row by row, as text.

    Yields
    ------
    (sheet file name, list of str) per row; missing cells in a row are ``""``.
    Numbers come as written in the file (``"63"``, ``"0.0209"``).
    """
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as error:
        raise StreetlibError(f"cannot read workbook {path}: {error}") from None
    with archive:
        shared: list[str] = []
        if "xl/sharedStrings.xml" in archive.namelist():
            with archive.open("xl/sharedStrings.xml") as handle:
                for _, element in ElementTree.iterparse(handle):
                    if element.tag == f"{_MAIN}si":
                        shared.append("".join(t.text or "" for t in element.iter(f"{_MAIN}t")))
                        element.clear()
        sheets = sorted(
            (n for n in archive.namelist() if re.fullmatch(r"xl/worksheets/sheet\d+\.xml", n)),
            key=lambda n: int(re.search(r"(\d+)\.xml$", n)[1]),
        )
        for sheet in sheets:
            with archive.open(sheet) as handle:
                for _, element in ElementTree.iterparse(handle):
                    if element.tag != f"{_MAIN}row":
                        continue
                    cells: dict[int, str] = {}
                    for position, cell in enumerate(element.iter(f"{_MAIN}c")):
                        column = _column_index(cell.get("r")) if cell.get("r") else position
                        cells[column] = _cell_text(cell, shared)
                    element.clear()
                    if cells:
                        yield sheet, [cells.get(i, "") for i in range(max(cells) + 1)]


def _column_index(reference: str) -> int:
    letters = re.match(r"[A-Z]+", reference)[0]
    index = 0
    for letter in letters:
        index = index * 26 + ord(letter) - ord("A") + 1
    return index - 1


def _cell_text(cell: ElementTree.Element, shared: list[str]) -> str:
    kind = cell.get("t")
    if kind == "inlineStr":
        return "".join(t.text or "" for t in cell.iter(f"{_MAIN}t"))
    value = cell.find(f"{_MAIN}v")
    if value is None or value.text is None:
        return ""
    if kind == "s":
        return shared[int(value.text)]
    return value.text
