"""Street raster -> planar, georeferenced street graph (the paper's extraction module).

The paper ("Street Layout Graph Extraction", Yang et al. 2023) extracts a graph
from a street image in six steps, each a function here:

1. :func:`binarize` -- threshold at 127: street where the value is above it;
2. :func:`clean` -- dilation, then removal of tiny holes and specks;
3. :func:`skeletonize` -- Zhang-Suen thinning (figure (a));
4. :func:`build_pixel_graph` -- the paper's three vertex rules (figure (b)) and
   the graph G_s that joins adjacent vertices along the skeleton (figure (c));
5. :func:`remove_corner_triangles` -- drop the longest edge of each isosceles
   right triangle that a skeleton corner leaves (figure (d));
6. :func:`merge_redundant_vertices` -- remove vertices of degree 2 and merge
   their edges into polylines (figures (e), (f)).

:func:`extract_graph` runs them. ``method="paper"`` does exactly these steps.
The default, ``method="streetlib"``, repairs the ways in which they are known to
fail on real streets (measured in ``benchmarks/extraction_roundtrip.py``):

* no dilation (``dilation_px=0``): on 3 px streets it fuses streets less than
  about 25 m apart and costs about 0.07 APLS on real tiles; holes smaller
  than ``min_hole_px`` (1-3 px: pinholes where strokes cross at an angle,
  which thin into loops with two false junctions) and specks are still
  removed, while holes of 4 px and more are small real blocks, kept;
* a one-pixel background frame before thinning (``pad_px=1``,
  ``pad_mode="zero"``): OpenCV's Zhang-Suen never thins the outermost rows
  and columns, which leaves forks wherever a street leaves the image; the
  street ends then stop a pixel or two short of the border and are moved
  onto it (``snap_border_px``). Mirror padding (``pad_mode="reflect"``)
  scores the same on real tiles but loses streets that run along the border;
* one junction per cluster of adjacent junction pixels, and consolidation of
  junctions joined by an edge shorter than ``junction_merge_m`` (the skeleton
  splits a crossing into two T junctions a pixel or two apart; 18 m, a
  stroke and a fifth, also takes the pairs exactly one stroke, 3 px, apart,
  whose blobs touch); the paper's
  rules make a vertex of every junction pixel and, on real tiles, count 22 %
  more intersections than the true graph has (40 % more than the default);
* pruning of dead-end spurs shorter than ``min_spur_m`` (thick junctions
  thin into stubs), except at the image border, where streets go on;
* junctions moved (up to ``junction_shift_m``) to where their streets,
  extended, meet: the skeleton bends into a junction and leaves it a pixel
  or three off (+0.02 intersection F1 within 10 m on real tiles);
* smoothing (``smooth_iterations``) and Douglas-Peucker simplification
  (``simplify_m``) of the pixel paths: the corner-triangle rule leaves
  4-connected staircases on diagonals, up to 41 % longer than the street.

Graphs follow docs/design.md "Conventions": an undirected :class:`networkx.Graph`, node
attributes ``x``, ``y`` (CRS units; pixel centres), edge attributes ``length``
(metres) and ``geometry`` (shapely LineString from node ``u`` to ``v`` for
``u < v``), ``G.graph["crs"]``. An isolated ring is one node with a self-loop; a
second street between the same two nodes is split at its middle by a degree-2
node (a second loop at one node in three), because a simple graph holds one.

Everything is vectorised (numpy, scipy.sparse.csgraph, OpenCV) except thinning
and the walk along the skeleton's chains of pixels, which are compiled with numba
(as sknw's loops are); no Python loop runs per pixel, the few run per junction or
per edge.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import cv2
import networkx as nx
import numpy as np
import shapely
from rasterio.transform import Affine
from scipy import sparse
from scipy.sparse.csgraph import connected_components

from streetlib.errors import StreetlibError

__all__ = [
    "DEFAULT_RESOLUTION_M",
    "METHODS",
    "ExtractionSteps",
    "PixelGraph",
    "StreetEdges",
    "binarize",
    "build_pixel_graph",
    "clean",
    "consolidate_junctions",
    "extract_graph",
    "extract_steps",
    "georeference",
    "merge_redundant_vertices",
    "prune_spurs",
    "refine_junctions",
    "remove_corner_triangles",
    "skeletonize",
    "snap_to_border",
]

#: metres per pixel assumed when no transform is given (docs/design.md "Conventions")
DEFAULT_RESOLUTION_M = 5.0

#: parameters of each method (read-only); ``extract_graph(..., **params)`` overrides them
METHODS: Mapping[str, Mapping[str, Any]] = {
    "paper": dict(
        threshold=127,
        dilation_px=1,
        min_hole_px=16,
        min_speck_px=16,
        iterations=1,
        pad_px=0,
        pad_mode="zero",
        snap_border_px=0,
        cluster_junctions=False,
        junction_merge_m=0.0,
        junction_shift_m=0.0,
        min_spur_m=0.0,
        smooth_iterations=0,
        simplify_m=0.0,
    ),
    "streetlib": dict(
        threshold=127,
        dilation_px=0,
        min_hole_px=4,
        min_speck_px=16,
        iterations=1,
        pad_px=1,
        pad_mode="zero",
        snap_border_px=3,
        cluster_junctions=True,
        junction_merge_m=18.0,
        junction_shift_m=15.0,
        min_spur_m=15.0,
        smooth_iterations=1,
        simplify_m=2.5,
    ),
}
METHODS = MappingProxyType({name: MappingProxyType(params) for name, params in METHODS.items()})

# 8-neighbourhood in the order of Zhang & Suen (1984): p2..p9 = N, NE, E, SE, S, SW, W, NW
_NEIGHBOURS = np.array([(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)])
_BITS = (np.arange(256)[:, None] >> np.arange(8)) & 1  # neighbourhood code -> p2..p9


def _cat(*parts) -> np.ndarray:
    # np.r_ without its parsing overhead (it is called in every loop round)
    return np.concatenate([np.atleast_1d(p) for p in parts])


@functools.cache
def _compiled(function):
    # The two loops that numpy cannot express without a pass per pixel or per round, thinning
    # (_thin) and the walk along chains of pixels (_chain_walk), compiled with numba at first use
    # (about a second each, then cached on disk). Against the vectorised versions they replaced
    # (a filter and a table look-up over the image per round; scipy's depth_first_order) they save
    # 1.4 and 0.9 ms of a 512 px tile. numba is imported here, not at the top, because importing it
    # takes a third of a second.
    import numba

    try:
        return numba.njit(cache=True, nogil=True)(function)
    except RuntimeError:  # nowhere to cache (a read-only install and no writable home): compile each run
        return numba.njit(nogil=True)(function)


def _zhang_suen_tables() -> tuple[np.ndarray, np.ndarray]:
    # Deletion conditions of both sub-iterations as lookup tables over the 8-bit
    # neighbourhood code, exactly as cv2.ximgproc.thinning(THINNING_ZHANGSUEN).
    p2, p3, p4, p5, p6, p7, p8, p9 = _BITS.T
    b = _BITS.sum(1)
    a = ((_BITS == 0) & (np.roll(_BITS, -1, axis=1) == 1)).sum(1)
    base = (b >= 2) & (b <= 6) & (a == 1)
    first = base & (p2 * p4 * p6 == 0) & (p4 * p6 * p8 == 0)
    second = base & (p2 * p4 * p8 == 0) & (p2 * p6 * p8 == 0)
    return first, second


_ZS_TABLES = _zhang_suen_tables()
_ZS_LUTS = tuple(t.astype(np.uint8) for t in _ZS_TABLES)
# correlation kernel giving each pixel its neighbourhood code (p2 = N is bit 0)
_CODE_KERNEL = np.zeros((3, 3), np.float32)
_CODE_KERNEL[_NEIGHBOURS[:, 0] + 1, _NEIGHBOURS[:, 1] + 1] = 1 << np.arange(8)


def _paper_vertex_table() -> np.ndarray:
    # The paper's rules: 1 neighbour, more than 2, or 2 not in line with the pixel.
    n = _BITS.sum(1)
    opposite = (_BITS[:, :4] & _BITS[:, 4:]).any(1)  # N-S, NE-SW, E-W, SE-NW
    return (n == 1) | (n > 2) | ((n == 2) & ~opposite)


_VERTEX_TABLE = _paper_vertex_table()


# --------------------------------------------------------------------------- 1. binarize


def binarize(image: np.ndarray, *, threshold: float = 127) -> np.ndarray:
    """Street mask of a street image (paper step 1).

    Parameters
    ----------
    image : 2-D array (rows, cols)
        A street raster: uint8 0..255 (docs/design.md: 255 street, 0 background), any
        other integer or float type on the same 0..255 scale, or bool (True is
        street). Must be finite.
    threshold : float
        A pixel is street where its value is strictly above ``threshold``
        (the paper: 127).

    Returns
    -------
    ndarray of bool, same shape: True on streets.

    Raises
    ------
    StreetlibError
        For an array that is not 2-D, not numeric, or holds NaN or infinity.
    """
    array = _as_image(image)
    if array.dtype == bool:
        return array.copy()
    if np.issubdtype(array.dtype, np.floating) and array.size and threshold >= 1 and 0 < array.max() <= 1:
        raise StreetlibError(
            f"image values lie in [0, 1] but the threshold is {threshold:g} (0..255 scale): "
            "scale the image (image * 255) or pass threshold=0.5"
        )
    return array > threshold


def _as_image(image: Any) -> np.ndarray:
    try:
        array = np.asarray(image)
    except Exception as error:  # ragged lists and the like
        raise StreetlibError(f"image is not an array: {error}") from None
    if array.ndim != 2:
        hint = " (take one band, e.g. image[0] or image[..., 0])" if array.ndim == 3 else ""
        raise StreetlibError(f"image must be a 2-D array (rows, cols); got shape {array.shape}{hint}")
    if array.dtype != bool and not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise StreetlibError(
            f"image must be bool, integer or float (0..255 scale); got dtype {array.dtype}"
        )
    if np.issubdtype(array.dtype, np.floating) and not np.isfinite(array).all():
        raise StreetlibError(
            "image holds NaN or infinite values; replace them first, e.g. np.nan_to_num(image)"
        )
    return array


# --------------------------------------------------------------------------- 2. clean


def clean(
    binary: np.ndarray,
    *,
    dilation_px: int = 1,
    min_hole_px: int = 16,
    min_speck_px: int = 16,
) -> np.ndarray:
    """Remove raster artefacts before thinning (paper step 2).

    The paper's morphological expansion: a dilation that closes tiny holes and
    merges doubled (parallel, touching) streets, followed here by what the
    paper says the step achieves but a dilation alone cannot guarantee:
    filling holes and deleting specks below a size.

    Parameters
    ----------
    binary : 2-D bool array, True on streets
    dilation_px : int
        Dilation radius in pixels (a 3 x 3 square applied this many times;
        each adds one pixel on every side of a street). 0 skips it.
    min_hole_px : int
        Background areas smaller than this (pixels, 4-connected) that do not
        touch the image border are filled. 0 skips it.
    min_speck_px : int
        Street areas smaller than this (pixels, 8-connected) that do not touch
        the border are deleted; at the border they may be a street that
        continues outside. 0 skips it.

    Returns
    -------
    ndarray of bool, same shape.
    """
    mask = np.asarray(binary, dtype=bool)
    image = mask.astype(np.uint8)
    if dilation_px > 0 and image.size:
        image = cv2.dilate(image, np.ones((3, 3), np.uint8), iterations=int(dilation_px))
    if min_hole_px > 0 and image.size:
        image |= _small_holes(image, min_hole_px)
    if min_speck_px > 0 and image.size:
        image &= 1 - _small_interior_components(image, min_speck_px, connectivity=8)
    return image.astype(bool)


_SQUARE3 = np.ones((3, 3), np.uint8)
_CROSS3 = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def _small_holes(street01: np.ndarray, min_px: int) -> np.ndarray:
    # 0/1 image of the background components (4-connected) under ``min_px`` pixels that do not
    # touch the border. One under 9 px holds no 3 x 3 square of background, so a 3 x 3 closing
    # fills all of it: only what the closing fills is labelled (a few pixels, not the whole
    # background), less the parts that touch the rest of the background.
    background = 1 - street01
    if min_px > 9:
        return _small_interior_components(background, min_px, connectivity=4)
    filled = cv2.morphologyEx(street01, cv2.MORPH_CLOSE, _SQUARE3) & background
    leaks = cv2.dilate(background - filled, _CROSS3) & filled
    return _small_interior_components(filled, min_px, connectivity=4, exclude=leaks)


def _small_interior_components(
    image01: np.ndarray, min_px: int, *, connectivity: int, exclude: np.ndarray | None = None
) -> np.ndarray:
    # 0/1 image of the components of ``image01`` smaller than ``min_px`` pixels that touch neither
    # the border nor a pixel of ``exclude``. Background is 4-connected: with 8, holes that touch at
    # a corner count as one and stay open.
    n, labels = cv2.connectedComponents(image01, connectivity=connectivity, ltype=cv2.CV_32S)
    inside = image01.astype(bool)
    label = labels[inside]
    small = np.bincount(label, minlength=n) < min_px
    small[0] = False  # label 0 is the other class
    small[np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]])] = False
    if exclude is not None:
        small[labels[exclude.astype(bool)]] = False
    out = np.zeros_like(image01)
    if small.any():
        out[inside] = small[label]
    return out


# --------------------------------------------------------------------------- 3. skeletonize


def skeletonize(binary: np.ndarray, *, pad_px: int = 0, pad_mode: str = "reflect") -> np.ndarray:
    """Zhang-Suen thinning of a street mask (paper step 3, figure (a)).

    With ``pad_px=0`` the result equals ``cv2.ximgproc.thinning(...,
    THINNING_ZHANGSUEN)`` pixel for pixel, including its habit of never
    thinning the outermost rows and columns (so a street that touches the
    border keeps its full width there, and forks). ``pad_px > 0`` pads the
    image that many pixels on every side before thinning and crops after:
    ``pad_mode="reflect"`` mirrors it, so a street that leaves the image is
    thinned as if it went on (but one that runs along the border, within a
    pixel or two, merges with its mirror image and may be cropped away);
    ``"zero"`` adds background, so the border is thinned like the rest and a
    street that leaves the image ends a pixel or two inside it.

    Parameters
    ----------
    binary : 2-D bool array, True on streets
    pad_px : int, padding in pixels (>= 0)
    pad_mode : "reflect" or "zero"

    Returns
    -------
    ndarray of bool, same shape: the one-pixel-wide skeleton.
    """
    mask = np.asarray(binary, dtype=bool)
    if pad_mode not in ("reflect", "zero"):
        raise StreetlibError(f"pad_mode must be 'reflect' or 'zero', not {pad_mode!r}")
    if pad_px > 0 and mask.size:
        pad = int(pad_px)
        border = cv2.BORDER_REFLECT if pad_mode == "reflect" else cv2.BORDER_CONSTANT
        padded = cv2.copyMakeBorder(mask.view(np.uint8), pad, pad, pad, pad, border, value=0)
        return _zhang_suen(padded.view(bool))[pad:-pad, pad:-pad]
    return _zhang_suen(mask)


def snap_to_border(edges: StreetEdges, *, max_px: float) -> StreetEdges:
    """Move dead ends within ``max_px`` of the image border onto it.

    Thinning with background outside the image ends a street that leaves the
    image a pixel or two inside it; the street went on, so its end belongs on
    the border (the outermost pixel centres). A stub whose two dead ends land
    on the same border point (a street that only grazes the image) has no
    length left and is dropped.

    Parameters
    ----------
    edges : StreetEdges (pixel units)
    max_px : float, in pixels

    Returns
    -------
    StreetEdges, a new one.
    """
    if len(edges.u) == 0 or max_px <= 0:
        return edges
    rows, cols = edges.shape
    rc = edges.node_rc.copy()
    gaps = np.stack([rc[:, 0], rows - 1 - rc[:, 0], rc[:, 1], cols - 1 - rc[:, 1]], axis=1)
    side = gaps.argmin(axis=1)
    near = (edges.degree == 1) & (gaps.min(axis=1) <= max_px) & (gaps.min(axis=1) > 0)
    target = np.array([0.0, rows - 1.0, 0.0, cols - 1.0])[side]
    axis = np.array([0, 0, 1, 1])[side]
    rc[near, axis[near]] = target[near]
    coords = edges.coords.copy()
    first, last = edges.ptr[:-1], edges.ptr[1:] - 1
    coords[first] = rc[edges.u]
    coords[last] = rc[edges.v]
    snapped = dataclasses.replace(edges, node_rc=rc, coords=coords)
    collapsed = (edges.u != edges.v) & (snapped.length_px == 0)
    return _drop_isolated(snapped.select(~collapsed)) if collapsed.any() else snapped


def _zhang_suen(mask: np.ndarray) -> np.ndarray:
    rows, cols = mask.shape
    if rows < 3 or cols < 3:
        return mask.copy()  # no interior pixel: OpenCV leaves such an image as it is too
    return _compiled(_thin)(mask.astype(np.uint8), *_ZS_LUTS).astype(bool)


def _thin(image, first_table, second_table):
    # Zhang-Suen in place on a 0/1 uint8 image, compiled (_compiled). Rounds alternate between the
    # two deletion tables; in each, the pixels whose 8-neighbourhood code the table marks are all
    # deleted at once. A pixel can only be deleted in a round if a neighbour was deleted in one of
    # the two rounds before (otherwise its code is the one it had two rounds ago, under the same
    # table), so after the first round of each table only those neighbours are looked at. The
    # outermost ring is never thinned, as in OpenCV.
    rows, cols = image.shape
    flat = image.ravel()
    size = rows * cols
    fixed = np.zeros(size, np.uint8)  # queued already, or on the outermost ring (never queued)
    fixed[:cols] = 1
    fixed[size - cols:] = 1
    fixed[::cols] = 1
    fixed[cols - 1::cols] = 1
    candidates = np.empty(size, np.int32)
    n_candidates = 0
    for p in range(size):
        if flat[p] and not fixed[p]:
            candidates[n_candidates] = p
            n_candidates += 1
    gone = np.empty(size, np.int32)
    before = np.empty(size, np.int32)  # the round before's deletions
    n_gone = 0
    rounds = 0
    while True:
        table = first_table if rounds % 2 == 0 else second_table
        gone, before = before, gone
        n_before, n_gone = n_gone, 0
        for i in range(n_candidates):
            p = candidates[i]
            if not flat[p]:
                continue  # deleted in the first round (the second looks at the first's list again)
            code = (flat[p - cols] | flat[p - cols + 1] << 1 | flat[p + 1] << 2 | flat[p + cols + 1] << 3
                    | flat[p + cols] << 4 | flat[p + cols - 1] << 5 | flat[p - 1] << 6 | flat[p - cols - 1] << 7)
            gone[n_gone] = p  # kept only where the table says so: no branch to mispredict
            n_gone += table[code]
        for i in range(n_gone):
            flat[gone[i]] = 0
        rounds += 1
        if rounds >= 2 and n_gone == 0 and n_before == 0:
            return image
        if rounds == 1:
            continue
        n_candidates = 0
        for i in range(n_gone + n_before):
            p = gone[i] if i < n_gone else before[i - n_gone]
            for q in (p - cols, p - cols + 1, p + 1, p + cols + 1, p + cols, p + cols - 1, p - 1, p - cols - 1):
                take = flat[q] & ~fixed[q]
                fixed[q] |= take
                candidates[n_candidates] = q
                n_candidates += take
        for i in range(n_candidates):
            fixed[candidates[i]] = 0


# --------------------------------------------------------------------------- 4. pixel graph


@dataclasses.dataclass(frozen=True)
class PixelGraph:
    """The skeleton as a graph of pixels (paper step 4).

    Attributes
    ----------
    shape : (rows, cols) of the skeleton image
    rc : (n, 2) int array, row and column of every skeleton pixel
    edges : (m, 2) int array, pairs of indices into ``rc`` of 8-adjacent
        pixels, each pair once
    vertex : (n,) bool array, the paper's vertex rules on the pixel's 8
        neighbours: exactly 1 neighbour, more than 2, or 2 that are not in
        line with it (figure (b); the other pixels are straight runs)
    """

    shape: tuple[int, int]
    rc: np.ndarray
    edges: np.ndarray
    vertex: np.ndarray

    @property
    def degree(self) -> np.ndarray:
        """Number of graph neighbours of every pixel, (n,) int."""
        return np.bincount(self.edges.ravel(), minlength=len(self.rc))

    def vertex_graph(self) -> StreetEdges:
        """The paper's G_s (figure (c)): vertices joined along the skeleton.

        Every vertex pixel is a node; an edge joins two vertices that are
        adjacent or linked by a straight run of non-vertex pixels.
        """
        node_of_pixel = np.full(len(self.rc), -1)
        node_of_pixel[self.vertex] = np.arange(int(self.vertex.sum()))
        return _trace(self, node_of_pixel, self.rc[self.vertex].astype(float).reshape(-1, 2))


def build_pixel_graph(skeleton: np.ndarray) -> PixelGraph:
    """The pixel graph of a skeleton, with the paper's vertex rules (step 4).

    Parameters
    ----------
    skeleton : 2-D bool array, one pixel wide, True on streets

    Returns
    -------
    PixelGraph
    """
    sk = np.asarray(skeleton, dtype=bool)
    rows, cols = sk.shape
    width = cols + 2
    padded = np.zeros((rows + 2, width), np.uint8)  # a false ring: no bounds checks
    padded[1:-1, 1:-1] = sk
    flat = padded.ravel()
    index = np.flatnonzero(flat.view(bool))  # numpy finds non-zeros ~3x faster in a bool array
    n = index.size
    codes = cv2.filter2D(padded, cv2.CV_8U, _CODE_KERNEL, borderType=cv2.BORDER_CONSTANT).ravel()[index]
    lookup = np.full(flat.size, -1, dtype=np.int32)
    lookup[index] = np.arange(n, dtype=np.int32)
    # E, SE, S, SW (Zhang-Suen positions 2..5) name every adjacency exactly once
    forward = lookup[index[:, None] + (_NEIGHBOURS[2:6, 0] * width + _NEIGHBOURS[2:6, 1])]
    src, which = np.nonzero(forward >= 0)
    edges = np.stack([src, forward[src, which]], axis=1)  # int64
    rc = np.stack(np.divmod(index, width), axis=1) - 1
    return PixelGraph(shape=(rows, cols), rc=rc, edges=edges, vertex=_VERTEX_TABLE[codes])


# --------------------------------------------------------------------------- 5. corner triangles


def remove_corner_triangles(pg: PixelGraph) -> PixelGraph:
    """Drop the longest edge of every isosceles right triangle (paper step 5, figure (d)).

    Three skeleton pixels in one 2 x 2 block are mutually adjacent: two unit
    edges and a diagonal of sqrt(2) px. The diagonal goes, so that a corner is
    one path instead of a triangle (which would make three junctions of it).

    Parameters
    ----------
    pg : PixelGraph

    Returns
    -------
    PixelGraph, a new one with fewer ``edges``; ``vertex`` is unchanged.
    """
    if len(pg.edges) == 0:
        return pg
    rows, cols = pg.shape
    width = cols + 2
    flat = (pg.rc[:, 0] + 1) * width + pg.rc[:, 1] + 1  # positions in a frame one pixel wider
    occupied = np.zeros((rows + 2) * width, bool)
    occupied[flat] = True
    a, b = flat[pg.edges[:, 0]], flat[pg.edges[:, 1]]
    dc = pg.rc[pg.edges[:, 1], 1] - pg.rc[pg.edges[:, 0], 1]
    diagonal = (dc != 0) & (b - a != dc)  # neither the same row nor the same column
    # the two other pixels of the 2 x 2 block a diagonal spans: a's row and b's column, and b's row and a's column
    drop = diagonal & (occupied[a + dc] | occupied[b - dc])
    return dataclasses.replace(pg, edges=pg.edges[np.flatnonzero(~drop)])  # row indices: faster than a mask


# --------------------------------------------------------------------------- 6. merge


@dataclasses.dataclass(frozen=True)
class StreetEdges:
    """A street graph in pixel units, as arrays (between steps 6 and georeferencing).

    Attributes
    ----------
    shape : (rows, cols) of the image
    node_rc : (n, 2) float array, node positions (row, col); pixel centres are integers
    u, v : (m,) int arrays, the end nodes of every edge
    coords : (k, 2) float array, the edges' paths (row, col) one after another,
        each from its ``u`` to its ``v`` (both ends included)
    ptr : (m + 1,) int array, edge ``i`` is ``coords[ptr[i]:ptr[i + 1]]``
    """

    shape: tuple[int, int]
    node_rc: np.ndarray
    u: np.ndarray
    v: np.ndarray
    coords: np.ndarray
    ptr: np.ndarray

    @property
    def degree(self) -> np.ndarray:
        """(n,) int: networkx's degree (a loop counts twice)."""
        n = len(self.node_rc)
        return np.bincount(self.u, minlength=n) + np.bincount(self.v, minlength=n)

    @functools.cached_property
    def length_px(self) -> np.ndarray:
        """(m,) float: path length of every edge, in pixels (computed once: the arrays are never changed in place)."""
        if len(self.u) == 0:
            return np.zeros(0)
        step = np.hypot(*np.diff(self.coords, axis=0).T)
        step[self.ptr[1:-1] - 1] = 0.0  # no step from one edge into the next
        cum = _cat(0.0, np.cumsum(step))
        return cum[self.ptr[1:] - 1] - cum[self.ptr[:-1]]

    def select(self, keep: np.ndarray) -> StreetEdges:
        """The edges where ``keep`` (bool (m,)) is True; nodes unchanged."""
        sizes = np.diff(self.ptr)
        return dataclasses.replace(
            self,
            u=self.u[keep],
            v=self.v[keep],
            coords=self.coords[np.repeat(keep, sizes)],
            ptr=_cat(0, np.cumsum(sizes[keep])),
        )

    def to_networkx(self) -> nx.MultiGraph:
        """MultiGraph (pixel units): node ``rc``; edge ``pts`` (path from ``start``) and ``start``."""
        M = nx.MultiGraph()
        M.add_nodes_from((i, {"rc": rc}) for i, rc in enumerate(self.node_rc))
        for k, (a, b) in enumerate(zip(self.u.tolist(), self.v.tolist())):
            M.add_edge(a, b, pts=self.coords[self.ptr[k]:self.ptr[k + 1]], start=a)
        return M


