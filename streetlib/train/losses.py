"""The paper's least-squares (LSGAN) losses, eqs. (2) and (3); raw patch scores in, scalars out."""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F


def lsgan_discriminator_loss(d_real: torch.Tensor, d_fake: torch.Tensor) -> torch.Tensor:
    """Paper eq. (3): L_D = 1/2 E[(D(y, F) - 1)^2] + 1/2 E[D(G(F), F)^2].

    Parameters
    ----------
    d_real, d_fake : float, any shape (one raw score per patch); means over all elements

    Returns
    -------
    scalar float tensor, >= 0
    """
    return 0.5 * torch.mean((d_real - 1.0) ** 2) + 0.5 * torch.mean(d_fake**2)


def lsgan_generator_loss(d_fake: torch.Tensor) -> torch.Tensor:
    """Paper eq. (2): L_G = E[(D(G(F), F) - 1)^2]. ``d_fake``: raw patch scores, any shape."""
    return torch.mean((d_fake - 1.0) ** 2)


# --------------------------------------------------------------------------- optional terms, not the paper's


def feature_matching_loss(activations: list[list[torch.Tensor]], *, pool: bool = False) -> torch.Tensor:
    """pix2pixHD's feature matching: mean over scales and blocks of L1(D's activation on G's tile, on the real).

    Parameters
    ----------
    activations : per scale, D's block outputs (B, C, h, w) on the batch [real; fake] (real first, equal halves)
    pool : compare each tile's per-channel means over (h, w) instead of each position: how much of
        what D sees the tile holds, not where. Per position, a real layout moved by 32 px costs more
        than an empty tile (benchmarks/RESULTS.md "What L_G charges for a misplaced street"), so a G
        unsure where a street goes is paid to leave it out.

    Returns
    -------
    scalar float tensor, >= 0; no gradient reaches the real half. A G that matches D's statistics of
    real tiles at every layer cannot win by exploiting one feature, which steadies GAN training.

    Examples
    --------
    >>> real, moved = torch.zeros(1, 1, 4, 4), torch.zeros(1, 1, 4, 4)
    >>> real[..., 0, 0], moved[..., 3, 3] = 1.0, 1.0
    >>> round(feature_matching_loss([[torch.cat([real, moved])]]).item(), 3)
    0.125
    >>> feature_matching_loss([[torch.cat([real, moved])]], pool=True).item()
    0.0
    """
    def summary(a: torch.Tensor) -> torch.Tensor:
        return a.float().mean(dim=(2, 3)) if pool else a.float()

    terms = [torch.mean(torch.abs(summary(fake) - summary(real.detach())))
             for scale in activations for real, fake in (a.chunk(2) for a in scale)]
    return torch.stack(terms).mean()


def gaussian_blur(x: torch.Tensor, sigma_px: float) -> torch.Tensor:
    """(B, C, H, W) blurred by a Gaussian of std ``sigma_px`` (two 1-D passes, kernel radius ceil(3 sigma),
    reflect padding); differentiable, same shape and dtype. ``sigma_px`` <= 0 returns ``x``.

    >>> x = torch.zeros(1, 1, 9, 9); x[..., 4, 4] = 1.0
    >>> y = gaussian_blur(x, 1.0)
    >>> round(float(y.sum()), 4), float(y[..., 4, 4]) < 1.0
    (1.0, True)
    """
    if sigma_px <= 0:
        return x
    radius = max(1, math.ceil(3.0 * sigma_px))
    taps = torch.exp(-0.5 * (torch.arange(-radius, radius + 1, dtype=torch.float32) / sigma_px) ** 2)
    taps = (taps / taps.sum()).to(x.device, x.dtype)
    channels = x.shape[1]
    rows = taps.view(1, 1, -1, 1).repeat(channels, 1, 1, 1)
    cols = taps.view(1, 1, 1, -1).repeat(channels, 1, 1, 1)
    x = F.conv2d(F.pad(x, (0, 0, radius, radius), mode="reflect"), rows, groups=channels)
    return F.conv2d(F.pad(x, (radius, radius, 0, 0), mode="reflect"), cols, groups=channels)


