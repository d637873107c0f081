"""Synthesis: street rasters from conditions, with variety controlled by test-time dropout.

Paper ("Implementation Details", "Visual Evaluation"): at inference the
encoder of A and G synthesize street images with dropout kept active, rate
0.5 to 0.99, 0.95 by default; which blocks carry it controls whether the
structure (the residual blocks, high-level features) or the texture (the
upsampling blocks, low-level features) varies. Ours samples by default at the
rate G was trained with (``dropout=None``; docs/design.md, "Sampling dropout"):
a G trained at 0.2 keeps about three fifths of its street pixels at the
paper's 0.95 (:data:`PAPER_DROPOUT`; benchmarks/RESULTS.md, "Sample quality").

Here only dropout is stochastic: BatchNorm stays in eval mode (running
statistics), masks come from a ``torch.Generator`` seeded by ``seed``, so the
same seed gives the same samples (on CPU, bit for bit) and ``dropout=0`` gives
n identical, deterministic samples. Nothing touches torch's global RNG.

Conditions come as a :class:`~streetlib.tileset.TileArrays` (e.g.
``read_tile(...)``), a mapping with ``landuse``, ``population``,
``elevation`` (and optionally ``resolution_m``), or an already encoded float
tensor (C, H, W). H and W need not be the training tile size: the encoder and
G are fully convolutional, so any multiple of 8 x 2**down_blocks works.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from streetlib.atomic import atomic_path
from streetlib.encoding import encode_conditions, target_to_streets
from streetlib.errors import StreetlibError
from streetlib.nn import define_generator
from streetlib.nn.autoencoder import SCALE, Encoder
from streetlib.nn.generator import Generator
from streetlib.profile import Profile

#: the paper's default inference dropout rate
PAPER_DROPOUT = 0.95
#: rates the diversity measure reports by default (the paper's range 0.5-0.99, and 0)
DIVERSITY_RATES = (0.0, 0.5, 0.8, 0.9, 0.95, 0.99)


@dataclasses.dataclass
class Synthesizer:
    """A loaded encoder + generator; :meth:`sample` draws street rasters.

    Load once with :func:`load_synthesizer` when sampling many condition sets.
    """

    encoder: Encoder
    generator: Generator
    profile: Profile
    device: torch.device
    checkpoint: Path

    def encode(self, conditions: Any) -> torch.Tensor:
        """Conditions -> network input (C, H, W) float32 (see the module docstring for accepted forms)."""
        if isinstance(conditions, torch.Tensor):
            x = conditions.to(torch.float32)
        else:
            get = conditions.get if isinstance(conditions, Mapping) else lambda k, d=None: getattr(conditions, k, d)
            resolution = get("resolution_m", None)
            if resolution is None:
                transform = get("transform", None)
                resolution = abs(transform.a) if transform is not None else 5.0
            x = encode_conditions(
                np.asarray(get("landuse")), np.asarray(get("population")), np.asarray(get("elevation")),
                encoding=self.profile.encoding, resolution_m=float(resolution),
            )
        if x.dim() != 3 or x.shape[0] != self.profile.encoding.channels:
            raise StreetlibError(
                f"conditions must encode to ({self.profile.encoding.channels}, H, W) for {self.checkpoint}, "
                f"got {tuple(x.shape)}"
            )
        step = self.step_px
        if x.shape[1] % step or x.shape[2] % step:
            raise StreetlibError(f"conditions are {x.shape[1]} x {x.shape[2]} px; H and W must be multiples of {step}")
        return x

    @property
    def step_px(self) -> int:
        """Pixels per element of G's coarsest layer (8 * 2**down_blocks): condition rasters are multiples of it."""
        return SCALE * 2**self.profile.generator.down_blocks

    def dropout_rate(self, dropout: float | None) -> float:
        """``dropout``, or for ``None`` the rate G was trained with (``generator.train_dropout``)."""
        return self.profile.generator.train_dropout if dropout is None else float(dropout)

    @torch.no_grad()
    def sample(
        self,
        conditions: Any,
        *,
        n: int = 8,
        dropout: float | None = None,
        where: str | Sequence[str] = "all",
        seed: int = 0,
        batch_size: int = 8,
        street_share: float | None = None,
    ) -> np.ndarray:
        """n street rasters for one condition set; see :func:`synthesize`."""
        raw = self.generate(conditions, n=n, dropout=dropout, where=where, seed=seed, batch_size=batch_size,
                            street_share=street_share)
        return target_to_streets(raw.unsqueeze(1))

    @torch.no_grad()
    def generate(
        self,
        conditions: Any,
        *,
        n: int = 8,
        dropout: float | None = None,
        where: str | Sequence[str] = "all",
        seed: int = 0,
        batch_size: int = 8,
        street_share: float | None = None,
    ) -> torch.Tensor:
        """G's raw output for n samples, before rounding to a raster (arguments as :meth:`sample`).

        Returns
        -------
        float32 CPU tensor (n, H, W) in [-1, 1]; >= 0 is street. :meth:`sample` is this
        through :func:`streetlib.encoding.target_to_streets`.
        """
        if n < 1:
            raise StreetlibError(f"n must be >= 1, got {n}")
        dropout = self.dropout_rate(dropout)
        x = self.encode(conditions).unsqueeze(0).to(self.device)
        features = self.encoder(x) if street_share is None else self.encoder(x, street_share)
        rng = torch.Generator(device=self.device).manual_seed(int(seed))
        out = []
        with self.generator.sampling(dropout, where if dropout > 0 else "none", rng):
            for start in range(0, n, batch_size):
                count = min(batch_size, n - start)
                out.append(self.generator(features.expand(count, -1, -1, -1)).float().squeeze(1).cpu())
        return torch.cat(out)


