"""Regions larger than one tile: the networks run tile by tile and agree with one pass.

Crossfading independently generated windows leaves seams (dead ends 1.6-2.1x
denser in the overlaps, ``benchmarks/RESULTS.md``): G's output at a pixel
depends on far more than a window, through its receptive field (about
±300 px for the sample profile: residual blocks at 1/16 resolution) and
through instance norm, whose statistics are those of whatever image G is
given. One pass over the whole region has no seams but normalises with the
statistics of the whole region, which G never saw in training: on a
10 x 10 km region it drew half the streets.

So a region is computed in three stages, each exact:

1. the encoder, tile by tile, with a halo wider than its receptive field
   (its BatchNorm is in eval mode, a per-pixel affine map, so a tile's core
   is what one pass would give);
2. G's condition maps (SPADE generators only) and trunk (input layer,
   downsampling and residual blocks) in one pass over the region: they run at
   1/8 and 1/step resolution, so they are small;
3. G's head (upsampling blocks, output layer) tile by tile, with a halo
   wider than its receptive field (which includes the resizing of the
   condition maps).

Instance norm normalises every pixel with the mean and variance of the
tile-sized window around it (:func:`local_moments`): sums over cells of
``cell_px``, a box of ``window_cells`` cells clamped inside the region,
bilinear between cell centres. On a region of one tile that is exactly
instance norm; on a larger one every pixel is normalised over the extent G
was trained on, and the statistics vary smoothly. A head layer's statistics
need that layer's input over the whole region, so before the final pass the
head runs once over the tiles per instance-norm layer, stopping there.

Dropout masks are a hash of region position (:func:`region_uniform`), so
they do not depend on the tiling either. The result is the raster one pass
would give with these statistics, whatever the tile size (the tests check
it), in the memory of one tile plus region-sized maps at 1/step resolution.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Sequence

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from streetlib.encoding import target_to_streets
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


def tile_windows(shape_px: tuple[int, int], core_px: int, halo_px: int) -> list[tuple[slice, slice, slice, slice]]:
    """Cores of ``core_px`` partitioning the region, each in a window ``halo_px`` wider, clamped to it.

    Returns
    -------
    (window rows, window cols, core rows, core cols) per tile, as slices of the region in pixels.
    """
    spans = []
    for length in shape_px:
        spans.append(
            [(slice(max(0, c - halo_px), min(length, c + core_px + halo_px)), slice(c, min(length, c + core_px)))
             for c in range(0, length, core_px)]
        )
    return [(wr, wc, cr, cc) for wr, cr in spans[0] for wc, cc in spans[1]]


def region_uniform(seed: int, layer: int, shape: tuple[int, ...], offset: tuple[int, int]) -> torch.Tensor:
    """Uniform [0, 1) numbers that depend only on (seed, layer, batch, channel, region row, region col).

    ``shape`` is (B, C, H, W) of a crop whose top-left element is ``offset``
    of the region. A small integer hash (xor-shift-multiply rounds kept below
    2**31, so int64 never overflows) evaluated on the region coordinates.
    """
    batch, channels, height, width = shape
    c = torch.arange(channels, dtype=torch.int64).view(1, channels, 1, 1)
    y = (torch.arange(height, dtype=torch.int64) + offset[0]).view(1, 1, height, 1)
    x = (torch.arange(width, dtype=torch.int64) + offset[1]).view(1, 1, 1, width)
    b = torch.arange(batch, dtype=torch.int64).view(batch, 1, 1, 1)
    h = (seed * 73856093 + layer * 19349663 + b * 83492791) & 0x7FFFFFFF
    h = (h ^ (c * 2654435 + 12345)) & 0x7FFFFFFF
    h = (h ^ (y * 40503 + 7)) & 0x7FFFFFFF
    h = (h * 1103515245 + 12345) & 0x7FFFFFFF
    h = (h ^ (x * 69069 + 1)) & 0x7FFFFFFF
    for _ in range(3):
        h = ((h ^ (h >> 15)) * 0x2C1B3C6D) & 0x7FFFFFFF
        h = ((h ^ (h >> 12)) * 0x297A2D39) & 0x7FFFFFFF
    return (h ^ (h >> 15)).to(torch.float64) / float(2**31)


def region_normal(seed: int, shape: tuple[int, ...], offset: tuple[int, int] = (0, 0)) -> torch.Tensor:
    """N(0, 1) float32 numbers by region position, as :func:`region_uniform` (Box-Muller on two of its draws):
    the latent code of a region's layout (:class:`streetlib.nn.blocks.LatentCode`)."""
    u1 = region_uniform(seed, LATENT_STREAM, shape, offset).clamp_min(1e-12)
    u2 = region_uniform(seed, LATENT_STREAM + 1, shape, offset)
    return (torch.sqrt(-2.0 * torch.log(u1)) * torch.cos(2.0 * math.pi * u2)).to(torch.float32)