def merge_redundant_vertices(pg: PixelGraph, *, cluster_junctions: bool = False) -> StreetEdges:
    """Remove degree-2 vertices and merge their edges into polylines (paper step 6).

    Parameters
    ----------
    pg : PixelGraph (after :func:`remove_corner_triangles`)
    cluster_junctions : bool
        False (the paper): every pixel of degree other than 2 is a vertex, so
        a junction that the skeleton draws as several adjacent pixels of
        degree 3 becomes several vertices joined by 1-px edges. True: each
        8-connected cluster of junction pixels is one vertex at its centroid.

    Returns
    -------
    StreetEdges. An isolated ring is one node with a loop; pixels without
    neighbours are dropped.
    """
    degree = pg.degree
    node_of_pixel = np.full(len(pg.rc), -1)
    if cluster_junctions:
        junction = degree >= 3
        # clusters of 8-adjacent junction pixels, labelled on the image
        if junction.any():
            canvas = np.zeros(pg.shape, np.uint8)
            canvas[pg.rc[junction, 0], pg.rc[junction, 1]] = 1
            n_labels, labels = cv2.connectedComponents(canvas, connectivity=8, ltype=cv2.CV_32S)
            n_clusters, cluster = n_labels - 1, labels[pg.rc[junction, 0], pg.rc[junction, 1]] - 1
        else:
            n_clusters, cluster = 0, np.zeros(0, int)
        ends = np.flatnonzero(degree == 1)
        node_of_pixel[junction] = cluster
        node_of_pixel[ends] = n_clusters + np.arange(ends.size)
        counts = np.maximum(np.bincount(cluster, minlength=n_clusters), 1)[:, None]
        centroid = np.stack(
            [np.bincount(cluster, weights=pg.rc[junction, k], minlength=n_clusters) for k in (0, 1)], axis=1
        ) / counts
        node_rc = np.concatenate([centroid.reshape(-1, 2), pg.rc[ends].astype(float).reshape(-1, 2)])
    else:
        nodes = np.flatnonzero((degree != 2) & (degree > 0))
        node_of_pixel[nodes] = np.arange(nodes.size)
        node_rc = pg.rc[nodes].astype(float).reshape(-1, 2)
    return _trace(pg, node_of_pixel, node_rc)