def load_synthesizer(
    checkpoint: str | Path | None = None, *, device: str | torch.device = "cpu", average: bool = True
) -> Synthesizer:
    """Load a model for sampling; eval mode, no gradients.

    Parameters
    ----------
    checkpoint : a shipped model's name (``"world"``, :mod:`streetlib.models`), a cGAN
        checkpoint path (``runs/NAME/cgan/last.pt``), or ``None`` for the default shipped model
    device : ``cpu``, ``cuda`` or ``auto``
    average : use the moving average of G's weights when a training checkpoint holds one
        (``train_cgan.ema_decay > 0``); ``False``: the last step's G

    Examples
    --------
    >>> from streetlib.synthesize import load_synthesizer
    >>> synth = load_synthesizer("world")
    >>> synth.profile.tile_size_px, synth.step_px
    (128, 16)
    """
    from streetlib.models import resolve_checkpoint
    from streetlib.train.checkpoint import (
        CGAN,
        checkpoint_profile,
        freeze,
        frozen_encoder,
        load_checkpoint,
        load_weights,
    )
    from streetlib.train.loop import resolve_device

    path = resolve_checkpoint(checkpoint)
    payload = load_checkpoint(path, kind=CGAN)
    profile = checkpoint_profile(payload, path)
    device = resolve_device(device) if isinstance(device, str) else device
    encoder = frozen_encoder(payload["models"]["encoder"], profile, path=path)
    generator = define_generator(profile.generator_input_channels, profile.generator, profile.tile_size_px)
    name = "generator_ema" if average and "generator_ema" in payload["models"] else "generator"
    load_weights(generator, payload["models"][name], path=path, name=name)
    return Synthesizer(encoder.to(device), freeze(generator).to(device), profile, device, path)


def synthesize(
    checkpoint: str | Path | Synthesizer,
    conditions: Any,
    *,
    n: int = 8,
    dropout: float | None = None,
    where: str | Sequence[str] = "all",
    seed: int = 0,
    device: str = "cpu",
    batch_size: int = 8,
    street_share: float | None = None,
) -> np.ndarray:
    """Synthesize n street rasters for one condition set, with dropout kept active.

    Parameters
    ----------
    checkpoint : cGAN checkpoint path (``runs/NAME/cgan/last.pt``) or a loaded :class:`Synthesizer`
    conditions : TileArrays, mapping of raw bands, or encoded tensor (C, H, W)
    n : number of samples
    dropout : rate in [0, 1) of the active dropout layers; 0 = deterministic; ``None`` (the
        default) = the rate G was trained with. The paper samples at 0.95 (:data:`PAPER_DROPOUT`),
        at which a G trained at a low rate (the sample profile: 0.2) draws little.
    where : ``"all"`` (structure + texture blocks), ``"structure"`` (the residual
        blocks trained with dropout), ``"texture"`` (the upsampling blocks trained
        with dropout), or a list of block names such as ``["res0", "up1"]``
        (any residual or upsampling block, see :mod:`streetlib.nn.generator`)
    seed : seeds the dropout masks; same seed, same samples
    device : ``auto``, ``cpu`` or ``cuda`` (ignored for a loaded Synthesizer)
    batch_size : samples per forward pass (results do not depend on it only when n <= batch_size)
    street_share : share of the tile's pixels that should be street (0..1), for a model trained
        with ``generator.street_share_input``; ``None``: as much as the conditions say

    Returns
    -------
    uint8 array (n, H, W), 0..255, > 127 = street (the extraction threshold).
    """
    synth = checkpoint if isinstance(checkpoint, Synthesizer) else load_synthesizer(checkpoint, device=device)
    return synth.sample(conditions, n=n, dropout=dropout, where=where, seed=seed, batch_size=batch_size,
                        street_share=street_share)