#: region_uniform's layer numbers for the latent code: past any generator's dropout layers
LATENT_STREAM = 1 << 12


# --------------------------------------------------------------------------- local statistics


def _clamped_box(cells: torch.Tensor, window: int, dim: int) -> tuple[torch.Tensor, int]:
    """Sum over ``window`` consecutive cells along ``dim``, the box shifted to stay inside; its length."""
    n = cells.shape[dim]
    window = min(window, n)
    cumulative = torch.cat([torch.zeros_like(cells.narrow(dim, 0, 1)), cells.cumsum(dim)], dim)
    sums = cumulative.narrow(dim, window, n - window + 1) - cumulative.narrow(dim, 0, n - window + 1)
    start = (torch.arange(n, device=cells.device) - (window - 1) // 2).clamp(0, n - window)
    return sums.index_select(dim, start), window


def local_moments(
    cell_sums: torch.Tensor, cell_squares: torch.Tensor, elements_per_cell: int, window_cells: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean and (biased) variance over the ``window_cells`` x ``window_cells`` box of cells around each cell.

    Parameters
    ----------
    cell_sums, cell_squares : float64 (B, C, rows, cols), per cell the sum of x and of x**2
    elements_per_cell : elements in one cell
    window_cells : box side in cells (clamped to the region, and shifted to stay inside it)

    Returns
    -------
    (mean, variance), float64 (B, C, rows, cols).
    """
    sums, n_rows = _clamped_box(cell_sums, window_cells, 2)
    sums, n_cols = _clamped_box(sums, window_cells, 3)
    squares, _ = _clamped_box(cell_squares, window_cells, 2)
    squares, _ = _clamped_box(squares, window_cells, 3)
    count = n_rows * n_cols * elements_per_cell
    mean = sums / count
    return mean, (squares / count - mean**2).clamp_min(0.0)


def cell_totals(x: torch.Tensor, cell: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Per ``cell`` x ``cell`` block of x (B, C, H, W), H and W multiples of ``cell``: float64 sums of x and x**2."""
    b, c, h, w = x.shape
    blocks = x.double().reshape(b, c, h // cell, cell, w // cell, cell)
    return blocks.sum((3, 5)), (blocks**2).sum((3, 5))


def cells_to_elements(maps: torch.Tensor, cell: int, start: tuple[int, int], size: tuple[int, int]) -> torch.Tensor:
    """Bilinear interpolation of per-cell maps (B, C, rows, cols) at elements of a crop.

    Elements ``start[0] ..`` x ``start[1] ..`` of size ``size``, counted at a
    resolution with ``cell`` elements per cell side; cell centres sit at
    ``(i + 0.5) * cell`` and maps are held constant beyond the outer ones (as
    ``F.interpolate(..., align_corners=False)`` over the whole region).
    """
    out = maps
    for dim, (first, length) in zip((2, 3), zip(start, size)):
        n = maps.shape[dim]
        u = ((torch.arange(first, first + length, dtype=torch.float64, device=maps.device) + 0.5) / cell - 0.5)
        u = u.clamp(0, n - 1)
        low = u.floor().long()
        high = (low + 1).clamp(max=n - 1)
        weight = (u - low).view([-1 if d == dim else 1 for d in range(4)]).to(maps.dtype)
        out = out.index_select(dim, low) * (1 - weight) + out.index_select(dim, high) * weight
    return out


# --------------------------------------------------------------------------- the region pass


class _Collected(Exception):
    """Raised by the head layer whose statistics are being collected: the rest of the head is not needed."""


class RegionPass:
    """Instance norm with local statistics and dropout by region position, for one layout of one region.

    Hooks G's instance-norm layers and points its dropout layers at
    :func:`region_uniform`; :meth:`at` says which window of the region the
    next forward sees. Use inside ``generator.sampling(...)``, which picks
    the dropout layers and rates.
    """

    def __init__(self, generator: nn.Module, shape_px: tuple[int, int], *, cell_px: int, window_cells: int, seed: int):
        self.generator = generator
        self.shape_px = shape_px
        self.cell_px = cell_px
        self.window_cells = window_cells
        self.seed = seed
        self.norms = [m for m in generator.modules() if isinstance(m, nn.InstanceNorm2d)]
        self.moments: dict[int, tuple[torch.Tensor, torch.Tensor]] = {}  # layer -> per-cell mean, variance
        self.done: set[int] = set()  # layers normalised over the whole region at once
        self.collecting: int | None = None
        self._totals: tuple[torch.Tensor, torch.Tensor] | None = None
        self.at((slice(0, shape_px[0]), slice(0, shape_px[1])))

    def at(self, window: tuple[slice, slice], core: tuple[slice, slice] | None = None) -> None:
        """The next forward runs on ``window`` (region pixels); statistics are collected from ``core``."""
        self.origin_px = (window[0].start, window[1].start)
        self.window_px = (window[0].stop - window[0].start, window[1].stop - window[1].start)
        self.core = core or window

    @property
    def pending(self) -> list[int]:
        """Instance-norm layers whose statistics are not known yet."""
        return [i for i in range(len(self.norms)) if i not in self.moments and i not in self.done]

    def collect(self, layer: int) -> None:
        """Start collecting ``layer``'s statistics: forwards stop there after adding their core's sums."""
        self.collecting, self._totals = layer, None

    def finish(self) -> None:
        """Turn the collected sums into the layer's local moments."""
        sums, squares = self._totals
        self.moments[self.collecting] = local_moments(sums, squares, self._elements_per_cell**2, self.window_cells)
        self.collecting = self._totals = None

    def _factor(self, x: torch.Tensor) -> int:
        """Region pixels per element of a layer whose window-sized input is x."""
        factor = self.window_px[0] // x.shape[-2]
        if factor * x.shape[-2] != self.window_px[0] or self.cell_px % factor:
            raise StreetlibError(f"a layer of {x.shape[-2]} rows in a {self.window_px[0]} px window does not fit "
                                 f"cells of {self.cell_px} px")
        return factor

    def _norm(self, index: int, module: nn.InstanceNorm2d, inputs, output) -> torch.Tensor:
        x = inputs[0]
        factor = self._factor(x)
        cell = self.cell_px // factor
        start = (self.origin_px[0] // factor, self.origin_px[1] // factor)
        if index in self.moments:
            moments = self.moments[index]
        elif self.window_px == self.shape_px:
            # the whole region at once (G's trunk): used here and not kept, it is not needed again
            moments = local_moments(*cell_totals(x, cell), cell**2, self.window_cells)
            self.done.add(index)
        elif index == self.collecting:
            self._add_core_totals(x, factor, cell)
            raise _Collected
        else:
            raise RuntimeError(f"instance-norm layer {index} used before its statistics were collected")
        mean, var = (cells_to_elements(m.to(x.dtype), cell, start, tuple(x.shape[-2:])) for m in moments)
        y = (x - mean) * torch.rsqrt(var + module.eps)
        if module.affine:
            y = y * module.weight.view(1, -1, 1, 1) + module.bias.view(1, -1, 1, 1)
        return y

    def _add_core_totals(self, x: torch.Tensor, factor: int, cell: int) -> None:
        r0, c0 = ((s.start - o) // factor for s, o in zip(self.core, self.origin_px))
        r1, c1 = ((s.stop - o) // factor for s, o in zip(self.core, self.origin_px))
        sums, squares = cell_totals(x[..., r0:r1, c0:c1], cell)
        if self._totals is None:
            grid = (x.shape[0], x.shape[1], self.shape_px[0] // self.cell_px, self.shape_px[1] // self.cell_px)
            self._totals = (x.new_zeros(grid, dtype=torch.float64), x.new_zeros(grid, dtype=torch.float64))
            self._elements_per_cell = cell
        i, j = self.core[0].start // self.cell_px, self.core[1].start // self.cell_px
        for total, part in zip(self._totals, (sums, squares)):
            total[..., i : i + part.shape[2], j : j + part.shape[3]] += part

    def _masks(self, layer, x: torch.Tensor) -> torch.Tensor:
        factor = self._factor(x)
        offset = (self.origin_px[0] // factor, self.origin_px[1] // factor)
        return region_uniform(self.seed, self._dropout_index[id(layer)], tuple(x.shape), offset).to(x.device) >= layer.p

    @contextlib.contextmanager
    def installed(self) -> Iterator[RegionPass]:
        """Hooks in place for the duration of the context; removed on exit."""
        dropouts = list(self.generator.dropout_layers().values())
        self._dropout_index = {id(layer): i for i, layer in enumerate(dropouts)}
        handles = [
            norm.register_forward_hook(lambda m, i, o, index=index: self._norm(index, m, i, o))
            for index, norm in enumerate(self.norms)
        ]
        try:
            for layer in dropouts:
                layer.masks = self._masks
            yield self
        finally:
            for handle in handles:
                handle.remove()
            for layer in dropouts:
                layer.masks = None


def _ceil_to(value: int, step: int) -> int:
    return math.ceil(value / step) * step


@torch.no_grad()
def generate_region(
    encoder: nn.Module,
    generator: nn.Module,
    x: torch.Tensor,
    *,
    tile_px: int,
    step_px: int,
    feature_scale: int,
    rate: float,
    where: str | Sequence[str] = "all",
    seed: int = 0,
    core_px: int = 512,
    progress: bool = False,
    raw: bool = False,
    street_share: float | np.ndarray | None = None,
) -> np.ndarray:
    """One street raster for an encoded region, computed tile by tile (see the module docstring).

    Parameters
    ----------
    encoder, generator : the synthesizer's networks (eval mode; ``generator`` with ``condition_maps``,
        ``trunk``, ``head``, ``head_radius_px``, ``dropout_layers``, ``sampling``; ``encoder`` with ``radius_px``)
    x : float32 (C, H, W) encoded conditions, H and W multiples of ``step_px``
    tile_px : the tile size G was trained on: the extent of instance-norm statistics
    step_px : pixels per element of G's trunk (8 * 2**down_blocks); also the statistics cell
    feature_scale : pixels per element of F_s (8)
    rate, where, seed : test-time dropout, as :func:`streetlib.synthesize.synthesize`
    core_px : tile core side in pixels (a multiple of ``step_px``): memory, not the result
    raw : return G's float output instead of the rounded raster
    street_share : share of the pixels that should be street (0..1), for an encoder with
        ``street_share_input``: one for every tile, or a float32 map (H / feature_scale, W / feature_scale)
        of shares per F_s cell (:func:`allocate_street_share`); ``None``: as much as the conditions say

    Returns
    -------
    uint8 (H, W), 0..255, > 127 street (:func:`streetlib.encoding.target_to_streets`); with
    ``raw``, float32 (H, W) in [-1, 1], >= 0 street.
    """
    height, width = x.shape[-2:]
    if height % step_px or width % step_px or core_px % step_px:
        raise StreetlibError(f"region {height} x {width} px and core_px {core_px} must be multiples of {step_px}")
    region = RegionPass(generator, (height, width), cell_px=step_px, window_cells=max(1, tile_px // step_px), seed=seed)
    x = x.unsqueeze(0)
    with generator.sampling(rate, where if rate > 0 else "none"), region.installed():
        encoder_tiles = tile_windows((height, width), core_px, _ceil_to(encoder.radius_px(), step_px))
        features = None
        for wr, wc, cr, cc in encoder_tiles:
            share = street_share
            if isinstance(street_share, np.ndarray):
                cells = street_share[_scaled(wr, feature_scale), _scaled(wc, feature_scale)]
                share = torch.from_numpy(np.ascontiguousarray(cells, dtype=np.float32))[None, None].to(x.device)
            f = encoder(x[..., wr, wc]) if share is None else encoder(x[..., wr, wc], share)
            if features is None:
                features = f.new_zeros((*f.shape[:2], height // feature_scale, width // feature_scale))
            features[..., _scaled(cr, feature_scale), _scaled(cc, feature_scale)] = f[
                ..., _scaled(cr, feature_scale, wr.start), _scaled(cc, feature_scale, wc.start)
            ]
        region.at((slice(0, height), slice(0, width)))
        maps = generator.condition_maps(features)
        latent = getattr(generator, "latent", None)
        z = None if latent is None else region_normal(seed, (1, latent.channels, height // step_px, width // step_px))
        trunk = generator.trunk(features, maps) if z is None else generator.trunk(features, maps, z)

        def head(wr: slice, wc: slice) -> torch.Tensor:
            window_maps = None if maps is None else maps[..., _scaled(wr, feature_scale), _scaled(wc, feature_scale)]
            return generator.head(trunk[..., _scaled(wr, step_px), _scaled(wc, step_px)], window_maps)

        head_tiles = tile_windows((height, width), core_px, _ceil_to(generator.head_radius_px(), step_px))
        passes = len(region.pending) if len(head_tiles) > 1 else 0
        out = np.zeros((height, width), dtype=np.float32 if raw else np.uint8)
        with tqdm(total=(passes + 1) * len(head_tiles), desc="tiles", unit="tile", disable=not progress) as bar:
            for layer in region.pending if passes else []:
                region.collect(layer)
                for wr, wc, cr, cc in head_tiles:
                    region.at((wr, wc), (cr, cc))
                    with contextlib.suppress(_Collected):
                        head(wr, wc)
                    bar.update()
                region.finish()
            for wr, wc, cr, cc in head_tiles:
                region.at((wr, wc), (cr, cc))
                y = head(wr, wc)
                core = y[0, :, cr.start - wr.start : cr.stop - wr.start, cc.start - wc.start : cc.stop - wc.start]
                out[cr, cc] = core[0].float().cpu().numpy() if raw else target_to_streets(core)
                bar.update()
    return out


def allocate_street_share(streets: np.ndarray, street_share: float, *, cell_px: int, window_cells: int,
                          valid: tuple[int, int] | None = None) -> np.ndarray:
    """A region's street share spread over its cells as a layout spreads its street.

    Asked one share for a whole region, a model told it per tile draws it on every tile alike, on
    coasts and parks as on housing; spread as a layout drawn told nothing spreads its street, the
    region keeps the share asked and each part the amount its conditions give it (benchmarks/RESULTS.md,
    "A region's share spread by its conditions").

    Parameters
    ----------
    streets : uint8 (H, W), > 127 street: a layout of the region drawn told nothing; not changed
    street_share : the share of the region's pixels that should be street, 0..1
    cell_px : pixels per cell of the map (F_s's cell, 8)
    window_cells : side of the window, in cells, whose street share each cell takes (a tile)
    valid : rows and columns of the region proper when ``streets`` is padded (the mean is taken there)

    Returns
    -------
    float32 (H / cell_px, W / cell_px) shares in [0, 1] whose mean over the valid cells is
    ``street_share`` unless cells reach 1; ``street_share`` everywhere where the layout holds no street.

    Examples
    --------
    >>> streets = np.zeros((64, 64), np.uint8); streets[:, :8] = 255
    >>> shares = allocate_street_share(streets, 0.1, cell_px=8, window_cells=2)
    >>> shares.shape, round(float(shares.mean()), 3), bool(shares[0, 0] > shares[0, 7])
    ((8, 8), 0.1, True)
    """
    from scipy.ndimage import uniform_filter

    rows, cols = streets.shape[0] // cell_px, streets.shape[1] // cell_px
    cells = (streets[: rows * cell_px, : cols * cell_px] > 127).reshape(rows, cell_px, cols, cell_px).mean(axis=(1, 3))
    local = uniform_filter(cells, size=window_cells, mode="nearest")
    vr, vc = valid or streets.shape
    mean = float(local[: max(1, vr // cell_px), : max(1, vc // cell_px)].mean())
    if mean <= 0:
        return np.full((rows, cols), street_share, np.float32)
    return np.clip(local * (street_share / mean), 0.0, 1.0).astype(np.float32)


def _scaled(span: slice, factor: int, origin: int = 0) -> slice:
    """A pixel span as elements of ``factor`` px, relative to ``origin``."""
    return slice((span.start - origin) // factor, (span.stop - origin) // factor)