def _walk_chains(ce: np.ndarray, n_chain: int, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # Lists every chain pixel once, chain by chain and in order along each: a walk starts at each
    # end pixel (``ends`` ascending) not yet listed and goes on through unlisted neighbours, trying
    # higher ids (ascending) before lower ones; then every pixel still unlisted (rings), ascending,
    # starts one. ``ce``: (k, 2) pairs of adjacent chain pixels, at most two per pixel. Returns the
    # listing order and where each chain starts in it.
    return _compiled(_chain_walk)(ce.astype(np.int64), int(n_chain), ends.astype(np.int64))


def _chain_walk(ce, n_chain, ends):
    up = np.full((n_chain, 2), -1, np.int64)  # each pixel's neighbours with higher ids, ascending
    down = np.full((n_chain, 2), -1, np.int64)  # and with lower ids
    for k in range(ce.shape[0]):
        lo, hi = min(ce[k, 0], ce[k, 1]), max(ce[k, 0], ce[k, 1])
        for table, at, other in ((up, lo, hi), (down, hi, lo)):
            if table[at, 0] < 0:
                table[at, 0] = other
            elif other < table[at, 0]:
                table[at, 1] = table[at, 0]
                table[at, 0] = other
            else:
                table[at, 1] = other
    listed = np.zeros(n_chain, np.bool_)
    order = np.empty(n_chain, np.int64)
    starts = np.empty(n_chain, np.int64)
    n_listed = n_starts = 0
    for seed in np.concatenate((ends, np.arange(n_chain))):
        if listed[seed]:
            continue
        starts[n_starts] = n_listed
        n_starts += 1
        pixel = seed
        while pixel >= 0:
            listed[pixel] = True
            order[n_listed] = pixel
            n_listed += 1
            following = -1
            for q in (up[pixel, 0], up[pixel, 1], down[pixel, 0], down[pixel, 1]):
                if q >= 0 and not listed[q]:
                    following = q
                    break
            pixel = following
    return order, starts[:n_starts]


def _trace(pg: PixelGraph, node_of_pixel: np.ndarray, node_rc: np.ndarray) -> StreetEdges:
    # Every pixel that is not a node has exactly two neighbours, so the
    # non-node pixels form paths and rings ("chains"). One compiled walk
    # (_walk_chains) lists each chain's pixels contiguously and in order; the
    # rest is vectorised.
    e = pg.edges
    n = len(pg.rc)
    empty = StreetEdges(pg.shape, node_rc, np.zeros(0, int), np.zeros(0, int), np.zeros((0, 2)), np.zeros(1, int))
    if len(e) == 0:
        return empty
    degree = pg.degree
    chain = (node_of_pixel < 0) & (degree > 0)
    n_chain = int(chain.sum())
    cid = np.full(n, -1)
    cid[chain] = np.arange(n_chain)
    node_a, node_b = node_of_pixel[e[:, 0]], node_of_pixel[e[:, 1]]

    # node-node adjacencies: a street with no pixel between its ends
    direct = (node_a >= 0) & (node_b >= 0) & (node_a != node_b)
    lo, hi = np.minimum(node_a[direct], node_b[direct]), np.maximum(node_a[direct], node_b[direct])
    n_nodes = len(node_rc)
    pairs = np.stack(np.divmod(np.unique(lo * n_nodes + hi), n_nodes), axis=1)  # sorted; one key: faster than unique rows
    parts_u, parts_v = [pairs[:, 0]], [pairs[:, 1]]
    parts_coords = [np.stack([node_rc[pairs[:, 0]], node_rc[pairs[:, 1]]], axis=1).reshape(-1, 2)]
    parts_sizes = [np.full(len(pairs), 2)]

    if n_chain:
        inner = (cid[e[:, 0]] >= 0) & (cid[e[:, 1]] >= 0)
        ce = cid[e[np.flatnonzero(inner)]]  # row indices: faster than a mask
        chain_degree = np.bincount(ce.ravel(), minlength=n_chain)
        order, starts = _walk_chains(ce, n_chain, np.flatnonzero(chain_degree < 2))
        stops = _cat(starts[1:], order.size)

        # the node(s) each chain end touches: at most two per chain pixel
        touch = ((cid[e[:, 0]] >= 0) & (node_b >= 0)) | ((cid[e[:, 1]] >= 0) & (node_a >= 0))
        side = cid[e[touch, 0]] >= 0
        tp = np.where(side, cid[e[touch, 0]], cid[e[touch, 1]])
        tn = np.where(side, node_b[touch], node_a[touch])
        sort = np.argsort(tp, kind="stable")
        tp, tn = tp[sort], tn[sort]
        firsts = _cat(True, tp[1:] != tp[:-1])[: tp.size]
        touch1, touch2 = np.full(n_chain, -1), np.full(n_chain, -1)
        touch1[tp[firsts]] = tn[firsts]
        touch2[tp[~firsts]] = tn[~firsts]
        head, tail = order[starts], order[stops - 1]
        u = touch1[head]
        v = np.where(head == tail, touch2[head], touch1[tail])
        pixel_rc = pg.rc[np.flatnonzero(chain)[order]].astype(float)
        ring = (u < 0) & (v < 0)  # a closed street with no junction: one node on it, and a loop
        ring_ids = len(node_rc) + np.arange(int(ring.sum()))
        node_rc = np.concatenate([node_rc, pixel_rc[starts[ring]]])
        u[ring] = v[ring] = ring_ids
        ok = (u >= 0) & (v >= 0)  # a chain hanging free at one end cannot occur on a skeleton
        starts, stops, u, v = starts[ok], stops[ok], u[ok], v[ok]
        sizes = stops - starts + 2
        ptr = _cat(0, np.cumsum(sizes))
        coords = np.empty((ptr[-1], 2))
        coords[ptr[:-1]] = node_rc[u]
        coords[ptr[1:] - 1] = node_rc[v]
        count = stops - starts
        source = np.arange(count.sum()) + np.repeat(starts - _cat(0, np.cumsum(count)[:-1]), count)
        target = np.arange(count.sum()) + np.repeat(ptr[:-1] + 1 - _cat(0, np.cumsum(count)[:-1]), count)
        coords[target] = pixel_rc[source]
        parts_u.append(u)
        parts_v.append(v)
        parts_coords.append(coords)
        parts_sizes.append(sizes)
    sizes = np.concatenate(parts_sizes)
    return StreetEdges(
        shape=pg.shape,
        node_rc=node_rc,
        u=np.concatenate(parts_u).astype(int),
        v=np.concatenate(parts_v).astype(int),
        coords=np.concatenate(parts_coords),
        ptr=_cat(0, np.cumsum(sizes)),
    )


# --------------------------------------------------------------------------- repairs (default method)


def prune_spurs(edges: StreetEdges, *, min_length_px: float, border_px: float = 1.5) -> StreetEdges:
    """Delete dead-end spurs shorter than ``min_length_px``.

    A thick junction thins into its streets plus short stubs: a stub is an
    edge from a junction (degree >= 3) to a dead end, shorter than
    ``min_length_px``. Dead ends within ``border_px`` of the image border are
    kept: there the street goes on outside the image. A junction never loses
    so many stubs that fewer than two streets remain (the longest stay).
    Degree-2 nodes left behind are merged away.

    Parameters
    ----------
    edges : StreetEdges (pixel units)
    min_length_px, border_px : float, in pixels

    Returns
    -------
    StreetEdges, a new one.
    """
    if len(edges.u) == 0:
        return edges
    deg = edges.degree
    rows, cols = edges.shape
    r, c = edges.node_rc[:, 0], edges.node_rc[:, 1]
    at_border = np.minimum.reduce([r, c, rows - 1 - r, cols - 1 - c]) < border_px
    length = edges.length_px
    dead_u, dead_v = deg[edges.u] == 1, deg[edges.v] == 1
    junction = np.where(dead_u, edges.v, edges.u)
    dead = np.where(dead_u, edges.u, edges.v)
    spur = (dead_u ^ dead_v) & (deg[junction] >= 3) & (length < min_length_px) & ~at_border[dead]
    idx = np.flatnonzero(spur)
    if idx.size == 0:
        return edges
    order = idx[np.lexsort((length[idx], junction[idx]))]
    group = junction[order]
    rank = np.arange(order.size) - np.searchsorted(group, group)  # shortest first within a junction
    drop = np.zeros(len(edges.u), bool)
    drop[order[rank < deg[group] - 2]] = True
    return _merge_degree_two(_drop_isolated(edges.select(~drop)))


def consolidate_junctions(edges: StreetEdges, *, max_length_px: float) -> StreetEdges:
    """Merge junctions joined by a street shorter than ``max_length_px``.

    The skeleton of an X crossing is two T junctions a pixel or two apart,
    and a wide junction can split into several; each group of junctions
    (degree >= 3) linked by such short edges becomes one junction at the
    group's mean position, and the short edges vanish, as do loops shorter
    than ``max_length_px`` (slivers inside a junction). Degree-2 nodes left
    behind are merged away.

    Parameters
    ----------
    edges : StreetEdges (pixel units)
    max_length_px : float, in pixels

    Returns
    -------
    StreetEdges, a new one.
    """
    if len(edges.u) == 0:
        return edges
    deg = edges.degree
    length = edges.length_px
    u, v = edges.u, edges.v
    short = (length < max_length_px) & ((u == v) | ((deg[u] >= 3) & (deg[v] >= 3)))
    if not short.any():
        return edges
    n = len(edges.node_rc)
    link = short & (u != v)
    _, group = connected_components(
        sparse.coo_matrix((np.ones(int(link.sum())), (u[link], v[link])), shape=(n, n)), directed=False
    )
    size = np.bincount(group)
    centre = np.stack([np.bincount(group, weights=edges.node_rc[:, k]) for k in (0, 1)], axis=1) / size[:, None]
    kept = edges.select(~short)
    coords = kept.coords.copy()
    moved_u, moved_v = size[group[kept.u]] > 1, size[group[kept.v]] > 1
    coords[kept.ptr[:-1][moved_u]] = centre[group[kept.u[moved_u]]]
    coords[kept.ptr[1:][moved_v] - 1] = centre[group[kept.v[moved_v]]]
    merged = dataclasses.replace(kept, node_rc=centre, u=group[kept.u], v=group[kept.v], coords=coords)
    return _merge_degree_two(_drop_isolated(merged))


def refine_junctions(
    edges: StreetEdges, *, max_shift_px: float, near_px: float = 2.0, far_px: float = 8.0
) -> StreetEdges:
    """Move every junction to where its streets, extended, meet.

    The skeleton bends into a junction (towards the obtuse side of a Y, off
    centre where a wide street meets a narrow one), so its junction pixels
    sit a pixel or three from the crossing of the streets' centre lines. Each
    street leaving a junction (degree >= 3) is taken as the line through its
    points ``near_px`` and ``far_px`` along it (at most a third and two thirds
    of its length); the junction moves to the least-squares meeting point of
    those lines when that is well defined (the streets are not all parallel)
    and no farther than ``max_shift_px``.

    Parameters
    ----------
    edges : StreetEdges (pixel units)
    max_shift_px, near_px, far_px : float, in pixels

    Returns
    -------
    StreetEdges, a new one (edge ends follow their nodes).
    """
    if len(edges.u) == 0 or max_shift_px <= 0:
        return edges
    deg = edges.degree
    coords, ptr = edges.coords, edges.ptr
    step = np.hypot(*np.diff(coords, axis=0).T)
    step[ptr[1:-1] - 1] = 0.0
    cum = _cat(0.0, np.cumsum(step))
    first, last = cum[ptr[:-1]], cum[ptr[1:] - 1]

    def point_at(k: np.ndarray, position: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(cum, position, side="right") - 1, ptr[k], ptr[k + 1] - 2)
        f = np.clip((position - cum[i]) / np.maximum(cum[i + 1] - cum[i], 1e-9), 0, 1)[:, None]
        return coords[i] * (1 - f) + coords[i + 1] * f

    nodes, near, far = [], [], []
    for node, from_start in ((edges.u, True), (edges.v, False)):
        k = np.flatnonzero((deg[node] >= 3) & (edges.u != edges.v) & (np.diff(ptr) >= 2))
        length = last[k] - first[k]
        s1, s2 = np.minimum(near_px, length / 3), np.minimum(far_px, length * 2 / 3)
        nodes.append(node[k])
        near.append(point_at(k, first[k] + s1 if from_start else last[k] - s1))
        far.append(point_at(k, first[k] + s2 if from_start else last[k] - s2))
    node, a = np.concatenate(nodes), np.concatenate(near)
    d = np.concatenate(far) - a
    norm = np.hypot(d[:, 0], d[:, 1])
    keep = norm > 0.5
    node, a, d = node[keep], a[keep], d[keep] / norm[keep, None]
    # sum over a junction's streets of the projector onto each street's normal
    normal = np.eye(2)[None] - d[:, :, None] * d[:, None, :]
    A = np.zeros((len(deg), 2, 2))
    B = np.zeros((len(deg), 2))
    np.add.at(A, node, normal)
    np.add.at(B, node, np.einsum("kij,kj->ki", normal, a))
    junctions = np.flatnonzero(deg >= 3)
    junctions = junctions[np.linalg.eigvalsh(A[junctions])[:, 0] > 0.3]  # streets not all parallel
    if junctions.size == 0:
        return edges
    meet = np.linalg.solve(A[junctions], B[junctions][..., None])[..., 0]
    close = np.hypot(*(meet - edges.node_rc[junctions]).T) <= max_shift_px
    node_rc = edges.node_rc.copy()
    node_rc[junctions[close]] = meet[close]
    coords = coords.copy()
    coords[ptr[:-1]] = node_rc[edges.u]
    coords[ptr[1:] - 1] = node_rc[edges.v]
    return dataclasses.replace(edges, node_rc=node_rc, coords=coords)


def _drop_isolated(edges: StreetEdges) -> StreetEdges:
    used = edges.degree > 0
    if used.all():
        return edges
    new_id = np.cumsum(used) - 1
    return dataclasses.replace(edges, node_rc=edges.node_rc[used], u=new_id[edges.u], v=new_id[edges.v])


def _merge_degree_two(edges: StreetEdges) -> StreetEdges:
    # Nodes of degree 2 (other than a lone loop's) join two edges into one.
    # They are few after pruning, so chains are walked in Python, per edge,
    # and the coordinates are gathered once at the end.
    deg = edges.degree
    u, v = edges.u, edges.v
    has_loop = np.zeros(len(deg), bool)
    has_loop[u[u == v]] = True
    joint = (deg == 2) & ~has_loop
    if not joint.any():
        return edges
    touching = np.flatnonzero(joint[u] | joint[v]).tolist()
    incident: dict[int, list[int]] = {}
    for k in touching:
        for end in (int(u[k]), int(v[k])):
            if joint[end]:
                incident.setdefault(end, []).append(k)
    ul, vl = u.tolist(), v.tolist()

    def step(k: int, node: int) -> tuple[int, bool, int]:
        # the edge after k through the joint ``node``: (edge, runs v->u, far end)
        a, b = incident[node]
        nk = b if a == k else a
        rev = vl[nk] == node
        return nk, rev, (ul[nk] if rev else vl[nk])

    done = np.zeros(len(u), bool)
    new_u, new_v, chains = [], [], []
    for k in touching:
        if done[k]:
            continue
        forward, prev, node, ring = [], k, vl[k], False
        while joint[node]:
            nk, rev, far = step(prev, node)
            if nk == k:  # round a ring of joints and back to the start
                ring = True
                break
            forward.append((nk, rev))
            prev, node = nk, far
        backward, start = [], ul[k]
        if ring:
            node = start
        else:
            prev = k
            while joint[start]:
                nk, rev, far = step(prev, start)
                backward.append((nk, rev))
                prev, start = nk, far
        chain = [(kk, not rev) for kk, rev in reversed(backward)] + [(k, False)] + forward
        for kk, _ in chain:
            done[kk] = True
        new_u.append(start)
        new_v.append(node)
        chains.append(chain)
    keep = np.flatnonzero(~done)
    segments = [edges.coords[edges.ptr[k]:edges.ptr[k + 1]] for k in keep.tolist()]
    for chain in chains:
        parts = [edges.coords[edges.ptr[k]:edges.ptr[k + 1]][:: -1 if rev else 1] for k, rev in chain]
        segments.append(np.concatenate([parts[0]] + [p[1:] for p in parts[1:]]))
    merged = StreetEdges(
        shape=edges.shape,
        node_rc=edges.node_rc,
        u=_cat(u[keep], np.array(new_u, dtype=int)),
        v=_cat(v[keep], np.array(new_v, dtype=int)),
        coords=np.concatenate(segments),
        ptr=_cat(0, np.cumsum([len(s) for s in segments])).astype(int),
    )
    return _drop_isolated(merged)


# --------------------------------------------------------------------------- georeference


def georeference(
    edges: StreetEdges, transform: Affine, crs: Any = None, *, smooth_iterations: int = 0, simplify_m: float = 0.0
) -> nx.Graph:
    """Pixel-space edges -> the street graph of docs/design.md "Conventions" (figure (f)).

    Parameters
    ----------
    edges : StreetEdges (pixel units)
    transform : rasterio Affine, pixel (col, row) corner -> CRS; pixel
        centres are at +0.5
    crs : anything pyproj accepts, or None for an unknown local metric frame
    smooth_iterations : passes of a [1, 2, 1] / 4 filter along every path
        (ends fixed) before simplifying; one pass turns the 4-connected
        staircase that thinning leaves on a diagonal into a straight line,
        whose length is then right (a staircase is up to 41 % longer)
    simplify_m : Douglas-Peucker tolerance in CRS units (metres); 0 keeps the
        pixel path

    Returns
    -------
    networkx.Graph with nodes 0..n-1 (``x``, ``y``), edges with ``length``
    (CRS units) and ``geometry`` (LineString from the smaller node id to the
    larger), ``graph["crs"]``.
    """
    G = nx.Graph(crs=crs)
    edges = _split_parallel(edges)
    node_xy = _to_xy(edges.node_rc, transform)
    # networkx's add_* methods cost ~10 us per item; the adjacency dicts are
    # filled directly (the documented data structure of nx.Graph)
    G._node.update((i, {"x": x, "y": y}) for i, (x, y) in enumerate(node_xy.tolist()))
    G._adj.update((i, {}) for i in range(len(node_xy)))
    m = len(edges.u)
    if m == 0:
        return G
    if smooth_iterations > 0:
        edges = _smooth(edges, int(smooth_iterations))
    flip = edges.u > edges.v
    a, b = np.where(flip, edges.v, edges.u), np.where(flip, edges.u, edges.v)
    # reverse the flipped edges' coordinates, in one gather
    sizes = np.diff(edges.ptr)
    start = np.repeat(edges.ptr[:-1], sizes)
    pos = np.arange(edges.ptr[-1]) - start
    pos = np.where(np.repeat(flip, sizes), np.repeat(sizes, sizes) - 1 - pos, pos) + start
    lines = shapely.linestrings(_to_xy(edges.coords[pos], transform), indices=np.repeat(np.arange(m), sizes))
    if simplify_m > 0:
        simple = shapely.simplify(lines, simplify_m, preserve_topology=False)
        # a loop must stay a loop: Douglas-Peucker may fold it onto a segment
        folded = (edges.u == edges.v) & (shapely.get_num_coordinates(simple) < 4)
        lines = np.where(folded, lines, simple)
    adj = G._adj
    for i, j, line, length in zip(a.tolist(), b.tolist(), lines.tolist(), shapely.length(lines).tolist()):
        data = {"geometry": line, "length": length}
        adj[i][j] = data
        adj[j][i] = data
    return G


def _pixel_size(transform: Affine) -> float:
    return math.sqrt(abs(transform.a * transform.e - transform.b * transform.d))


def _split_parallel(edges: StreetEdges) -> StreetEdges:
    # A simple graph holds one edge per node pair and one loop per node: a
    # second street between two nodes is cut in two at its middle point, a
    # second loop in three (few per tile, so a loop per such edge is fine).
    a, b = np.minimum(edges.u, edges.v), np.maximum(edges.u, edges.v)
    key = a * (len(edges.node_rc) + 1) + b
    first = np.zeros(len(key), bool)
    first[np.unique(key, return_index=True)[1]] = True
    if first.all():
        return edges
    node_rc = [edges.node_rc]
    next_node = len(edges.node_rc)
    u, v, pieces = [], [], []
    for k in np.flatnonzero(~first).tolist():
        pts = edges.coords[edges.ptr[k]:edges.ptr[k + 1]]
        parts = 3 if edges.u[k] == edges.v[k] else 2
        while len(pts) < parts + 2:  # too few points to cut at: add midpoints
            dense = np.empty((2 * len(pts) - 1, 2))
            dense[0::2], dense[1::2] = pts, (pts[:-1] + pts[1:]) / 2
            pts = dense
        cuts = [round(i * (len(pts) - 1) / parts) for i in range(parts + 1)]
        ends = [int(edges.u[k])] + list(range(next_node, next_node + parts - 1)) + [int(edges.v[k])]
        node_rc.append(pts[cuts[1:-1]])
        next_node += parts - 1
        for i in range(parts):
            u.append(ends[i])
            v.append(ends[i + 1])
            pieces.append(pts[cuts[i]:cuts[i + 1] + 1])
    keep = edges.select(first)
    sizes = [len(p) for p in pieces]
    return StreetEdges(
        shape=edges.shape,
        node_rc=np.concatenate(node_rc),
        u=_cat(keep.u, np.array(u, dtype=int)),
        v=_cat(keep.v, np.array(v, dtype=int)),
        coords=np.concatenate([keep.coords, *pieces]),
        ptr=_cat(keep.ptr[:-1], keep.ptr[-1] + _cat(0, np.cumsum(sizes))).astype(int),
    )


def _smooth(edges: StreetEdges, iterations: int) -> StreetEdges:
    coords = edges.coords.copy()
    ends = np.concatenate([edges.ptr[:-1], edges.ptr[1:] - 1])  # fixed; every other point's neighbours are on its edge
    for _ in range(iterations):
        fixed = coords[ends]
        coords[1:-1] = (coords[:-2] + 2 * coords[1:-1] + coords[2:]) / 4
        coords[ends] = fixed
    return dataclasses.replace(edges, coords=coords)


def _to_xy(rc: np.ndarray, transform: Affine) -> np.ndarray:
    a, b, c, d, e, f = transform.a, transform.b, transform.c, transform.d, transform.e, transform.f
    col, row = rc[:, 1] + 0.5, rc[:, 0] + 0.5
    return np.stack([a * col + b * row + c, d * col + e * row + f], axis=1)


# --------------------------------------------------------------------------- pipeline


@dataclasses.dataclass(frozen=True)
class ExtractionSteps:
    """Every intermediate of one extraction, for the paper's figure (a)-(f).

    Attributes
    ----------
    binary : bool mask after :func:`binarize`
    cleaned : bool mask after :func:`clean`
    skeleton : bool skeleton, figure (a)
    pixel_graph : PixelGraph with the vertex rule, figure (b); its
        :meth:`PixelGraph.vertex_graph` is G_s, figure (c)
    triangles_removed : PixelGraph after :func:`remove_corner_triangles`, figure (d)
    merged : StreetEdges (pixel units) after :func:`merge_redundant_vertices`,
        and for the default method also after spur pruning and junction
        consolidation, figure (e)
    graph : the final street graph, figure (f)
    method : the method's name
    params : the parameters used
    transform : the affine transform used
    """

    binary: np.ndarray
    cleaned: np.ndarray
    skeleton: np.ndarray
    pixel_graph: PixelGraph
    triangles_removed: PixelGraph
    merged: StreetEdges
    graph: nx.Graph
    method: str
    params: dict[str, Any]
    transform: Affine


def extract_steps(
    image: np.ndarray,
    *,
    transform: Affine | None = None,
    crs: Any = None,
    method: str = "streetlib",
    **params: Any,
) -> ExtractionSteps:
    """Run the extraction and keep every intermediate (see :func:`extract_graph`)."""
    if method not in METHODS:
        raise StreetlibError(f"unknown extraction method {method!r}; choose one of {', '.join(METHODS)}")
    unknown = sorted(set(params) - set(METHODS[method]) - {"resolution_m"})
    if unknown:
        raise StreetlibError(
            f"unknown extraction parameter(s) {', '.join(unknown)}; valid: {', '.join(METHODS[method])}, resolution_m"
        )
    resolution_m = params.pop("resolution_m", None)
    p = {**METHODS[method], **params}
    for name, value in p.items():
        if name in ("cluster_junctions", "pad_mode"):
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value) or value < 0:
            raise StreetlibError(f"extraction parameter {name} must be a number >= 0; got {value!r}")
    transform = _resolve_transform(transform, resolution_m)
    pixel_m = _pixel_size(transform)

    binary = binarize(image, threshold=p["threshold"])
    if binary.size and binary.all():
        raise StreetlibError(
            "image is street everywhere (every pixel above the threshold): nothing to extract; "
            "check the threshold and the image"
        )
    cleaned = binary
    skeleton = binary
    for _ in range(max(int(p["iterations"]), 1)):  # the paper: dilation and thinning may be repeated
        cleaned = clean(skeleton, dilation_px=p["dilation_px"], min_hole_px=p["min_hole_px"], min_speck_px=p["min_speck_px"])
        skeleton = skeletonize(cleaned, pad_px=p["pad_px"], pad_mode=p["pad_mode"])
    pg = build_pixel_graph(skeleton)
    tri = remove_corner_triangles(pg)
    merged = merge_redundant_vertices(tri, cluster_junctions=p["cluster_junctions"])
    if p["snap_border_px"] > 0:
        merged = snap_to_border(merged, max_px=p["snap_border_px"])
    if p["min_spur_m"] > 0:
        merged = prune_spurs(merged, min_length_px=p["min_spur_m"] / pixel_m)
    if p["junction_merge_m"] > 0:
        merged = consolidate_junctions(merged, max_length_px=p["junction_merge_m"] / pixel_m)
    if p["junction_shift_m"] > 0:
        merged = refine_junctions(merged, max_shift_px=p["junction_shift_m"] / pixel_m)
    graph = georeference(merged, transform, crs, smooth_iterations=p["smooth_iterations"], simplify_m=p["simplify_m"])
    return ExtractionSteps(
        binary=binary, cleaned=cleaned, skeleton=skeleton, pixel_graph=pg, triangles_removed=tri,
        merged=merged, graph=graph, method=method, params={**p, "resolution_m": pixel_m}, transform=transform,
    )


