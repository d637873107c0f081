"""Autoencoder A: condition bands (C_in x S x S) -> F_s (feature_channels x S/8 x S/8) -> reconstruction.

Paper ("Autoencoder"): encoder = input layer, downsampling blocks, residual
blocks, output layer producing F_s (64 x 64 for a 512 tile); the decoder is
symmetric (input layer, residual blocks, upsampling blocks, output layer).
Ours: three :class:`~streetlib.nn.blocks.DownBlock` s (the 1/8 scale), a tanh
on F_s so the generator's input is bounded, and a linear output layer
(encoded conditions are not all in one range).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.utils import parametrize

from streetlib.errors import StreetlibError
from streetlib.nn.blocks import ConvNormAct, DownBlock, ResBlock, UpBlock, widths
from streetlib.profile import AutoencoderOptions

#: F_s is the tile downsampled this many times
SCALE = 8
N_DOWN = 3


class Encoder(nn.Module):
    """(B, C_in, S, S) float -> F_s (B, feature_channels, S/8, S/8) in [-1, 1].

    With ``append_bands`` (set from a profile's ``generator.condition_bands``; no weights of its
    own) the input bands averaged over each 8 x 8 px cell follow F_s's channels, so that G and D
    read what A does not keep: (B, feature_channels + C_in, S/8, S/8). With ``street_share_input``
    (``generator.street_share_input``) two more channels follow: the street share asked for
    (:func:`street_share_channels`).
    """

    def __init__(self, in_channels: int, options: AutoencoderOptions):
        super().__init__()
        w = widths(options.width, options.max_width, N_DOWN)
        self.input = ConvNormAct(in_channels, w[0], 7)
        self.down = nn.Sequential(*(DownBlock(w[i], w[i + 1]) for i in range(N_DOWN)))
        self.res = nn.Sequential(*(ResBlock(w[-1]) for _ in range(options.res_blocks)))
        self.output = nn.Sequential(
            nn.Conv2d(w[-1], options.feature_channels, 3, padding=1, padding_mode=options.output_padding), nn.Tanh())
        self.append_bands = False
        self.street_share_input = False

    @property
    def output_padding(self) -> str:
        """Padding of the last conv (``AutoencoderOptions.output_padding``); settable, it has no weights."""
        return self.output[0].padding_mode

    @output_padding.setter
    def output_padding(self, mode: str) -> None:
        self.output[0].padding_mode = mode

    def forward(self, x: torch.Tensor, street_share: float | torch.Tensor | None = None) -> torch.Tensor:
        """``street_share``: (B,) share of each tile's pixels that should be street, NaN where none
        is asked for, or one share for all; ``None``: none for any tile. Only an encoder with
        ``street_share_input`` takes one (:func:`street_share_channels`)."""
        f = self.output(self.res(self.down(self.input(x))))
        f = torch.cat([f, F.avg_pool2d(x, SCALE)], dim=1) if self.append_bands else f
        if self.street_share_input:
            return torch.cat([f, street_share_channels(street_share, f)], dim=1)
        if street_share is not None:
            raise StreetlibError("this model was not trained with a street share input "
                                 "(generator.street_share_input); leave street_share out")
        return f

    def radius_px(self) -> int:
        """How far, in input pixels, one element of F_s sees (its receptive field's half-width).

        The convs run in registration order; a k x k conv reaches ``k // 2``
        elements at the resolution it reads, and a stride-s conv makes the
        next one read elements s times larger.
        """
        radius, factor = 0, 1
        for conv in (m for m in self.modules() if isinstance(m, nn.Conv2d)):
            radius += conv.kernel_size[0] // 2 * factor
            factor *= conv.stride[0]
        return radius


#: street shares are divided by this before G reads them, so that real tiles' (0.03-0.4) span about 0.1-1.5
STREET_SHARE_SCALE = 0.25


def street_share_channels(street_share: torch.Tensor | None, like: torch.Tensor) -> torch.Tensor:
    """Two channels over ``like``'s cells: the street share asked for (over
    :data:`STREET_SHARE_SCALE`) and whether one is asked for (1) or left to G (0, the value then 0).

    Parameters
    ----------
    street_share : (B,) float, the share of a tile's pixels that should be street (0..1), NaN
        where none is asked for, or one share (a float) for every tile; or a map of shares per cell,
        (B or 1, 1, h, w), every cell asked (a region's share spread as its conditions spread street,
        :func:`streetlib.regions.allocate_street_share`); ``None``: none for any tile
    like : (B, C, h, w) tensor whose batch size, cells, dtype and device the channels take

    Returns
    -------
    (B, 2, h, w) tensor

    Examples
    --------
    >>> import torch
    >>> c = street_share_channels(torch.tensor([0.1, float("nan")]), torch.zeros(2, 16, 4, 4))
    >>> tuple(c.shape), [round(v, 6) for v in c[0, :, 0, 0].tolist()], c[1, :, 0, 0].tolist()
    ((2, 2, 4, 4), [0.4, 1.0], [0.0, 0.0])
    """
    b, _, h, w = like.shape
    if isinstance(street_share, torch.Tensor) and street_share.dim() == 4:
        if street_share.shape[1:] != (1, h, w) or street_share.shape[0] not in (1, b):
            raise StreetlibError(f"a street share map must be (B or 1, 1, {h}, {w}), got {tuple(street_share.shape)}")
        if bool(((street_share < 0) | (street_share > 1) | torch.isnan(street_share)).any()):
            raise StreetlibError("a street share map must hold shares of the pixels, 0..1, in every cell")
        value = (street_share / STREET_SHARE_SCALE).expand(b, 1, h, w)
        return torch.cat([value, torch.ones_like(value)], dim=1).to(device=like.device, dtype=like.dtype)
    if street_share is None:
        street_share = torch.full((b,), float("nan"))
    share = torch.as_tensor(street_share, dtype=torch.float32, device=like.device).reshape(-1)
    if share.numel() == 1 and b > 1:
        share = share.expand(b)
    if share.numel() != b:
        raise StreetlibError(f"street_share holds {share.numel()} values for {b} tiles; give one per tile, or one")
    asked = ~torch.isnan(share)
    if bool(((share[asked] < 0) | (share[asked] > 1)).any()):
        raise StreetlibError(f"street_share must be a share of the tile's pixels, 0..1; got {share[asked].tolist()}")
    value = torch.where(asked, share / STREET_SHARE_SCALE, torch.zeros_like(share))
    return torch.stack([value, asked.float()], dim=1)[:, :, None, None].expand(b, 2, h, w).to(like.dtype)


class Decoder(nn.Module):
    """F_s (B, feature_channels, S/8, S/8) -> reconstruction (B, C_in, S, S), unbounded."""

    def __init__(self, out_channels: int, options: AutoencoderOptions):
        super().__init__()
        w = widths(options.width, options.max_width, N_DOWN)[::-1]
        self.input = ConvNormAct(options.feature_channels, w[0], 3)
        self.res = nn.Sequential(*(ResBlock(w[0]) for _ in range(options.res_blocks)))
        self.up = nn.Sequential(*(UpBlock(w[i], w[i + 1]) for i in range(N_DOWN)))
        self.output = nn.Conv2d(w[-1], out_channels, 7, padding=3, padding_mode="reflect")

    def forward(self, f: torch.Tensor) -> torch.Tensor:
        return self.output(self.up(self.res(self.input(f))))


class Autoencoder(nn.Module):
    """A = decoder(encoder(x)); ``forward`` returns (reconstruction, F_s)."""

    def __init__(self, in_channels: int, options: AutoencoderOptions, tile_size_px: int):
        super().__init__()
        check_tile_size(tile_size_px)
        if min(options.width, options.max_width, options.feature_channels) < 1 or options.res_blocks < 0:
            raise StreetlibError(
                f"autoencoder: width, max_width and feature_channels must be >= 1 and res_blocks >= 0, got {options}"
            )
        self.in_channels = in_channels
        self.tile_size_px = tile_size_px
        self.encoder = Encoder(in_channels, options)
        self.decoder = Decoder(in_channels, options)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        f = self.encoder(x)
        return self.decoder(f), f


def check_tile_size(tile_size_px: int) -> None:
    """F_s needs the tile to be a multiple of 8 and at least 32 px (F_s >= 4 x 4)."""
    if tile_size_px % SCALE or tile_size_px < 4 * SCALE:
        raise StreetlibError(
            f"tile_size_px must be a multiple of {SCALE} and at least {4 * SCALE} (F_s is 1/{SCALE} of the tile), "
            f"got {tile_size_px}"
        )


def define_autoencoder(in_channels: int, options: AutoencoderOptions, tile_size_px: int) -> Autoencoder:
    """The autoencoder of a profile; weights initialised N(0, 0.02) as in DCGAN/pix2pix."""
    return init_weights(Autoencoder(in_channels, options, tile_size_px))


def init_weights(module: nn.Module, gain: float = 0.02) -> nn.Module:
    """Conv weights ~ N(0, gain), BatchNorm weights ~ N(1, gain), biases 0 (DCGAN's init)."""
    for m in module.modules():
        if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
            # a spectrally normalised conv computes .weight; initialise the tensor it is computed from
            parametrized = parametrize.is_parametrized(m, "weight")
            nn.init.normal_(m.parametrizations.weight.original if parametrized else m.weight, 0.0, gain)
            if m.bias is not None:
                nn.init.zeros_(m.bias)
        elif isinstance(m, nn.BatchNorm2d) and m.affine:
            nn.init.normal_(m.weight, 1.0, gain)
            nn.init.zeros_(m.bias)
    return module
