"""Regions larger than one tile: overlapping windows blended into one raster.

The generator works on tiles of a fixed size. A larger region is covered by
windows that overlap by ``overlap_px``; each window's output is weighted by a
ramp that is 1 in the window's interior and falls towards its edges inside the
overlap, and the weighted outputs are averaged. Where windows overlap, the
result crossfades from one to the next, so there is no seam for a street to
stop dead at; where only one window covers a pixel (the region's own border)
its output is taken as is. Memory is two float32 accumulators the size of the
region plus one window at a time.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from tqdm.auto import tqdm

from streetlib.errors import StreetlibError


def window_origins(length_px: int, window_px: int, overlap_px: int) -> list[int]:
    """Start offsets of windows covering ``[0, length_px)``.

    Windows step by ``window_px - overlap_px``; the last one is aligned to the
    end, so it may overlap its neighbour by more than ``overlap_px``.
    """
    if not 0 <= overlap_px < window_px:
        raise StreetlibError(f"overlap_px must be in [0, window_px), got {overlap_px} for window {window_px}")
    if length_px < window_px:
        raise StreetlibError(f"region of {length_px} px is smaller than one window of {window_px} px")
    step = window_px - overlap_px
    origins = list(range(0, length_px - window_px + 1, step))
    if origins[-1] + window_px < length_px:
        origins.append(length_px - window_px)
    return origins


def blend_weights(window_px: int, overlap_px: int) -> np.ndarray:
    """Separable crossfade weights of one window.

    Returns
    -------
    ndarray of float32, (window_px, window_px): 1 in the interior, a cosine ramp
    over ``overlap_px`` at each edge, never 0 (a window alone at the region
    border still counts).
    """
    ramp = np.ones(window_px, dtype=np.float64)
    if overlap_px > 0:
        t = (np.arange(overlap_px) + 0.5) / overlap_px
        rise = 0.5 - 0.5 * np.cos(np.pi * t)
        ramp[:overlap_px] = rise
        ramp[-overlap_px:] = rise[::-1]
    ramp = np.maximum(ramp, 1e-3)
    return np.outer(ramp, ramp).astype(np.float32)


def stitch(
    shape: tuple[int, int],
    window_px: int,
    overlap_px: int,
    sample: Callable[[int, int], np.ndarray],
    *,
    progress: bool = False,
) -> np.ndarray:
    """Cover a region with overlapping windows and blend their outputs.

    Parameters
    ----------
    shape : (rows, cols) of the region in pixels, each at least ``window_px``
    window_px : window (tile) side in pixels
    overlap_px : overlap between neighbouring windows in pixels
    sample : ``sample(row0, col0)`` returns the float output, shape
        (window_px, window_px), for the window whose top-left pixel is (row0, col0)

    Returns
    -------
    ndarray of float32, ``shape``: the weighted mean of the window outputs.
    """
    rows = window_origins(shape[0], window_px, overlap_px)
    cols = window_origins(shape[1], window_px, overlap_px)
    weights = blend_weights(window_px, overlap_px)
    total = np.zeros(shape, dtype=np.float32)
    weight_sum = np.zeros(shape, dtype=np.float32)
    origins = [(r, c) for r in rows for c in cols]
    for row0, col0 in tqdm(origins, desc="windows", unit="window", disable=not progress):
        out = np.asarray(sample(row0, col0), dtype=np.float32)
        if out.shape != (window_px, window_px):
            raise StreetlibError(f"window sample has shape {out.shape}, expected {(window_px, window_px)}")
        total[row0 : row0 + window_px, col0 : col0 + window_px] += weights * out
        weight_sum[row0 : row0 + window_px, col0 : col0 + window_px] += weights
    return total / weight_sum
