"""The land-use table shared by every raster, figure and statistic.

Codes follow the ABS Mesh Block categories that the paper's figures use; OSM
tags are mapped onto the same codes (:mod:`streetlib.sources.landuse`) for
regions without ABS data. Colours are the paper's: residential white,
commercial red, industrial brown, parkland green, education yellow, transport
orange, water blue.
"""

from __future__ import annotations

import numpy as np

#: land-use code -> name; raster dtype uint8
LAND_USE: dict[int, str] = {
    0: "other",
    1: "residential",
    2: "commercial",
    3: "industrial",
    4: "parkland",
    5: "education",
    6: "hospital/medical",
    7: "transport",
    8: "water",
    9: "primary production",
}

OTHER, RESIDENTIAL, COMMERCIAL, INDUSTRIAL, PARKLAND = 0, 1, 2, 3, 4
EDUCATION, MEDICAL, TRANSPORT, WATER, PRIMARY_PRODUCTION = 5, 6, 7, 8, 9

#: land-use code -> RGB colour (hex)
LAND_USE_COLOURS: dict[int, str] = {
    0: "#d9d9d9",  # other: light grey, so that white stays residential
    1: "#ffffff",
    2: "#e41a1c",
    3: "#8c510a",
    4: "#4daf4a",
    5: "#ffd92f",
    6: "#f781bf",
    7: "#ff7f00",
    8: "#377eb8",
    9: "#c7e9c0",
}

#: ABS Mesh Block 2021 category (MB_CAT21) -> land-use code
ABS_MESH_BLOCK_CATEGORY: dict[str, int] = {
    "Residential": RESIDENTIAL,
    "Commercial": COMMERCIAL,
    "Industrial": INDUSTRIAL,
    "Parkland": PARKLAND,
    "Education": EDUCATION,
    "Hospital/Medical": MEDICAL,
    "Transport": TRANSPORT,
    "Water": WATER,
    "Primary Production": PRIMARY_PRODUCTION,
    "Other": OTHER,
}


def land_use_rgb(codes: np.ndarray) -> np.ndarray:
    """Colour a land-use raster.

    Parameters
    ----------
    codes : ndarray of uint8, shape (H, W)
        Land-use codes of :data:`LAND_USE`; unknown codes are drawn as "other".

    Returns
    -------
    ndarray of float32, shape (H, W, 3), values in [0, 1]
    """
    table = np.zeros((256, 3), dtype=np.float32)
    table[:] = _hex_to_rgb(LAND_USE_COLOURS[OTHER])
    for code, colour in LAND_USE_COLOURS.items():
        table[code] = _hex_to_rgb(colour)
    return table[np.asarray(codes, dtype=np.uint8)]


def _hex_to_rgb(colour: str) -> tuple[float, float, float]:
    value = colour.lstrip("#")
    return tuple(int(value[i : i + 2], 16) / 255.0 for i in (0, 2, 4))
