"""Named building blocks of the three networks.

The paper builds everything from convolution-BatchNorm-ReLU blocks and
residual blocks with a dropout layer (its Fig. 2c). Blocks here:

- :class:`ConvNormAct`: conv -> BatchNorm -> ReLU (or LeakyReLU)
- :class:`DownBlock`: a stride-2 ConvNormAct (halves H and W)
- :class:`UpBlock`: nearest x2 upsampling -> ConvNormAct -> dropout
- :class:`ResBlock`: x + (ConvNormAct -> dropout -> conv -> BN)(x)
- :class:`LatentCode`: a noise map at the trunk's resolution, added through a 1x1 conv
- :class:`ControlledDropout`: the dropout layer of the last two, whose rate
  and on/off state synthesis can change after training.
- :class:`ConditionMaps`, :class:`SPADE`, :class:`SPADEResBlock`,
  :class:`SPADEUpBlock`: spatially-adaptive normalisation (Park et al. 2019),
  which re-injects F_s after every normalisation so that conditions that are
  the same all over a tile survive it (see :class:`SPADE`).

Upsampling is nearest-neighbour + 3x3 conv rather than a transposed conv
because transposed convs leave a checkerboard pattern that is very visible on
3-px street lines.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
import torch.nn.functional as F
from torch import nn


class ControlledDropout(nn.Module):
    """Dropout whose rate can be changed, forced on in eval mode, and seeded.

    In training (``module.training``) it is ordinary inverted dropout with rate
    ``p`` drawn from torch's global RNG. :func:`streetlib.synthesize.synthesize`
    switches it to ``forced`` with its own ``generator`` while the rest of the
    network (BatchNorm) stays in eval mode: the paper keeps dropout active at
    inference to control variety.

    Parameters
    ----------
    p : drop probability in [0, 1); 0 makes the layer the identity
    """

    def __init__(self, p: float = 0.0):
        super().__init__()
        if not 0.0 <= p < 1.0:
            raise ValueError(f"dropout rate must be in [0, 1), got {p}")
        self.p = p
        self.forced = False
        self.generator: torch.Generator | None = None
        #: optional ``masks(layer, x) -> bool keep mask of x's shape``, used instead of random
        #: draws (e.g. masks by region position, :mod:`streetlib.regions`)
        self.masks: Callable[[ControlledDropout, torch.Tensor], torch.Tensor] | None = None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        active = (self.training or self.forced) and self.p > 0
        if not active:
            return x
        if self.masks is not None:
            keep = self.masks(self, x)
        elif self.generator is None:
            return F.dropout(x, self.p, training=True)
        else:
            keep = torch.rand(x.shape, generator=self.generator, device=x.device) >= self.p
        return x * keep.to(x.dtype) / (1.0 - self.p)

    def extra_repr(self) -> str:
        return f"p={self.p}"


class LatentCode(nn.Module):
    """A latent noise map z, (B, ``channels``, h, w) at the trunk's resolution, added to the trunk's features
    through a 1x1 conv: ``x + project(z)``.

    One cell of z stands for 8 * 2**down_blocks px of the tile (160 m for the world profile), so z
    reaches what the residual blocks compose, not only the texture the upsampling blocks add
    (per-pixel noise at full resolution changes fine detail only, StyleGAN's finding). z is drawn
    from N(0, 1): from torch's global RNG in training, from ``generator`` when
    :meth:`~streetlib.nn.generator.Generator.sampling` sets one, or by ``codes(shape)`` when set
    (codes by region position, :mod:`streetlib.regions`).
    """

    def __init__(self, channels: int, features: int):
        super().__init__()
        self.channels = channels
        self.project = nn.Conv2d(channels, features, 1)
        self.generator: torch.Generator | None = None
        self.codes: Callable[[tuple[int, ...]], torch.Tensor] | None = None

    def draw(self, x: torch.Tensor) -> torch.Tensor:
        """A code for the trunk features ``x`` (B, C, h, w): (B, channels, h, w), x's dtype and device."""
        shape = (x.shape[0], self.channels, *x.shape[-2:])
        if self.codes is not None:
            return self.codes(shape).to(device=x.device, dtype=x.dtype)
        return torch.randn(shape, generator=self.generator, device=x.device).to(x.dtype)

    def forward(self, x: torch.Tensor, z: torch.Tensor | None = None) -> torch.Tensor:
        return x + self.project(self.draw(x) if z is None else z.to(x.dtype))


class ConvNormAct(nn.Sequential):
    """conv (k x k, 'same' padding at stride 1) -> BatchNorm -> ReLU.

    ``negative_slope > 0`` gives LeakyReLU (the discriminator); ``norm``
    picks ``"batch"`` (the paper's blocks), ``"instance"`` or ``"none"``
    (e.g. a discriminator's first layer, per DCGAN).
    """

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        kernel_size: int = 3,
        stride: int = 1,
        *,
        norm: str = "batch",
        negative_slope: float = 0.0,
        padding_mode: str = "reflect",
    ):
        padding = (kernel_size - 1) // 2 if stride == 1 else (kernel_size - stride + 1) // 2
        layers: list[nn.Module] = [
            nn.Conv2d(
                in_channels, out_channels, kernel_size, stride, padding, bias=norm == "none",
                padding_mode=padding_mode,
            )
        ]
        layers += norm_layer(norm, out_channels)
        layers.append(nn.LeakyReLU(negative_slope, inplace=True) if negative_slope else nn.ReLU(inplace=True))
        super().__init__(*layers)