def density_loss(fake: torch.Tensor, real: torch.Tensor, cell_px: int, *, per_tile: bool = False) -> torch.Tensor:
    """Mean |street share of G's tile - street share of the real tile| over cells of ``cell_px`` x ``cell_px``.

    Parameters
    ----------
    fake, real : (B, 1, S, S) layouts in [-1, 1]; S a multiple of ``cell_px``
    cell_px : side of a cell in pixels (16 px is 80 m at the paper's 5 m/px)
    per_tile : return each tile's mean over its cells, (B,), instead of the mean over the batch

    Returns
    -------
    float tensor in [0, 1], scalar or (B,); no gradient reaches ``real``. Unlike a per-pixel L1 it does not say
    where a street goes inside a cell, only how much street the cell holds: the adversarial loss
    keeps the shapes, this term keeps G from drawing a few long curves where the real tile is dense.

    Examples
    --------
    >>> full, empty = torch.ones(1, 1, 32, 32), -torch.ones(1, 1, 32, 32)
    >>> float(density_loss(full, empty, 16)), float(density_loss(full, full, 16))
    (1.0, 0.0)
    """
    street = torch.cat([fake.float(), real.detach().float()])
    shares = F.avg_pool2d((street + 1) / 2, cell_px).chunk(2)
    per_cell = torch.abs(shares[0] - shares[1])
    return per_cell.mean(dim=(1, 2, 3)) if per_tile else per_cell.mean()


def ray_offsets(radius_px: int) -> list[list[tuple[int, int]]]:
    """Digital rays of ``radius_px`` pixels from a pixel, in the order of their angle: per ray the offsets
    (dy, dx) of its pixels from 1 px out to ``radius_px``; rays that end in the same pixel are kept once.

    >>> ray_offsets(1)
    [[(0, 1)], [(1, 1)], [(1, 0)], [(1, -1)], [(0, -1)], [(-1, -1)], [(-1, 0)], [(-1, 1)]]
    """
    samples = max(8, math.ceil(2 * math.pi * radius_px) + 1)
    rays: list[list[tuple[int, int]]] = []
    for k in range(samples):
        angle = 2 * math.pi * k / samples
        ray = [(round(t * math.sin(angle)), round(t * math.cos(angle))) for t in range(1, radius_px + 1)]
        if all(ray[-1] != other[-1] for other in rays):
            rays.append(ray)
    return rays


def streets_leaving(street: torch.Tensor, radius_px: int, beyond: str = "constant") -> tuple[torch.Tensor, torch.Tensor]:
    """Per pixel, how many streets leave it running on for ``radius_px``, and how much street its least
    street ray holds (1 inside a blob wider than two rays, where no street leaves because all is street).

    Parameters
    ----------
    street : (B, 1, S, S) street in [0, 1] (1 street)
    radius_px : how far a street must run from the pixel to count
    beyond : what lies outside the tile: ``constant``, no street; ``replicate``, its border pixels run on
        (a street that leaves the tile runs on beyond it)

    Returns
    -------
    (leaving, least_ray), both (B, 1, S, S) float tensors: ``leaving`` >= 0 (2 on a stroke, 3 at a T, 4
    at a crossing, 1 at a street's end), ``least_ray`` in [0, 1]. A ray from the pixel is as much street
    as its least street pixel; turning once round the rays, each street leaving the pixel is one rise, so
    the sum of the rises counts them.
    """
    size = street.shape[-1]
    padded = F.pad(street.float(), (radius_px,) * 4, mode=beyond)

    def shifted(dy: int, dx: int) -> torch.Tensor:
        return padded[..., radius_px + dy:radius_px + dy + size, radius_px + dx:radius_px + dx + size]

    rays = torch.cat([torch.stack([shifted(dy, dx) for dy, dx in ray]).amin(dim=0) for ray in ray_offsets(radius_px)], dim=1)
    leaving = torch.relu(rays - rays.roll(1, dims=1)).sum(dim=1, keepdim=True)
    return leaving, rays.amin(dim=1, keepdim=True)


