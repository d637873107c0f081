"""Ways of judging G tried for connected networks at the real density; none reached the target.

The sample profile's models that draw the real density (5-10 intersections per
tile) leave their networks in pieces (transportation convenience 0.06-0.12,
real 0.31; RESULTS, "Sample quality"). Each variant here changes one thing in
how G is judged, trains the cGAN like ``streetlib train cgan`` from the sample
autoencoder, and is then scored by ``sample_quality.py``. All but one change
D's structure or G's loss and live here, not as profile options, so that the
numbers in RESULTS can be rerun (on a GPU, with ``--profile configs/paper.yaml``,
too):

- ``multiscale``: pix2pixHD's multi-scale D (Wang et al. 2018): the profile's
  PatchGAN plus a second one on the 2x average-pooled tile, whose 64 px patch
  is the whole 128 px sample tile; the two scales weigh the same.
- ``feature-matching``: pix2pixHD's feature-matching term: G also matches the
  activations of every D block on its fake to those on the paired real tile
  (mean L1 over blocks, weight ``--fm-weight``).
- ``overlapping-patches``: the profile with ``discriminator.patch_stride_px``
  at half the patch, so patches also straddle the seams between the tiling
  ones (a profile option; this only sets it).
- ``border-reach``: D also sees, as a second channel, how strongly each pixel
  is connected to the tile border through street pixels (:func:`border_reach`).
  Real sample tiles: 99.9 % of street pixels reach the border.
- ``pixel-reach``: as ``border-reach``, but from one random street pixel per
  image (:func:`street_pixel_reach`), which stubs on the border cannot game.

Usage::

    .venv/bin/python benchmarks/cgan_variants.py --variant multiscale --seed 0 --run runs/variants/multiscale_s0
    .venv/bin/python benchmarks/sample_quality.py --checkpoint runs/variants/multiscale_s0/cgan/last.pt \\
        --threads 1 --diversity-rates 0 --diversity-tiles 1 --last-weights
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.utils.parametrizations import spectral_norm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import streetlib.train as train  # noqa: E402
from streetlib.errors import StreetlibError  # noqa: E402
from streetlib.nn.blocks import ConvNormAct  # noqa: E402
from streetlib.nn.discriminator import define_discriminator  # noqa: E402
from streetlib.profile import load_profile  # noqa: E402


def dilate(x: torch.Tensor) -> torch.Tensor:
    """3 x 3 grey-level dilation of (B, C, H, W), zero outside. Shifted maxima: on CPU about 30x faster
    than ``max_pool2d(x, 3, 1, 1)``, which gives the same values."""
    p = F.pad(x, (1, 1, 1, 1))
    rows = torch.maximum(torch.maximum(p[..., :-2], p[..., 1:-1]), p[..., 2:])
    return torch.maximum(torch.maximum(rows[..., :-2, :], rows[..., 1:-1, :]), rows[..., 2:, :])


def reach(streets: torch.Tensor, seed: torch.Tensor, *, grad_steps: int = 16) -> torch.Tensor:
    """How strongly each pixel connects to ``seed`` (same shape, {0, 1}) through streets, in [0, 1].

    The grey-scale reconstruction by dilation (8-connected) of ``streets * seed``
    under ``streets`` (``skimage.morphology.reconstruction``, which has no
    gradient): the weakest street value on a pixel's strongest path to the seed.
    Iterated to convergence without a graph, then ``grad_steps`` more steps with
    one: on a broken street the gradient reaches the gap's pixels (the
    bottleneck) from up to ``grad_steps`` px away; backpropagating through every
    step cost 3x a training step.
    """
    seed = seed * streets
    with torch.no_grad():
        reached = seed.detach()
        while True:
            step = torch.minimum(dilate(reached), streets.detach())
            if torch.equal(step, reached):
                break
            reached = step
    if streets.requires_grad:
        reached = torch.maximum(reached, seed)
        for _ in range(grad_steps):
            reached = torch.minimum(dilate(reached), streets)
    return reached


def border_reach(streets: torch.Tensor) -> torch.Tensor:
    """:func:`reach` from the tile border: (B, 1, S, S) in [0, 1] -> same."""
    border = torch.zeros_like(streets)
    for edge in (border[..., 0, :], border[..., -1, :], border[..., :, 0], border[..., :, -1]):
        edge.fill_(1.0)
    return reach(streets, border)


def street_pixel_reach(streets: torch.Tensor) -> torch.Tensor:
    """:func:`reach` from one street pixel per image (value > 0.5), drawn at random: (B, 1, S, S) -> same.

    Unlike reach from the border, this cannot be gamed by stubs on the border:
    only a network in one piece lights up whole. An image without street pixels
    gets an all-zero map.
    """
    weights = (streets.detach() > 0.5).flatten(1).float()
    empty = weights.sum(dim=1) == 0
    weights[empty] = 1.0
    pick = torch.multinomial(weights, 1)  # torch's global generator: the run's seed fixes the picks
    seed = torch.zeros_like(weights).scatter_(1, pick, 1.0)
    seed[empty] = 0.0
    return reach(streets, seed.view_as(streets))


class MultiScale(nn.Module):
    """The profile's D on the tile, plus one on the 2x average-pooled tile and F_s; scores of both, equal weight."""

    def __init__(self, feature_channels, options, tile_size_px):
        super().__init__()
        self.scales = nn.ModuleList(define_discriminator(feature_channels, options, tile_size_px // 2**k) for k in range(2))

    def forward(self, y, features):
        scores = []
        for k, d in enumerate(self.scales):
            if k:
                y, features = F.avg_pool2d(y, 2), F.avg_pool2d(features, 2)
            scores.append(d(y, features).flatten(1))
        n = max(s.shape[1] for s in scores)
        # repeating each scale's scores to one count makes the losses' means weigh the scales alike
        return torch.cat([s.repeat(1, n // s.shape[1]) for s in scores], dim=1)[:, None, None, :]


class FeatureMatching(nn.Module):
    """The profile's D, keeping the activations of its blocks from its latest forward (for the G step's term)."""

    def __init__(self, feature_channels, options, tile_size_px):
        super().__init__()
        self.d = define_discriminator(feature_channels, options, tile_size_px)
        self.activations: list[torch.Tensor] = []
        for module in self.d.modules():
            if isinstance(module, ConvNormAct):
                module.register_forward_hook(lambda m, i, out: self.activations.append(out))

    def forward(self, y, features):
        self.activations = []
        return self.d(y, features)

    def matching_loss(self) -> torch.Tensor:
        """Mean over blocks of L1(activations on fakes, on their real tiles); D scores [real; fake] batches."""
        pairs = [a.chunk(2) for a in self.activations]
        return sum(torch.mean(torch.abs(fake - real.detach())) for real, fake in pairs) / len(pairs)


class BorderReach(nn.Module):
    """The profile's D with a second input channel: :func:`border_reach` of the street image, in [-1, 1]."""

    channel = staticmethod(border_reach)

    def __init__(self, feature_channels, options, tile_size_px):
        super().__init__()
        self.d = define_discriminator(feature_channels, options, tile_size_px)
        first = self.d.down[0][0]
        wider = nn.Conv2d(2, first.out_channels, first.kernel_size, first.stride, first.padding,
                          bias=first.bias is not None, padding_mode=first.padding_mode)
        nn.init.normal_(wider.weight, 0.0, 0.02)
        if wider.bias is not None:
            nn.init.zeros_(wider.bias)
        self.d.down[0][0] = spectral_norm(wider) if options.norm == "spectral" else wider

    def forward(self, y, features):
        reached = self.channel((y.float() + 1) / 2)
        return self.d(torch.cat([y, 2 * reached - 1], dim=1), features)


class PixelReach(BorderReach):
    """The profile's D with a second input channel: :func:`street_pixel_reach` of the street image, in [-1, 1]."""

    channel = staticmethod(street_pixel_reach)


VARIANTS = ("multiscale", "feature-matching", "overlapping-patches", "border-reach", "pixel-reach")


def variant(name: str, fm_weight: float) -> dict:
    """The ``discriminator`` and ``generator_loss`` arguments of :func:`streetlib.train.train_cgan` for a variant."""
    if name == "feature-matching":
        made: list[FeatureMatching] = []

        def define(*args):
            made.append(FeatureMatching(*args))
            return made[-1]

        # L_G is computed right after the G step's forward of D, whose activations are then D's latest
        def generator_loss(d_fake):
            return train.lsgan_generator_loss(d_fake) + fm_weight * made[-1].matching_loss()

        return {"discriminator": define, "generator_loss": generator_loss}
    if name == "overlapping-patches":
        return {}  # a profile option, set in main
    return {"discriminator": {"multiscale": MultiScale, "border-reach": BorderReach, "pixel-reach": PixelReach}[name]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variant", required=True, choices=VARIANTS)
    parser.add_argument("--profile", default="configs/sample.yaml")
    parser.add_argument("--autoencoder", default="runs/sample/autoencoder/best.pt",
                        help="a trained autoencoder of the profile (make reproduce writes this one)")
    parser.add_argument("--run", required=True, help="run directory; the cGAN goes to RUN/cgan")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=None, help="default: the profile's")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--fm-weight", type=float, default=10.0, help="feature-matching weight (pix2pixHD: 10)")
    args = parser.parse_args(argv)
    profile = load_profile(args.profile).replace(seed=args.seed, threads=args.threads)
    if args.variant == "overlapping-patches":
        d = profile.discriminator
        profile = profile.replace(discriminator=dataclasses.replace(d, patch_stride_px=d.patch_px // 2))
    try:
        result = train.train_cgan(profile, run=args.run, autoencoder=args.autoencoder, steps=args.steps,
                                  **variant(args.variant, args.fm_weight))
    except StreetlibError as error:
        sys.exit(f"cgan_variants: {error}")
    print(f"{args.variant}: {result.last} after {result.step} steps")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
