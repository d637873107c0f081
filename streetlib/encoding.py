"""The one condition encoding: raw bands -> network input, and streets <-> network target.

Every network input is made by :func:`encode_conditions` and every street
raster crosses the network boundary through :func:`streets_to_target` /
:func:`target_to_streets`; nothing else normalises data.

Default (the paper's three single bands, in its order I_e, I_p, I_l):

======  =============================================================  ========
band    value                                                          range
======  =============================================================  ========
0       (elevation - tile mean) / ``elevation_scale_m`` (100 m)         [-1, 1] clipped
1       log1p(population) / log1p(``population_max``) (50 000 /km²)     [0, 1] clipped
2       land-use code / 9 (codes of :mod:`streetlib.legend`)            [0, 1]
======  =============================================================  ========

Why these constants: elevation is centred per tile because the street layout
depends on relief, not on height above sea level, and is divided by a fixed
scale (not the tile's own spread) so a flat tile stays flat instead of having
its noise blown up. Population densities span four orders of magnitude, so
they are log-scaled against a fixed maximum. A missing DEM (constant 0) gives
an all-zero elevation band.

Options (:class:`streetlib.profile.Encoding`): ``landuse="onehot"``
replaces band 2 by ten 0/1 bands (one per code) so that the network does not
read an order into category codes, and with ``unmapped_below`` leaves all ten
at 0 where "other" land lies in a mostly unmapped neighbourhood (unknown, not
open: :func:`unmapped`); ``terrain="slope"`` replaces band 0 by the
slope magnitude |grad z| / ``slope_scale`` (0.3 rise/run = 1) in [0, 1], and
``terrain="elevation+slope"`` keeps both. Channel order is always terrain,
population, land use.

Street rasters (uint8, 255 street / 0 background) map linearly to [-1, 1]
(the generator ends in tanh); back, values are rounded to uint8 so the
extraction threshold of 127 means "network output >= 0".
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from streetlib.profile import Encoding

N_LANDUSE_CODES = 10
MAX_LANDUSE_CODE = N_LANDUSE_CODES - 1


def _as_tensor(array: Any) -> torch.Tensor:
    if isinstance(array, torch.Tensor):
        return array
    return torch.from_numpy(np.ascontiguousarray(array))


def encode_conditions(
    landuse: Any,
    population: Any,
    elevation: Any,
    *,
    encoding: Encoding = Encoding(),
    resolution_m: float = 5.0,
) -> torch.Tensor:
    """Raw condition bands -> network input.

    Parameters
    ----------
    landuse : uint8 (..., H, W), land-use codes 0..9 (numpy or torch)
    population : float (..., H, W), persons per km², >= 0
    elevation : float (..., H, W), metres
    encoding : which bands and constants (default: the paper's three bands)
    resolution_m : pixel size in metres (only used for the slope band)

    Returns
    -------
    float32 tensor (..., C, H, W) with ``C = encoding.channels``, on the
    device of ``landuse``; values as in the module table. Leading dimensions
    (e.g. a batch) are kept.
    """
    landuse_t = _as_tensor(landuse)
    device = landuse_t.device
    population_t = _as_tensor(population).to(device=device, dtype=torch.float32)
    elevation_t = _as_tensor(elevation).to(device=device, dtype=torch.float32)
    if not (landuse_t.shape == population_t.shape == elevation_t.shape) or landuse_t.dim() < 2:
        raise ValueError(
            f"condition bands must share one (..., H, W) shape, got land use {tuple(landuse_t.shape)}, "
            f"population {tuple(population_t.shape)}, elevation {tuple(elevation_t.shape)}"
        )
    bands: list[torch.Tensor] = []
    if encoding.terrain in ("elevation", "elevation+slope"):
        centred = elevation_t - elevation_t.mean(dim=(-2, -1), keepdim=True)
        bands.append((centred / encoding.elevation_scale_m).clamp(-1.0, 1.0))
    if encoding.terrain in ("slope", "elevation+slope"):
        bands.append((slope(elevation_t, resolution_m) / encoding.slope_scale).clamp(0.0, 1.0))
    bands.append(torch.log1p(population_t.clamp(min=0.0)) / math.log1p(encoding.population_max))
    bands[-1] = bands[-1].clamp(0.0, 1.0)
    codes = landuse_t.long().clamp(0, MAX_LANDUSE_CODE)
    if encoding.landuse == "onehot":
        onehot = F.one_hot(codes, N_LANDUSE_CODES).to(torch.float32)  # (..., H, W, 10)
        if encoding.unmapped_below > 0:
            unknown = unmapped(codes, encoding.unmapped_below, encoding.unmapped_window_px)
            onehot = onehot * (~unknown).unsqueeze(-1).to(torch.float32)
        bands.extend(onehot.movedim(-1, 0).unbind(0))
    else:
        bands.append(codes.to(torch.float32) / MAX_LANDUSE_CODE)
    return torch.stack(bands, dim=-3)


def landuse_mask(condition: torch.Tensor, code: int, encoding: Encoding = Encoding()) -> torch.Tensor:
    """Where an encoded condition shows land-use ``code``: what a network fed ``condition`` is told.

    Parameters
    ----------
    condition : float (..., C, H, W), made by :func:`encode_conditions` with ``encoding``
    code : a land-use code of :mod:`streetlib.legend`
    encoding : the encoding ``condition`` was made with

    Returns
    -------
    bool (..., H, W); land use erased before encoding (or left unknown) is not shown, so not marked.

    Examples
    --------
    >>> landuse = torch.tensor([[8, 1], [0, 8]], dtype=torch.uint8)
    >>> flat = torch.zeros(2, 2)
    >>> for encoding in (Encoding(), Encoding(landuse="onehot", terrain="elevation+slope")):
    ...     print(landuse_mask(encode_conditions(landuse, flat, flat, encoding=encoding), 8, encoding).tolist())
    [[True, False], [False, True]]
    [[True, False], [False, True]]
    """
    first = encoding.channels - (N_LANDUSE_CODES if encoding.landuse == "onehot" else 1)  # land use comes last
    if encoding.landuse == "onehot":
        return condition[..., first + code, :, :] > 0.5
    return torch.isclose(condition[..., first, :, :], torch.tensor(code / MAX_LANDUSE_CODE, dtype=condition.dtype))


def unmapped(codes: torch.Tensor, below: float, window_px: int) -> torch.Tensor:
    """Where land of no mapped use is unknown rather than open: "other" pixels whose square of
    ``window_px`` around them (clipped at the raster's edge) is less than ``below`` mapped.

    Parameters
    ----------
    codes : integer (..., H, W) land-use codes
    below : share of mapped land (codes other than 0) under which "other" counts as unknown
    window_px : side of the square, pixels (made odd)

    Returns
    -------
    bool (..., H, W)
    """
    k = int(window_px) | 1
    shape = codes.shape
    mapped = (codes != 0).to(torch.float32).reshape(-1, 1, *shape[-2:])
    # a box mean as two 1-D passes (separable; the clipped box is a product of clipped intervals)
    share = F.avg_pool2d(mapped, (1, k), stride=1, padding=(0, k // 2), count_include_pad=False)
    share = F.avg_pool2d(share, (k, 1), stride=1, padding=(k // 2, 0), count_include_pad=False)
    return (share.reshape(shape) < below) & (codes == 0)


def encode_item(item: Mapping[str, Any], *, encoding: Encoding, resolution_m: float) -> torch.Tensor:
    """:func:`encode_conditions` of a mapping with ``landuse``, ``population``, ``elevation``
    (a :class:`~streetlib.tileset.TileDataset` item, a batch of them, or a tile's bands)."""
    return encode_conditions(
        item["landuse"], item["population"], item["elevation"], encoding=encoding, resolution_m=resolution_m
    )


def slope(elevation: torch.Tensor, resolution_m: float) -> torch.Tensor:
    """Slope magnitude |grad z| (rise/run, dimensionless) by central differences.

    Parameters
    ----------
    elevation : float32 (..., H, W), metres
    resolution_m : pixel size, metres

    Returns
    -------
    float32 (..., H, W), >= 0; one-sided differences at the borders.
    """
    dz_dy, dz_dx = torch.gradient(elevation, spacing=resolution_m, dim=(-2, -1))
    return torch.sqrt(dz_dx * dz_dx + dz_dy * dz_dy)


def streets_to_target(streets: Any, *, reach_px: float = 0.0) -> torch.Tensor:
    """Street raster -> network target.

    Parameters
    ----------
    streets : uint8 (..., H, W), 255 street / 0 background
    reach_px : with ``reach_px`` > 0 the background is soft: ``-min(d / reach_px, 1)`` at a
        distance of ``d`` px from the nearest street pixel (Euclidean), so a stroke drawn one pixel
        off costs G less than one drawn far off, and D cannot tell G's grey levels from a binary
        target's. Street pixels stay 1 and all background is below 0, so the raster
        :func:`target_to_streets` makes of it, thresholded at 127 (``quality.STREET_THRESHOLD``),
        is the street raster again.

    Returns
    -------
    float32 (..., 1, H, W) in [-1, 1]: 1 street, -1 background (or the soft background).

    >>> streets = np.zeros((1, 5), dtype=np.uint8); streets[0, 0] = 255
    >>> streets_to_target(streets, reach_px=2.0).squeeze().tolist()
    [1.0, -0.5, -1.0, -1.0, -1.0]
    >>> target_to_streets(streets_to_target(streets, reach_px=2.0)).squeeze().tolist()
    [255, 64, 0, 0, 0]
    """
    x = _as_tensor(streets).to(torch.float32)
    binary = x / 127.5 - 1.0
    if reach_px > 0:
        from scipy.ndimage import distance_transform_edt

        street = x.numpy() > 127
        distance = np.stack([distance_transform_edt(~s) if s.any() else np.full(s.shape, np.inf)
                             for s in street.reshape(-1, *street.shape[-2:])]).reshape(street.shape)
        soft = torch.from_numpy(-np.minimum(distance / reach_px, 1.0).astype(np.float32))
        binary = torch.where(torch.from_numpy(street), binary, soft)
    return binary.unsqueeze(-3)


def target_to_streets(x: torch.Tensor) -> np.ndarray:
    """Network output in [-1, 1] -> street raster.

    Parameters
    ----------
    x : float (..., 1, H, W), values in [-1, 1] (clipped)

    Returns
    -------
    uint8 numpy array (..., H, W), 0..255; > 127 where ``x >= 0`` (to rounding).
    """
    x = x.detach().to(torch.float32).clamp(-1.0, 1.0).squeeze(-3)
    return ((x + 1.0) * 127.5).round().to(torch.uint8).cpu().numpy()