def junction_share(street: torch.Tensor, radius_px: int) -> torch.Tensor:
    """Per tile, the share of its pixels that lie on a street from which three or more streets run on for
    ``radius_px``: a count of junctions (some 30 pixels each at 5 px, for streets 3-4 px wide) that has a gradient.

    Parameters
    ----------
    street : (B, 1, S, S) street in [0, 1] (1 street); outside the tile counts as no street
    radius_px : how far a street must run from the pixel to count; wider than a street, narrower than a block
        (5 px, 25 m at 5 m/px, for streets 3-4 px wide)

    Returns
    -------
    (B,) float tensor, >= 0 (0 for a tile of strokes without branches); the streets counted by
    :func:`streets_leaving`. Along rays, not on a circle: a circle also counts marks beside a stroke that
    no street joins to it (benchmarks/RESULTS.md "A junction term"). On real tiles it ranks tiles
    as their extracted junctions do (Spearman 0.97 at 5 px).

    Examples
    --------
    >>> line = torch.zeros(1, 1, 32, 32); line[..., 15:18, :] = 1.0
    >>> cross = line.clone(); cross[..., :, 15:18] = 1.0
    >>> dots = line.clone(); dots[..., 10, ::4] = 1.0  # marks beside the stroke, not joined to it
    >>> float(junction_share(line, 5)), float(junction_share(dots, 5)), float(junction_share(cross, 5)) > 0
    (0.0, 0.0, True)
    """
    leaving, _ = streets_leaving(street, radius_px)
    # the gradient flows through the rays (how many streets leave a pixel), not through the pixel
    # itself: through it, a G short of junctions is paid to fill the corners of those it has
    return torch.mean(street.detach().float() * torch.relu(leaving - 2), dim=(1, 2, 3))


def dead_end_share(street: torch.Tensor, radius_px: int, border_ends: bool = True) -> torch.Tensor:
    """Per tile, the share of its pixels that lie on a street from which fewer than two streets run on for
    ``radius_px``: the last ``radius_px`` of each street's end (counted once) and each mark too short to run
    anywhere (counted twice). A measurement (benchmarks/junction_proxy.py ``--count dead-ends``): it told
    that the junction term's layouts are in pieces without more ends than the real tiles, so no term on it
    was trained (benchmarks/RESULTS.md "Pieces without ends").

    Parameters
    ----------
    street : (B, 1, S, S) street in [0, 1] (1 street)
    radius_px : see :func:`junction_share`
    border_ends : count a street that leaves the tile as ending at its border (as on the real tile as on
        G's); False: it runs on beyond the tile, so that only the ends inside the tile count

    Returns
    -------
    (B,) float tensor, >= 0: near 0 for strokes that close on themselves (a pixel or two at a sharp corner,
    where a ray leaves the stroke, counts). The rim of a blob wider than a street counts too (from its rim
    a blob looks like a wide street's end); its inside does not.

    Examples
    --------
    >>> ring = torch.zeros(1, 1, 32, 32); ring[..., 4:28, 4:28] = 1.0; ring[..., 7:25, 7:25] = 0.0
    >>> broken = ring.clone(); broken[..., 4:7, 14:18] = 0.0  # the ring cut once: two ends
    >>> round(float(dead_end_share(ring, 5)), 3), float(dead_end_share(broken, 5)) > 0.02
    (0.004, True)
    """
    leaving, least_ray = streets_leaving(street, radius_px, "constant" if border_ends else "replicate")
    # inside a blob every ray is street and none "leaves": not an end
    return torch.mean(street.float() * (1 - least_ray) * torch.relu(2 - leaving), dim=(1, 2, 3))


# street share below which a tile counts as this much street when junctions are held per street pixel:
# a tile with a short stroke or two (real training tiles average 0.12) would otherwise weigh 10-100x
JUNCTION_STREET_FLOOR = 0.02


