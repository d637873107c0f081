"""Generator G: F_s (C_f x S/8 x S/8) [+ a latent code z] -> street raster (1 x S x S) in [-1, 1].

Paper ("Generator"): input layer, downsampling blocks, residual blocks,
upsampling blocks, output layer; dropout in six residual blocks (high-level
features: structure) and two upsampling blocks (low-level: texture). There is
no noise: variety comes from dropout kept active at synthesis.

Block names (used by ``synthesize(where=...)``): residual blocks ``res0``,
``res1``, ... and upsampling blocks ``up0`` (lowest resolution) ... ``upK``
(the last, at full tile size). Every one of them carries a
:class:`~streetlib.nn.blocks.ControlledDropout`; only those listed in
``GeneratorOptions.dropout_res_blocks`` / ``dropout_up_blocks`` are active
while training (rate ``train_dropout``), the others have rate 0 until
synthesis turns them on.

Conditioning (``GeneratorOptions.conditioning``): ``input`` is the paper's, F_s
enters G only at its input layer; ``spade`` also re-injects F_s after every
normalisation of the residual and upsampling blocks (:class:`~streetlib.nn.blocks.SPADE`),
from condition maps computed once at F_s's resolution (:meth:`Generator.condition_maps`).
With instance norm, ``input`` cannot tell two tiles apart whose conditions are
uniform (all water, all dense housing): the first normalisation subtracts the
level that distinguishes them.

Latent code (``GeneratorOptions.latent_channels`` > 0, ours): a noise map z at
the trunk's resolution enters the residual blocks' input
(:class:`~streetlib.nn.blocks.LatentCode`), so that one set of conditions can
give layouts of different composition. Without it (the paper, and 0 by
default) variety comes from dropout alone.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence

import torch
from torch import nn

from streetlib.errors import StreetlibError
from streetlib.nn.autoencoder import SCALE, check_tile_size
from streetlib.nn.blocks import (
    SPADE,
    ConditionMaps,
    ControlledDropout,
    ConvNormAct,
    DownBlock,
    LatentCode,
    ResBlock,
    SPADEResBlock,
    SPADEUpBlock,
    UpBlock,
    widths,
)
from streetlib.profile import GeneratorOptions

#: the upsampling blocks beyond F_s's resolution: 1/8 -> 1
N_UP_TO_TILE = 3


class Generator(nn.Module):
    """(B, C_f, S/8, S/8) F_s -> (B, 1, S, S) in [-1, 1] (tanh).

    ``forward(f)`` is ``head(trunk(f, h), h)`` with ``h = condition_maps(f)`` (``None``
    for the paper's conditioning at the input only); region synthesis
    (:mod:`streetlib.regions`) runs the three parts separately.
    """

    def __init__(self, feature_channels: int, options: GeneratorOptions, tile_size_px: int):
        super().__init__()
        check_generator(options, tile_size_px)
        d = options.down_blocks
        w = widths(options.width, options.max_width, d)
        up_widths = w[::-1] + [max(options.width // 2**k, options.min_width) for k in range(1, N_UP_TO_TILE + 1)]
        p = options.train_dropout
        norm = options.norm
        res_rate = [p if i in options.dropout_res_blocks else 0.0 for i in range(options.res_blocks)]
        up_rate = [p if i in options.dropout_up_blocks else 0.0 for i in range(d + N_UP_TO_TILE)]
        self.spade = options.conditioning == "spade"
        self.input = ConvNormAct(feature_channels, w[0], 7, norm=norm)
        self.down = nn.Sequential(*(DownBlock(w[i], w[i + 1], norm=norm) for i in range(d)))
        self.latent = LatentCode(options.latent_channels, w[-1]) if options.latent_channels else None
        if self.spade:
            hidden = options.condition_channels
            self.conditions = ConditionMaps(feature_channels, hidden)
            self.res = nn.ModuleList(SPADEResBlock(w[-1], hidden, rate, norm=norm) for rate in res_rate)
            self.up = nn.ModuleList(
                SPADEUpBlock(up_widths[i], up_widths[i + 1], hidden, rate, norm=norm) for i, rate in enumerate(up_rate)
            )
        else:
            self.res = nn.Sequential(*(ResBlock(w[-1], rate, norm=norm) for rate in res_rate))
            self.up = nn.Sequential(*(UpBlock(up_widths[i], up_widths[i + 1], rate, norm=norm) for i, rate in enumerate(up_rate)))
        self.output = nn.Sequential(
            nn.Conv2d(up_widths[-1], 1, 7, padding=3, padding_mode="reflect"),
            nn.Tanh(),
        )
        self.structure_blocks = tuple(f"res{i}" for i in sorted(options.dropout_res_blocks))
        self.texture_blocks = tuple(f"up{i}" for i in sorted(options.dropout_up_blocks))

    def forward(self, f: torch.Tensor, z: torch.Tensor | None = None) -> torch.Tensor:
        """``z``: the latent code (:meth:`draw_latent`); ``None`` draws one (ignored without a latent code)."""
        h = self.condition_maps(f)
        return self.head(self.trunk(f, h, z), h)

    def draw_latent(self, f: torch.Tensor) -> torch.Tensor | None:
        """A latent code for F_s ``f``: (B, latent_channels, S/step, S/step), step = 8 * 2**down_blocks;
        ``None`` for a generator without one."""
        if self.latent is None:
            return None
        size = (f.shape[-2] // 2 ** len(self.down), f.shape[-1] // 2 ** len(self.down))
        return self.latent.draw(f.new_empty((f.shape[0], 1, *size)))

    def condition_maps(self, f: torch.Tensor) -> torch.Tensor | None:
        """F_s -> the maps every SPADE layer reads, (B, condition_channels, S/8, S/8); ``None`` without SPADE."""
        return self.conditions(f) if self.spade else None

    def trunk(self, f: torch.Tensor, h: torch.Tensor | None = None, z: torch.Tensor | None = None) -> torch.Tensor:
        """F_s -> the residual blocks' output, (B, max width, S/step, S/step); step = 8 * 2**down_blocks.

        ``z``: the latent code, as :meth:`forward`."""
        x = self.down(self.input(f))
        if self.latent is not None:
            x = self.latent(x, z)
        if not self.spade:
            return self.res(x)
        for block in self.res:
            x = block(x, h)
        return x

    def head(self, x: torch.Tensor, h: torch.Tensor | None = None) -> torch.Tensor:
        """The trunk's output -> street raster (B, 1, S, S) in [-1, 1]: the upsampling blocks and output layer.

        ``h``: the condition maps of the same ground (SPADE only), at F_s's resolution.
        """
        if not self.spade:
            return self.output(self.up(x))
        for block in self.up:
            x = block(x, h)
        return self.output(x)

    def head_radius_px(self) -> int:
        """How far, in output pixels, one output pixel of :meth:`head` sees into its inputs.

        Upsampling block ``i`` convolves at 1/2**(n_up - 1 - i) of the output
        resolution, so its k x k conv reaches ``k // 2`` elements of that size.
        With SPADE, the bilinear resizing of the condition maps reaches one more
        element of F_s (8 px).
        """
        n_up = len(self.up)
        convs = [next(m for m in block.modules() if isinstance(m, nn.Conv2d)) for block in self.up]
        radius = sum(conv.kernel_size[0] // 2 * 2 ** (n_up - 1 - i) for i, conv in enumerate(convs))
        return radius + self.output[0].kernel_size[0] // 2 + (SCALE if self.spade else 0)

    def dropout_layers(self) -> dict[str, ControlledDropout]:
        """Block name (``res0``..., ``up0``...) -> its dropout layer."""
        layers = {f"res{i}": block.dropout for i, block in enumerate(self.res)}
        layers.update({f"up{i}": block.dropout for i, block in enumerate(self.up)})
        return layers

    def resolve_blocks(self, where: str | Sequence[str]) -> list[str]:
        """Block names for ``where``: ``"all"`` (structure + texture), ``"structure"`` (the residual
        blocks trained with dropout), ``"texture"`` (the upsampling blocks trained with dropout),
        ``"none"``, or an explicit list of names such as ``["res0", "up1"]``."""
        groups = {
            "all": [*self.structure_blocks, *self.texture_blocks],
            "structure": list(self.structure_blocks),
            "texture": list(self.texture_blocks),
            "none": [],
        }
        if isinstance(where, str):
            if where not in groups:
                raise StreetlibError(f"where must be one of {sorted(groups)} or a list of block names, got {where!r}")
            return groups[where]
        names = list(where)
        unknown = [name for name in names if name not in self.dropout_layers()]
        if unknown:
            raise StreetlibError(f"unknown generator blocks {unknown}; blocks are {', '.join(self.dropout_layers())}")
        return names

    @contextlib.contextmanager
    def sampling(
        self, rate: float, where: str | Sequence[str] = "all", generator: torch.Generator | None = None
    ) -> Iterator[Generator]:
        """Inference with dropout kept on: eval mode (BatchNorm uses its running statistics), and
        dropout of rate ``rate`` in the blocks ``where`` only (rate 0 elsewhere), masks (and the
        latent code, where G has one) drawn from ``generator``. Restores the previous mode and rates on exit."""
        if not 0.0 <= rate < 1.0:
            raise StreetlibError(f"dropout rate must be in [0, 1), got {rate}")
        chosen = set(self.resolve_blocks(where))
        layers = self.dropout_layers()
        saved = {name: (layer.p, layer.forced, layer.generator) for name, layer in layers.items()}
        was_training = self.training
        self.eval()
        if self.latent is not None:
            self.latent.generator = generator
        try:
            for name, layer in layers.items():
                layer.p = rate if name in chosen else 0.0
                layer.forced = name in chosen
                layer.generator = generator
            yield self
        finally:
            for name, layer in layers.items():
                layer.p, layer.forced, layer.generator = saved[name]
            if self.latent is not None:
                self.latent.generator = None
            self.train(was_training)


def check_generator(options: GeneratorOptions, tile_size_px: int) -> None:
    """Raise one clear line when the options cannot make a generator for this tile size."""
    check_tile_size(tile_size_px)
    feature_px = tile_size_px // SCALE
    d = options.down_blocks
    if d < 0 or options.res_blocks < 0 or options.width < 1 or options.max_width < 1:
        raise StreetlibError(f"generator: down_blocks, res_blocks must be >= 0 and widths >= 1, got {options}")
    if feature_px % 2**d or feature_px // 2**d < 2:
        raise StreetlibError(
            f"generator: {d} down_blocks need F_s ({feature_px} px for a {tile_size_px} px tile) to be a multiple "
            f"of {2**d} and leave at least 2 px; use fewer down_blocks or larger tiles"
        )
    bad = [i for i in options.dropout_res_blocks if not 0 <= i < options.res_blocks]
    if bad:
        raise StreetlibError(f"generator: dropout_res_blocks {bad} out of range 0..{options.res_blocks - 1}")
    n_up = d + N_UP_TO_TILE
    bad = [i for i in options.dropout_up_blocks if not 0 <= i < n_up]
    if bad:
        raise StreetlibError(f"generator: dropout_up_blocks {bad} out of range 0..{n_up - 1} ({n_up} upsampling blocks)")
    if not 0.0 <= options.train_dropout < 1.0:
        raise StreetlibError(f"generator: train_dropout must be in [0, 1), got {options.train_dropout}")
    if options.latent_channels < 0:
        raise StreetlibError(f"generator: latent_channels must be >= 0 (0: no latent code), got {options.latent_channels}")
    if options.conditioning not in ("input", "spade") or options.condition_channels < 1:
        raise StreetlibError(
            f"generator: conditioning must be input or spade and condition_channels >= 1, got "
            f"{options.conditioning!r} and {options.condition_channels}"
        )


def define_generator(feature_channels: int, options: GeneratorOptions, tile_size_px: int) -> Generator:
    """The generator of a profile, weights initialised as DCGAN/pix2pix (N(0, 0.02))."""
    from streetlib.nn.autoencoder import init_weights

    generator = init_weights(Generator(feature_channels, options, tile_size_px))
    for module in generator.modules():
        if isinstance(module, SPADE):  # modulation starts at zero: SPADE starts as the plain norm
            nn.init.zeros_(module.modulation.weight)
            nn.init.zeros_(module.modulation.bias)
    return generator