def pairwise_disagreement(samples: np.ndarray, threshold: int = 127) -> float:
    """Mean over all pairs of samples of the fraction of pixels where one is street and the other not.

    Parameters
    ----------
    samples : uint8 (n, H, W), n >= 2; street = value > ``threshold``

    Returns
    -------
    float in [0, 1]; 0 = all samples identical.
    """
    binary = np.asarray(samples) > threshold
    if len(binary) < 2:
        raise StreetlibError("pairwise disagreement needs at least 2 samples")
    flat = binary.reshape(len(binary), -1)
    return float(np.mean([np.mean(a != b) for a, b in itertools.combinations(flat, 2)]))


def diversity(
    checkpoint: str | Path | Synthesizer,
    conditions: Sequence[Any],
    *,
    rates: Sequence[float] = DIVERSITY_RATES,
    where: str | Sequence[str] = "all",
    n: int = 8,
    seed: int = 0,
    device: str = "cpu",
) -> dict[float, dict[str, float]]:
    """Per dropout rate: mean pairwise disagreement of n samples, averaged over condition sets,
    and the mean street fraction of the samples (to tell variety from wash-out)."""
    synth = checkpoint if isinstance(checkpoint, Synthesizer) else load_synthesizer(checkpoint, device=device)
    result = {}
    for rate in rates:
        values, fractions = [], []
        for i, cond in enumerate(conditions):
            samples = synth.sample(cond, n=n, dropout=rate, where=where, seed=seed + i)
            values.append(pairwise_disagreement(samples))
            fractions.append(float((samples > 127).mean()))
        result[float(rate)] = {"disagreement": float(np.mean(values)), "street_fraction": float(np.mean(fractions))}
    return result


# --------------------------------------------------------------------------- files


#: band order of a condition GeoTIFF (``--conditions FILE``)
CONDITION_BANDS = ("elevation", "population", "landuse")


def read_conditions(path: str | Path, tile: str | None = None):
    """Conditions from a file: a 3-band GeoTIFF (elevation m, population persons/km², land-use codes)
    or a dataset directory (``tile`` picks the tile; optional when it holds one tile).

    Returns
    -------
    :class:`~streetlib.tileset.TileArrays` (streets all 0 for a GeoTIFF).
    """
    import rasterio

    from streetlib.tileset import TileArrays, load_manifest, read_tile

    path = Path(path)
    if path.is_dir():
        manifest = load_manifest(path)
        ids = [t["id"] for t in manifest["tiles"]]
        if tile is None:
            if len(ids) != 1:
                raise StreetlibError(f"dataset {path} has {len(ids)} tiles; name one with --tile")
            tile = ids[0]
        return read_tile(path, tile, manifest)
    if not path.is_file():
        raise StreetlibError(f"conditions file not found: {path}")
    try:
        with rasterio.open(path) as src:
            if src.count != 3:
                raise StreetlibError(
                    f"{path} has {src.count} bands; a conditions GeoTIFF has 3: {', '.join(CONDITION_BANDS)}"
                )
            bands = src.read()
            transform, crs = src.transform, src.crs.to_string() if src.crs else ""
    except rasterio.errors.RasterioIOError as error:
        raise StreetlibError(f"cannot read conditions {path}: {error}") from None
    elevation, population, landuse = bands
    return TileArrays(
        id=path.stem, streets=np.zeros(landuse.shape, np.uint8), landuse=landuse.astype(np.uint8),
        population=population.astype(np.float32), elevation=elevation.astype(np.float32),
        transform=transform, crs=crs,
    )


def write_conditions(path: str | Path, tile) -> Path:
    """Write a tile's conditions as the 3-band GeoTIFF :func:`read_conditions` reads (float32)."""
    import rasterio

    path = Path(path)
    bands = np.stack([np.asarray(getattr(tile, b), dtype=np.float32) for b in CONDITION_BANDS])
    with atomic_path(path) as tmp, rasterio.open(
        tmp, "w", driver="GTiff", height=bands.shape[1], width=bands.shape[2], count=3, dtype="float32",
        crs=tile.crs or None, transform=tile.transform, compress="deflate",
    ) as dst:
        dst.write(bands)
        for i, name in enumerate(CONDITION_BANDS, start=1):
            dst.set_band_description(i, name)
    return path


def write_samples(samples: np.ndarray, out_dir: str | Path, *, stem: str, transform, crs: str) -> list[Path]:
    """Write each sample as a georeferenced GeoTIFF (uint8, the condition tile's transform) and a PNG."""
    import matplotlib.pyplot as plt

    from streetlib.dataset import write_geotiff

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for i, sample in enumerate(samples):
        tif = out / f"{stem}_sample_{i:02d}.tif"
        write_geotiff(tif, np.ascontiguousarray(sample, dtype=np.uint8), transform, crs)
        png = tif.with_suffix(".png")
        with atomic_path(png) as tmp:
            plt.imsave(tmp, sample, cmap="gray", vmin=0, vmax=255)
        written += [tif, png]
    return written