def junction_loss(fake: torch.Tensor, real: torch.Tensor, radius_px: int, per_street: bool = False) -> torch.Tensor:
    """Mean over tiles of |junction share of G's tile - of the real tile| (:func:`junction_share`).

    Parameters
    ----------
    fake, real : (B, 1, S, S) layouts in [-1, 1]
    radius_px : see :func:`junction_share`
    per_street : divide each tile's junction share by its street share (at least
        :data:`JUNCTION_STREET_FLOOR`), so that the term compares junctions per street pixel

    Returns
    -------
    scalar float tensor, >= 0; no gradient reaches ``real``. With the amount of street held (the
    street share asked of G, or :func:`density_loss`), how many junctions that street makes. Per
    tile pixel, a G short of junctions is also paid to draw more street (each new stroke can cross
    others); per street pixel, more street lowers the share unless it branches, and so a tile with
    too many junctions per street pixel is paid to add street that does not branch (its pilot drew
    1.62x Holly Springs' street, benchmarks/RESULTS.md).

    Examples
    --------
    >>> line = -torch.ones(1, 1, 32, 32); line[..., 15:18, :] = 1.0
    >>> float(junction_loss(line, line, 5))
    0.0
    """
    street = (torch.cat([fake.float(), real.detach().float()]) + 1) / 2
    shares = junction_share(street, radius_px)
    if per_street:
        shares = shares / street.mean(dim=(1, 2, 3)).clamp_min(JUNCTION_STREET_FLOOR)
    fake_share, real_share = shares.chunk(2)
    return torch.mean(torch.abs(fake_share - real_share))