class DownBlock(ConvNormAct):
    """Halves H and W: 4x4 conv, stride 2 -> BatchNorm -> ReLU. (B, C_in, H, W) -> (B, C_out, H/2, W/2)."""

    def __init__(self, in_channels: int, out_channels: int, **kwargs):
        super().__init__(in_channels, out_channels, kernel_size=4, stride=2, **kwargs)


class UpBlock(nn.Module):
    """Doubles H and W: nearest x2 -> 3x3 ConvNormAct -> dropout. (B, C_in, H, W) -> (B, C_out, 2H, 2W)."""

    def __init__(self, in_channels: int, out_channels: int, dropout: float = 0.0, *, norm: str = "batch"):
        super().__init__()
        self.conv = ConvNormAct(in_channels, out_channels, 3, norm=norm)
        self.dropout = ControlledDropout(dropout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.dropout(self.conv(F.interpolate(x, scale_factor=2.0, mode="nearest")))


class ResBlock(nn.Module):
    """Residual block with a dropout layer: x + conv-BN(dropout(conv-BN-ReLU(x))). Shape-preserving.

    Dropout sits inside the residual branch (as in pix2pix's ResNet
    generator), so even a high rate perturbs only the residual, not the
    identity path: that is what keeps structure at the paper's rate 0.95.
    """

    def __init__(self, channels: int, dropout: float = 0.0, *, norm: str = "batch"):
        super().__init__()
        self.conv1 = ConvNormAct(channels, channels, 3, norm=norm)
        self.dropout = ControlledDropout(dropout)
        self.conv2 = nn.Sequential(
            nn.Conv2d(channels, channels, 3, padding=1, bias=norm == "none", padding_mode="reflect"),
            *norm_layer(norm, channels),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.conv2(self.dropout(self.conv1(x)))


def norm_layer(norm: str, channels: int) -> list[nn.Module]:
    """``[BatchNorm2d]``, ``[InstanceNorm2d]`` (affine, no running statistics) or ``[]``."""
    if norm == "batch":
        return [nn.BatchNorm2d(channels)]
    if norm == "instance":
        return [nn.InstanceNorm2d(channels, affine=True)]
    if norm == "none":
        return []
    raise ValueError(f"norm must be batch, instance or none, got {norm!r}")


def widths(base: int, maximum: int, n: int) -> list[int]:
    """Channel counts ``base * 2**i`` capped at ``maximum``, for i = 0..n."""
    return [min(base * 2**i, maximum) for i in range(n + 1)]


# --------------------------------------------------------------------------- spatially-adaptive normalisation


def resize_to(maps: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """``maps`` (B, C, h, w) at the spatial size of ``like``: bilinear up, mean-pooled down, or as is.

    Downsampling needs an integer factor (G's layers are F_s's size times a power of two).
    """
    h, w = maps.shape[-2:]
    height, width = like.shape[-2:]
    if (height, width) == (h, w):
        return maps
    if height < h:
        return F.avg_pool2d(maps, kernel_size=(h // height, w // width))
    return F.interpolate(maps, size=(height, width), mode="bilinear", align_corners=False)


class ConditionMaps(nn.Sequential):
    """F_s (B, C_f, S/8, S/8) -> hidden condition maps (B, hidden, S/8, S/8), >= 0.

    Computed once per forward at F_s's resolution and shared by every :class:`SPADE`
    layer (each adds only a 1x1 conv): the maps cost a small fraction of G, while
    SPADE's own design (two 3x3 convs per layer at the layer's resolution) would cost
    several times G at full resolution.
    """

    def __init__(self, feature_channels: int, hidden: int):
        super().__init__(
            nn.Conv2d(feature_channels, hidden, 3, padding=1, padding_mode="reflect"),
            nn.ReLU(inplace=True),
            nn.Conv2d(hidden, hidden, 3, padding=1, padding_mode="reflect"),
            nn.ReLU(inplace=True),
        )

    #: how far one output element reaches into F_s, in F_s elements (two 3x3 convs)
    radius = 2


class SPADE(nn.Module):
    """Spatially-adaptive normalisation: ``norm(x) * (1 + gamma(h)) + beta(h)``, per pixel.

    ``norm`` has no affine parameters of its own (instance or batch statistics, or
    none); gamma and beta come from the condition maps ``h`` (:class:`ConditionMaps`)
    by a 1x1 conv, resized to x. Instance norm alone subtracts each channel's mean
    over the tile, so a condition that is the same all over a tile (water, or
    sparse residential land everywhere) is zero after the first layer and cannot
    change what G draws; here it comes back as beta(h) after every normalisation.
    :func:`~streetlib.nn.generator.define_generator` starts gamma and beta at zero, so
    that at initialisation SPADE is the plain normalisation.
    """

    def __init__(self, channels: int, hidden: int, *, norm: str = "instance"):
        super().__init__()
        if norm == "batch":
            self.norm: nn.Module = nn.BatchNorm2d(channels, affine=False)
        elif norm == "instance":
            self.norm = nn.InstanceNorm2d(channels, affine=False)
        elif norm == "none":
            self.norm = nn.Identity()
        else:
            raise ValueError(f"norm must be batch, instance or none, got {norm!r}")
        self.modulation = nn.Conv2d(hidden, 2 * channels, 1)

    def forward(self, x: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
        gamma, beta = resize_to(self.modulation(h), x).chunk(2, dim=1)
        return self.norm(x) * (1.0 + gamma) + beta


class SPADEResBlock(nn.Module):
    """:class:`ResBlock` with :class:`SPADE` normalisation: x + SPADE(conv(dropout(ReLU(SPADE(conv(x), h)))), h)."""

    def __init__(self, channels: int, hidden: int, dropout: float = 0.0, *, norm: str = "instance"):
        super().__init__()
        self.conv1 = nn.Conv2d(channels, channels, 3, padding=1, bias=False, padding_mode="reflect")
        self.norm1 = SPADE(channels, hidden, norm=norm)
        self.dropout = ControlledDropout(dropout)
        self.conv2 = nn.Conv2d(channels, channels, 3, padding=1, bias=False, padding_mode="reflect")
        self.norm2 = SPADE(channels, hidden, norm=norm)

    def forward(self, x: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
        y = self.dropout(F.relu(self.norm1(self.conv1(x), h)))
        return x + self.norm2(self.conv2(y), h)


class SPADEUpBlock(nn.Module):
    """:class:`UpBlock` with :class:`SPADE`: nearest x2 -> 3x3 conv -> SPADE -> ReLU -> dropout."""

    def __init__(self, in_channels: int, out_channels: int, hidden: int, dropout: float = 0.0, *, norm: str = "instance"):
        super().__init__()
        self.conv = nn.Conv2d(in_channels, out_channels, 3, padding=1, bias=False, padding_mode="reflect")
        self.norm = SPADE(out_channels, hidden, norm=norm)
        self.dropout = ControlledDropout(dropout)

    def forward(self, x: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
        x = self.conv(F.interpolate(x, scale_factor=2.0, mode="nearest"))
        return self.dropout(F.relu(self.norm(x, h)))
