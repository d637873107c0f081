"""The networks of the synthesis module (paper Fig. 2): autoencoder A, generator G, discriminator D.

One factory per family builds it from a profile's options:
:func:`define_autoencoder`, :func:`define_generator`,
:func:`define_discriminator`; :func:`define_networks` builds all three for a
:class:`~streetlib.profile.Profile`. Options live in
:mod:`streetlib.profile`.

Shapes for a tile of S px (S a multiple of 8), C_in condition channels
(:attr:`Encoding.channels`), C_f feature channels, patch P::

    A.encoder : (B, C_in, S, S)  -> F_s (B, C_f, S/8, S/8) in [-1, 1]
    A.decoder : F_s              -> (B, C_in, S, S)
    G         : F_s              -> (B, 1, S, S) in [-1, 1]
    D         : (B, 1, S, S), F_s -> (B, 1, n, n) raw scores, n = S/P (or (S - P)/stride + 1)
"""

from __future__ import annotations

from torch import nn

from streetlib.nn.autoencoder import Autoencoder, Decoder, Encoder, define_autoencoder
from streetlib.nn.discriminator import Discriminator, define_discriminator
from streetlib.nn.generator import Generator, define_generator
from streetlib.profile import Profile

__all__ = [
    "Autoencoder",
    "Decoder",
    "Discriminator",
    "Encoder",
    "Generator",
    "define_autoencoder",
    "define_discriminator",
    "define_generator",
    "define_networks",
    "count_parameters",
]


def define_networks(profile: Profile) -> dict[str, nn.Module]:
    """``{"autoencoder": A, "generator": G, "discriminator": D}`` for a profile (fresh weights)."""
    size = profile.tile_size_px
    features = profile.generator_input_channels
    return {
        "autoencoder": define_autoencoder(profile.encoding.channels, profile.autoencoder, size),
        "generator": define_generator(features, profile.generator, size),
        "discriminator": define_discriminator(features, profile.discriminator, size),
    }


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())