def street_pieces(street: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 8-connected pieces of a bool street mask: (labels, int (S, S), 0 off the street; sizes, the pixels of
    piece 1, 2, ...). The input is not changed.

    >>> street = np.zeros((5, 5), bool); street[0, :2] = street[4, 1:] = True
    >>> street_pieces(street)[1].tolist()
    [2, 4]
    """
    from scipy import ndimage

    labels, count = ndimage.label(street, structure=np.ones((3, 3)))
    return labels, np.bincount(labels.ravel(), minlength=count + 1)[1:]


def largest_piece_share(street: np.ndarray) -> float:
    """The share of a bool street mask's pixels in its largest 8-connected piece; 1.0 for no street (nothing to
    join). The input is not changed.

    >>> street = np.zeros((5, 5), bool); street[0, :2] = street[4, 1:] = True
    >>> round(largest_piece_share(street), 3)
    0.667
    """
    sizes = street_pieces(street)[1]
    return float(sizes.max() / sizes.sum()) if sizes.size else 1.0


def bridge_mask(street: np.ndarray, reach_px: float, real_piece_share: float = 1.0, min_piece_px: int = 20) -> np.ndarray:
    """The background pixels that would join a layout's pieces to its largest piece where they nearly meet.

    Parameters
    ----------
    street : (S, S) float array in [0, 1] (1 street), not changed
    reach_px : the widest gap bridged, as the cost of the cheapest path (1 per background pixel, about 0 along
        street): a piece further from the largest than this stays apart, as real streets that meet beyond the
        tile do
    real_piece_share : the share of the paired real tile's street pixels in its largest piece; nothing is bridged
        while the layout's largest piece holds at least that share
    min_piece_px : pieces smaller than this are left to the other terms (a mark is no street to join)

    Returns
    -------
    (S, S) bool array: the cheapest paths (:class:`skimage.graph.MCP_Geometric` through 1 - street) from each
    piece within ``reach_px`` to the largest piece, widened by a pixel to a street's width, less what is
    street already. Empty for one piece or none.

    Examples
    --------
    >>> street = np.zeros((32, 32)); street[15:18, 2:14] = 1.0; street[15:18, 18:30] = 1.0  # a gap of 4 px
    >>> gap = bridge_mask(street, 8)
    >>> int(gap[:, 14:18].sum()), int(bridge_mask(street, 3).sum())  # a street's width across the gap; too far
    (12, 0)
    """
    from scipy import ndimage
    from skimage.graph import MCP_Geometric

    joined = street > 0.5
    labels, sizes = street_pieces(joined)
    bridge = np.zeros(joined.shape, bool)
    if sizes.size < 2 or sizes.max() / sizes.sum() >= real_piece_share:  # the pieces at hand, not labelled again
        return bridge
    largest = int(np.argmax(sizes)) + 1
    # the cost of a path is how much it is not street: grey pixels G nearly drew are cheap to bridge through
    mcp = MCP_Geometric(np.clip(1.0 - street, 0.0, 1.0) + 1e-3)
    cumulative, _ = mcp.find_costs(np.argwhere(labels == largest))
    for piece in np.flatnonzero(sizes >= min_piece_px) + 1:
        if piece == largest:
            continue
        nearest = np.unravel_index(np.argmin(np.where(labels == piece, cumulative, np.inf)), joined.shape)
        if cumulative[nearest] <= reach_px:
            for y, x in mcp.traceback(nearest):
                bridge[y, x] = True
    return ndimage.binary_dilation(bridge) & ~joined


def bridge_loss(fake: torch.Tensor, real: torch.Tensor, reach_px: float) -> torch.Tensor:
    """Mean over tiles of the street missing on the bridges that would join G's pieces to its largest piece
    (:func:`bridge_mask`), as a share of the tile's pixels, where G's largest piece holds less of its street than
    the real tile's does.

    Parameters
    ----------
    fake, real : (B, 1, S, S) layouts in [-1, 1]
    reach_px : see :func:`bridge_mask`

    Returns
    -------
    scalar float tensor, >= 0; the gradient reaches only the bridge pixels, pulling them to street. Which pixels
    is chosen without a gradient (the thresholded pieces and the cheapest paths between them); the amount of
    street is left to the street-share term, so G is paid to draw what it draws as one network.

    Examples
    --------
    >>> line = -torch.ones(1, 1, 32, 32); line[..., 15:18, 2:30] = 1.0
    >>> broken = line.clone(); broken[..., 14:18] = -1.0
    >>> float(bridge_loss(line, line, 8)), round(float(bridge_loss(broken, line, 8)) * 32 * 32)  # 14 px of bridge
    (0.0, 14)
    """
    street = (fake.float() + 1) / 2
    soft = street.detach().cpu().numpy()[:, 0]
    truth = real.detach().cpu().numpy()[:, 0] > 0
    masks = [bridge_mask(tile, reach_px, real_piece_share=largest_piece_share(paired)) for tile, paired in zip(soft, truth)]
    mask = torch.from_numpy(np.stack(masks)[:, None]).to(street.device, street.dtype)
    return torch.mean(mask * (1 - street), dim=(1, 2, 3)).mean()


def water_loss(fake: torch.Tensor, real: torch.Tensor, water: torch.Tensor) -> torch.Tensor:
    """Mean over tiles of G's street on water where the paired real tile has none, as a share of the tile's pixels.

    Parameters
    ----------
    fake, real : (B, 1, S, S) layouts in [-1, 1]
    water : (B, 1, S, S) bool, the water G is shown (:func:`streetlib.encoding.landuse_mask`)

    Returns
    -------
    scalar float tensor, >= 0, pulling G's street on those pixels to background; a real bridge, or a street the
    raster puts on the shore, costs nothing.

    Examples
    --------
    >>> real = -torch.ones(1, 1, 4, 4); real[..., 0, :] = 1.0  # a bridge along the top row
    >>> water = torch.zeros(1, 1, 4, 4, dtype=torch.bool); water[..., :2, :] = True
    >>> float(water_loss(real, real, water)), float(water_loss(torch.ones(1, 1, 4, 4), real, water))
    (0.0, 0.25)
    """
    street = (fake.float() + 1) / 2
    charged = (water & (real <= 0)).to(street.dtype)
    return torch.mean(charged * street, dim=(1, 2, 3)).mean()


def diversity_ratio(first: torch.Tensor, second: torch.Tensor, z_first: torch.Tensor, z_second: torch.Tensor) -> torch.Tensor:
    """mean |G(F, z1) - G(F, z2)| / mean |z1 - z2| (Yang et al. 2019, Mao et al. 2019): how far G's output
    moves per unit of latent change. Layouts in [-1, 1], codes of any shape; scalar float tensor, >= 0."""
    return torch.mean(torch.abs(first.float() - second.float())) / torch.mean(torch.abs(z_first.float() - z_second.float())).clamp_min(1e-8)


def street_disagreement(first: torch.Tensor, second: torch.Tensor) -> torch.Tensor:
    """Per tile, the share of two layouts' street mass they do not share: sum |s1 - s2| / (sum s1 + sum s2)
    with s = (y + 1) / 2, which is 1 - the soft Dice of the two samples.

    Parameters
    ----------
    first, second : (B, 1, S, S) layouts of the same tiles in [-1, 1]

    Returns
    -------
    (B,) float tensor in [0, 1]: 0 for the same layout, 1 for layouts with no street pixel in common.
    Unlike :func:`diversity_ratio` it does not grow with the amount of street as such: twice the
    streets placed with the same overlap score the same, and samples that already share nothing
    gain nothing from more. A street only one sample draws still raises it where the samples
    overlap, by less the more street they hold, so it needs a term on the amount beside it.

    Examples
    --------
    >>> left, right = -torch.ones(1, 1, 4, 4), -torch.ones(1, 1, 4, 4)
    >>> left[..., :2], right[..., 1:3] = 1.0, 1.0
    >>> [round(float(street_disagreement(left, left)), 2), round(float(street_disagreement(left, right)), 2)]
    [0.0, 0.5]
    """
    s1, s2 = (first.float() + 1) / 2, (second.float() + 1) / 2
    return torch.abs(s1 - s2).sum((1, 2, 3)) / (s1 + s2).sum((1, 2, 3)).clamp_min(1e-8)


# --------------------------------------------------------------------------- topology (optional, not the paper's)


def _max3(x: torch.Tensor) -> torch.Tensor:
    """3 x 3 max filter of (B, C, H, W), edge-padded: two 1-D passes of shifted maxima (on the CPU
    about 30x faster than ``max_pool2d(x, 3, 1, 1)``, same values)."""
    rows = torch.maximum(x, torch.maximum(F.pad(x, (0, 0, 1, 0), mode="replicate")[..., :-1, :],
                                          F.pad(x, (0, 0, 0, 1), mode="replicate")[..., 1:, :]))
    return torch.maximum(rows, torch.maximum(F.pad(rows, (1, 0, 0, 0), mode="replicate")[..., :-1],
                                             F.pad(rows, (0, 1, 0, 0), mode="replicate")[..., 1:]))


def soft_skeleton(x: torch.Tensor, iterations: int = 3) -> torch.Tensor:
    """Differentiable skeleton of soft masks (Shit et al. 2021, clDice): x (B, 1, H, W) in [0, 1].

    Iterated soft erosion (min filter) keeps, at each scale, what an opening removes; for 3 px
    strokes three iterations reach the centre line.
    """
    def erode(y):
        return -_max3(-y)

    def opened(y):
        return _max3(erode(y))

    skeleton = F.relu(x - opened(x))
    for _ in range(iterations):
        x = erode(x)
        delta = F.relu(x - opened(x))
        skeleton = skeleton + F.relu(delta - skeleton * delta)
    return skeleton


def cldice_loss(pred: torch.Tensor, true: torch.Tensor, *, iterations: int = 3, eps: float = 1.0) -> torch.Tensor:
    """1 - clDice of street masks in [0, 1], (B, 1, H, W): how much of each skeleton lies on the other mask.

    Topology precision: the predicted skeleton's share on the true streets; sensitivity: the true
    skeleton's share on the predicted streets; their harmonic mean is clDice. A broken street
    loses sensitivity wherever the gap is, which a pixel loss barely sees.
    """
    skel_pred, skel_true = soft_skeleton(pred, iterations), soft_skeleton(true, iterations)
    precision = ((skel_pred * true).sum() + eps) / (skel_pred.sum() + eps)
    sensitivity = ((skel_true * pred).sum() + eps) / (skel_true.sum() + eps)
    return 1.0 - 2.0 * precision * sensitivity / (precision + sensitivity)