def extract_graph(
    image: np.ndarray,
    *,
    transform: Affine | None = None,
    crs: Any = None,
    method: str = "streetlib",
    **params: Any,
) -> nx.Graph:
    """Extract the street graph of a street raster.

    Parameters
    ----------
    image : 2-D array (rows, cols)
        Street raster, uint8 0/255 by docs/design.md (any numeric type on the 0..255
        scale, or bool). An image with no street gives an empty graph; one
        that is street everywhere raises.
    transform : rasterio Affine, optional
        Pixel (col, row) corner -> CRS coordinates. Default: ``resolution_m``
        (5 m) per pixel, north up, the image's top-left corner at (0, 0), so
        ``y`` is negative.
    crs : optional
        Stored in ``G.graph["crs"]`` (e.g. ``"EPSG:32635"``); None if unknown.
    method : "streetlib" (default) or "paper"
        ``"paper"`` runs the paper's steps exactly; ``"streetlib"`` adds the
        repairs described in the module docstring.
    **params
        Override the method's parameters (:data:`METHODS`):
        ``threshold`` (0..255), ``dilation_px``, ``min_hole_px``,
        ``min_speck_px``, ``iterations`` (dilation + thinning rounds),
        ``pad_px``, ``pad_mode``, ``snap_border_px``, ``cluster_junctions``,
        ``junction_merge_m``, ``junction_shift_m``,
        ``min_spur_m``, ``smooth_iterations``, ``simplify_m`` (metres), and ``resolution_m`` (only
        without ``transform``).

    Returns
    -------
    networkx.Graph following docs/design.md "Conventions".

    Raises
    ------
    StreetlibError
        For input that is not a 2-D numeric finite array, an image that is
        street everywhere, an unknown method or parameter.

    Examples
    --------
    A plus of two 3 px streets across a 64 px (320 m) raster: one junction, four ends.

    >>> import numpy as np
    >>> from streetlib.extract import extract_graph
    >>> image = np.zeros((64, 64), np.uint8)
    >>> image[31:34, :] = 255
    >>> image[:, 31:34] = 255
    >>> G = extract_graph(image)
    >>> sorted(d for _, d in G.degree())
    [1, 1, 1, 1, 4]
    >>> round(sum(d["length"] for *_, d in G.edges(data=True)))  # metres, pixel centre to pixel centre
    630
    """
    return extract_steps(image, transform=transform, crs=crs, method=method, **params).graph


def _resolve_transform(transform: Affine | None, resolution_m: float | None) -> Affine:
    if transform is None:
        res = DEFAULT_RESOLUTION_M if resolution_m is None else float(resolution_m)
        if not (res > 0 and math.isfinite(res)):
            raise StreetlibError(f"resolution_m must be a positive number of metres; got {resolution_m!r}")
        return Affine(res, 0.0, 0.0, 0.0, -res, 0.0)
    if resolution_m is not None:
        raise StreetlibError("give either transform or resolution_m, not both")
    if not isinstance(transform, Affine):
        # a bare 6-tuple is ambiguous (GDAL's geotransform orders it differently)
        raise StreetlibError(
            f"transform must be an affine.Affine (e.g. rasterio.transform.from_origin(west, north, 5, 5)); "
            f"got {type(transform).__name__}"
        )
    if transform.is_degenerate:
        raise StreetlibError("transform is degenerate (zero pixel size); check the raster's georeference")
    return transform
