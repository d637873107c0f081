"""Conditional PatchGAN discriminator D(y, F_s): one score per ``patch_px`` square of the tile.

Paper ("Discriminator", "Implementation Details"): PatchGAN, binary
classification of each 64 x 64 patch, dropout 0.5, conditioned on F_s.

Ours: the tile is cut into ``patch_px`` squares, one every ``patch_stride_px``,
and each is scored on its own, so a score sees exactly one patch (the
receptive field is the patch, by construction, instead of the roughly-patch-
sized field of a strided fully-convolutional PatchGAN). With the stride equal
to the patch (the default) the patches tile the tile; a smaller stride adds
patches across their seams, so a street that stops where two patches meet is
seen stopping. Inside a patch, three stride-2 blocks
bring the street image to 1/8 resolution, where the F_s patch of the same
ground is concatenated (conditioning at F_s's own resolution: no upsampling of
F_s, and the cost of the condition is 1/64 of an image-resolution concat);
``head_blocks`` 3x3 blocks then mix the two, each followed by the paper's
dropout, and a 1-channel conv averaged over the patch gives its score
(``scores="position"`` keeps the (P/8)^2 scores of each patch instead). No
sigmoid: the least-squares losses take raw scores. LeakyReLU(0.2) and no
normalisation on the first layer follow DCGAN.

Scales (``DiscriminatorOptions.scales`` > 1, ours; pix2pixHD's multi-scale
discriminator): ``coarse`` holds discriminators of the same design for the
tile and F_s average-pooled 2x, 4x, ...; their patch is ``patch_px`` or the
whole pooled tile, whichever is smaller. A 64 px patch of a 128 px tile cannot
tell a few smooth curves on dense housing from real streets there; the
coarsest scale sees the whole tile's density beside its conditions.
``forward(..., everything=True)`` returns every scale's scores with the
activations that feature matching compares; the plain ``forward`` is the
finest scale alone, the paper's D.

Why dropout only in the head: with dropout 0.5 after every block as well as
the generator's own dropout, the generator got no usable gradient at our
widths (it stayed at flat blobs on the sample data and could not learn even a
regular grid on a toy set); the paper gives the rate, not the placement.
"""

from __future__ import annotations

import dataclasses

import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.utils.parametrizations import spectral_norm

from streetlib.errors import StreetlibError
from streetlib.nn.autoencoder import SCALE, check_tile_size
from streetlib.nn.blocks import ConvNormAct, DownBlock, widths
from streetlib.profile import DiscriminatorOptions

N_DOWN = 3
LEAK = 0.2


class Discriminator(nn.Module):
    """D(y, F_s): y (B, 1, S, S) in [-1, 1], F_s (B, C_f, S/8, S/8) -> scores (B, 1, n, n), float, with
    n = (S - P) / stride + 1 patches a side, S/P at the default stride (``scores="position"``:
    (B, 1, S/8, S/8)). ``norm`` picks BatchNorm, InstanceNorm, none, or spectral
    normalisation of every convolution (Miyato et al. 2018: bounds D's Lipschitz constant, so D
    cannot outrun G on a small training set)."""

    def __init__(self, feature_channels: int, options: DiscriminatorOptions, tile_size_px: int, *, check: bool = True):
        super().__init__()
        if check:  # a coarse scale's pooled tile is checked with the whole (check_discriminator)
            check_discriminator(options, tile_size_px)
        self.patch_px = options.patch_px
        self.stride_px = options.stride_px
        self.scores = options.scores
        w = widths(options.width, options.max_width, N_DOWN - 1)
        block_norm = "none" if options.norm == "spectral" else options.norm
        layers: list[nn.Module] = []
        in_channels = 1
        for i in range(N_DOWN):
            norm = block_norm if i > 0 else "none"
            layers.append(DownBlock(in_channels, w[i], norm=norm, negative_slope=LEAK))
            in_channels = w[i]
        self.down = nn.Sequential(*layers)
        head: list[nn.Module] = []
        in_channels = w[-1] + feature_channels
        for _ in range(options.head_blocks):
            head += [ConvNormAct(in_channels, w[-1], 3, norm=block_norm, negative_slope=LEAK), nn.Dropout(options.dropout)]
            in_channels = w[-1]
        head.append(nn.Conv2d(in_channels, 1, 3, padding=1, padding_mode=options.head_padding))
        self.head = nn.Sequential(*head)
        if options.norm == "spectral":
            for module in self.modules():
                if isinstance(module, nn.Conv2d):
                    spectral_norm(module)
        coarse = [dataclasses.replace(options, scales=1, patch_px=min(options.patch_px, tile_size_px // 2**k),
                                      patch_stride_px=0) for k in range(1, options.scales)]
        self.coarse = nn.ModuleList(Discriminator(feature_channels, o, tile_size_px // 2**k, check=False)
                                    for k, o in enumerate(coarse, 1)) if coarse else None

    def forward(self, y: torch.Tensor, features: torch.Tensor, everything: bool = False):
        """The finest scale's scores; with ``everything``, a list with one (scores, activations) per scale,
        finest first, ``activations`` the output of every block (for feature matching)."""
        if not everything:
            return self._judge(y, features, None)
        out = [(self._judge(y, features, kept := []), kept)]
        for k, scale in enumerate(self.coarse or [], 1):
            out.append((scale._judge(F.avg_pool2d(y, 2**k), F.avg_pool2d(features, 2**k), kept := []), kept))
        return out

    def _judge(self, y: torch.Tensor, features: torch.Tensor, kept: list[torch.Tensor] | None) -> torch.Tensor:
        b, _, s, _ = y.shape
        p, stride = self.patch_px, self.stride_px
        n = (s - p) // stride + 1
        h = to_patches(y, p, stride)
        for block in self.down:
            h = block(h)
            if kept is not None:
                kept.append(h)
        h = torch.cat([h, to_patches(features, p // SCALE, stride // SCALE)], dim=1)
        for layer in self.head:
            h = layer(h)
            if kept is not None and isinstance(layer, ConvNormAct):
                kept.append(h)
        # h: (B * n * n, 1, P/8, P/8)
        if self.scores == "patch":
            return h.mean(dim=(2, 3)).reshape(b, n, n, 1).permute(0, 3, 1, 2)
        return from_patches(h, b, n)


def to_patches(x: torch.Tensor, p: int, stride: int | None = None) -> torch.Tensor:
    """(B, C, H, W) -> (B * n_h * n_w, C, p, p): the p x p squares every ``stride`` px (default p),
    row-major per image, n_h = (H - p) / stride + 1."""
    c = x.shape[1]
    x = x.unfold(2, p, stride or p).unfold(3, p, stride or p)  # (B, C, n_h, n_w, p, p)
    return x.permute(0, 2, 3, 1, 4, 5).reshape(-1, c, p, p)


def from_patches(x: torch.Tensor, b: int, n: int) -> torch.Tensor:
    """Inverse of :func:`to_patches`: (B * n * n, C, p, p) -> (B, C, n * p, n * p)."""
    _, c, p, _ = x.shape
    return x.reshape(b, n, n, c, p, p).permute(0, 3, 1, 4, 2, 5).reshape(b, c, n * p, n * p)


def check_discriminator(options: DiscriminatorOptions, tile_size_px: int) -> None:
    """Raise one clear line when ``patch_px`` does not fit the tile."""
    check_tile_size(tile_size_px)
    p = options.patch_px
    if p % SCALE or p < 2 * SCALE or tile_size_px % p:
        raise StreetlibError(
            f"discriminator: patch_px must be a multiple of {SCALE}, at least {2 * SCALE}, and divide "
            f"tile_size_px ({tile_size_px}), got {p}"
        )
    stride = options.stride_px
    if stride < SCALE or stride % SCALE or stride > p or (tile_size_px - p) % stride:
        raise StreetlibError(
            f"discriminator: patch_stride_px must be a multiple of {SCALE}, at most patch_px ({p}), and step "
            f"evenly from the first patch to the last of a {tile_size_px} px tile, got {stride}"
        )
    if stride != p and options.scores == "position":
        raise StreetlibError("discriminator: scores 'position' needs non-overlapping patches (patch_stride_px 0)")
    coarsest = tile_size_px // 2 ** (options.scales - 1) if options.scales >= 1 else 0
    if options.scales < 1 or coarsest < 2 * SCALE or coarsest % SCALE:
        raise StreetlibError(
            f"discriminator: scales must be >= 1 and leave the coarsest pooled tile ({tile_size_px} px / "
            f"2**(scales - 1)) a multiple of {SCALE} and at least {2 * SCALE} px, got {options.scales}"
        )
    if not 0.0 <= options.dropout < 1.0 or options.head_blocks < 0 or min(options.width, options.max_width) < 1:
        raise StreetlibError(f"discriminator: dropout must be in [0, 1), head_blocks >= 0, widths >= 1, got {options}")


def define_discriminator(feature_channels: int, options: DiscriminatorOptions, tile_size_px: int) -> Discriminator:
    """The discriminator of a profile, weights initialised as DCGAN/pix2pix (N(0, 0.02))."""
    from streetlib.nn.autoencoder import init_weights

    return init_weights(Discriminator(feature_channels, options, tile_size_px))
