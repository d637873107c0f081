"""Every option of the synthesis module, in one place.

A training *profile* (``configs/*.yaml``) is read into :class:`Profile` with
:func:`load_profile`; unknown keys and wrong types fail with one line
(:func:`streetlib.recipe.from_dict`). Values the paper states carry a
"paper" comment; every other value is ours (see the README table
"ours, not the paper's").

This module imports nothing heavy (no torch), so configs can be validated and
printed anywhere.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Literal

from streetlib.errors import StreetlibError
from streetlib.recipe import from_dict, read_yaml

# ----------------------------------------------------------------- encoding

#: persons/km² mapped to 1.0 by the log1p population scaling (dense European and
#: Australian inner-city cores reach 20-40 thousand; higher values clip at 1)
POPULATION_MAX_PER_KM2 = 50_000.0
#: metres of relief that map to 1.0 (elevation is centred on the tile mean first)
ELEVATION_SCALE_M = 100.0
#: rise/run that maps to 1.0 in the slope band (0.3 is about 17 degrees)
SLOPE_SCALE = 0.3


@dataclasses.dataclass(frozen=True)
class Encoding:
    """How raw condition bands become network input (:func:`streetlib.encoding.encode_conditions`).

    ``landuse``: ``code`` = one band, code / 9 (the paper's single land-use
    image); ``onehot`` = ten 0/1 bands, one per code.
    ``terrain``: ``elevation`` = one band, (elevation - tile mean) / elevation_scale_m
    (the paper's elevation image); ``slope`` = one band of slope magnitude /
    slope_scale; ``elevation+slope`` = both.
    ``unmapped_below`` (one-hot only): land of no mapped use ("other") where less than this
    share of the ``unmapped_window_px`` square around it is mapped is *unknown*, all ten
    land-use bands 0, instead of "other": an extract without land-use polygons does not say
    that its land is open; 0 = off (every "other" pixel is "other").
    """

    landuse: Literal["code", "onehot"] = "code"
    terrain: Literal["elevation", "slope", "elevation+slope"] = "elevation"
    population_max: float = POPULATION_MAX_PER_KM2
    elevation_scale_m: float = ELEVATION_SCALE_M
    slope_scale: float = SLOPE_SCALE
    unmapped_below: float = 0.0
    unmapped_window_px: int = 65

    def __post_init__(self) -> None:
        for name in ("population_max", "elevation_scale_m", "slope_scale"):
            if getattr(self, name) <= 0:
                raise StreetlibError(f"encoding.{name} must be positive, got {getattr(self, name)}")
        if not 0.0 <= self.unmapped_below <= 1.0 or self.unmapped_window_px < 1:
            raise StreetlibError("encoding.unmapped_below must be in [0, 1] and unmapped_window_px >= 1")
        if self.unmapped_below > 0 and self.landuse != "onehot":
            raise StreetlibError("encoding.unmapped_below needs landuse: onehot (unknown land is all bands 0)")

    @property
    def channels(self) -> int:
        """Number of network input channels this encoding produces."""
        terrain = 2 if self.terrain == "elevation+slope" else 1
        landuse = 10 if self.landuse == "onehot" else 1
        return terrain + 1 + landuse


# ----------------------------------------------------------------- networks


@dataclasses.dataclass(frozen=True)
class AutoencoderOptions:
    """Autoencoder A: condition bands -> F_s at 1/8 resolution -> reconstruction.

    Three downsampling blocks (the paper's 512 -> 64) are fixed by the 1/8
    scale; channels double per block from ``width`` up to ``max_width``.
    """

    width: int = 32  # channels after the input layer
    max_width: int = 256
    res_blocks: int = 3  # per side (encoder and decoder)
    feature_channels: int = 16  # channels of F_s
    # padding of the encoder's last conv; zeros (as the shipped model was trained) gives F_s a frame at
    # every tile's and region's border, from which G draws rings on uniform land (RESULTS, "Where the
    # frames come from"); reflect, as every other conv of A and G, leaves a uniform tile uniform
    output_padding: Literal["zeros", "reflect"] = "zeros"


@dataclasses.dataclass(frozen=True)
class GeneratorOptions:
    """Generator G: F_s -> street raster (full tile).

    ``down_blocks`` halve F_s further; then ``res_blocks`` residual blocks;
    then ``down_blocks + 3`` upsampling blocks back to the full tile.
    Dropout (rate ``train_dropout`` while training, paper: 0.5) sits in the
    residual blocks listed in ``dropout_res_blocks`` (paper: six, "structure")
    and in the upsampling blocks listed in ``dropout_up_blocks`` (paper: two,
    "texture"). At synthesis time any residual or upsampling block may carry
    dropout (``where=``).
    """

    width: int = 64  # channels after the input layer; doubles per down block
    max_width: int = 512
    down_blocks: int = 2
    res_blocks: int = 9
    dropout_res_blocks: tuple[int, ...] = (3, 4, 5, 6, 7, 8)
    dropout_up_blocks: tuple[int, ...] = (0, 1)
    train_dropout: float = 0.5  # paper (commented-out training text): 0.5
    norm: Literal["batch", "instance", "none"] = "batch"  # paper: conv-BatchNorm-ReLU blocks
    min_width: int = 8  # narrowest upsampling block (the full-resolution blocks halve the width down to this)
    conditioning: Literal["input", "spade"] = "input"  # paper: F_s at the input only; spade: after every norm too
    condition_channels: int = 32  # spade only: channels of the condition maps shared by the SPADE layers
    # channels of a latent noise map at the trunk's resolution (one cell per 8 * 2**down_blocks px), added to the
    # residual blocks' input through a 1x1 conv (DCGAN init: small); 0 = none (the paper: variety from dropout only)
    latent_channels: int = 0
    # G (and D) also read the encoded condition bands themselves, averaged over F_s's 8 x 8 px cells, beside F_s:
    # the frozen A drops rare classes and the terrain (benchmarks/feature_probe.py); False = F_s only (the paper)
    condition_bands: bool = False
    # G (and D) also read the street share asked of the tile (two constant channels beside F_s: the share, and
    # whether one is asked; streetlib.nn.autoencoder.street_share_channels). Trained on the paired real tile's
    # share; a caller asks it of a tile or region (Synthesizer.generate(street_share=)). False = the conditions
    # alone say how much street (the paper)
    street_share_input: bool = False


@dataclasses.dataclass(frozen=True)
class DiscriminatorOptions:
    """Conditional PatchGAN D: one real/fake score per ``patch_px`` square of the tile.

    Each patch goes through three stride-2 blocks; the matching F_s patch is
    concatenated where the patch reaches 1/8 resolution; ``head_blocks`` 3x3
    blocks follow, each with dropout ``dropout`` (paper: 0.5).
    """

    width: int = 64
    max_width: int = 512
    patch_px: int = 64  # paper: 64 x 64 patches
    patch_stride_px: int = 0  # a patch every this many px; 0 = patch_px (patches tile the tile; the paper leaves it open)
    dropout: float = 0.5  # paper: 0.5
    head_blocks: int = 2  # 3x3 conv blocks after F_s is joined
    norm: Literal["batch", "instance", "none", "spectral"] = "batch"  # D's blocks (paper: BatchNorm); spectral = every conv spectrally normalised
    scores: Literal["patch", "position"] = "patch"  # one score per patch, or per 1/8-resolution position in it
    input_noise: float = 0.0  # std of Gaussian noise on D's inputs while training (instance noise); 0 = paper
    # std (px) of a Gaussian blur of every street image D sees while training, real and fake: real strokes are
    # exactly -1/+1, G's are not, and a D that can tell them apart by their values alone need not judge layout
    input_blur_px: float = 0.0
    # further discriminators of the same design on the tile average-pooled 2x, 4x, ... (pix2pixHD); the coarsest
    # one's patch is the whole pooled tile, so it sees a whole tile's density with its conditions; 1 = the paper's
    scales: int = 1
    # padding of the head's last conv (the one conv of D that pads with zeros, as the shipped model was trained):
    # zeros lets the coarsest scale, whose patch is the whole tile, tell where the tile ends; reflect does not
    head_padding: Literal["zeros", "reflect"] = "zeros"

    @property
    def stride_px(self) -> int:
        """Distance between neighbouring patches in px (``patch_stride_px``, 0 meaning ``patch_px``)."""
        return self.patch_stride_px or self.patch_px


# ----------------------------------------------------------------- training


@dataclasses.dataclass(frozen=True)
class Optim:
    """Adam with a learning-rate schedule; paper: lr 2e-4, betas (0.5, 0.999), x0.1 every 300 steps.

    ``schedule``: ``step`` multiplies the rate by ``lr_gamma`` every ``lr_step`` steps (the
    paper's); ``linear`` keeps it constant up to step ``decay_from``, then lowers it linearly to
    zero at the phase's last step (pix2pix's schedule); a run stopped before ``decay_from`` (``--steps``)
    trains at the constant rate.
    """

    lr: float = 2e-4
    betas: tuple[float, float] = (0.5, 0.999)
    lr_step: int = 300
    lr_gamma: float = 0.1
    schedule: Literal["step", "linear"] = "step"
    decay_from: int = 0  # linear only


@dataclasses.dataclass(frozen=True)
class Phase:
    """One training phase (autoencoder pretraining or cGAN training)."""

    steps: int = 1000
    batch_size: int = 8  # per process; under DDP the global batch is batch_size x world size
    optim: Optim = Optim()
    log_every: int = 1  # rows of losses.csv
    sample_every: int = 100  # a sample grid PNG every N steps (0: never)
    checkpoint_every: int = 100  # last.pt every N steps (also at the end and on SIGINT/SIGTERM)
    eval_every: int = 50  # autoencoder only: held-out L2, keeps best.pt
    l1_weight: float = 0.0  # cGAN only: weight of an L1 term added to L_G; 0 = the paper
    cldice_weight: float = 0.0  # cGAN only: weight of 1 - clDice(G(F), y) added to L_G (topology); 0 = the paper
    ema_decay: float = 0.0  # cGAN only: keep an exponential moving average of G's weights; 0 = off (the paper)
    # cGAN only: every N steps score G's layouts on held-out tiles (streetlib.quality.validation_score),
    # append them to validation.csv and keep the best as best.pt; 0 = never
    validate_every: int = 0
    snapshot_every: int = 0  # cGAN only: keep the networks every N steps as snapshots/step_NNNNNN.pt (for choosing later); 0 = never
    # cGAN only: weight of pix2pixHD's feature matching in L_G (L1 between D's activations on the real tile and on
    # G's, every block of every scale); 0 = the paper
    feature_matching_weight: float = 0.0
    # cGAN only: match each block's per-channel mean over the tile instead of every position (the amount of
    # what D sees, not where: per position an empty tile costs less than a real layout moved by 32 px)
    feature_matching_pool: bool = False
    # cGAN only: weight of the diversity-sensitive term (Yang et al. 2019): L_G -= weight * min(mean |G(F, z1) -
    # G(F, z2)| / mean |z1 - z2|, diversity_cap); needs generator.latent_channels > 0; 0 = off
    diversity_weight: float = 0.0
    diversity_cap: float = 0.5
    # cGAN only: measure the diversity per street instead (streetlib.train.losses.street_disagreement, per tile:
    # the share of the two samples' street mass they do not share, capped per tile), which more streets as such do not raise
    diversity_per_street: bool = False
    # cGAN only: weight of L1 between the street share of G's tile and of the real one over cells of
    # density_cell_px (streetlib.train.losses.density_loss: how much street, not where); 0 = the paper
    density_weight: float = 0.0
    density_cell_px: int = 16
    # cGAN only: weight of L1 between the share of G's pixels that are junctions and the real tile's, per tile
    # (streetlib.train.losses.junction_loss: how many junctions, not where), a street leaving a pixel
    # when it runs on for junction_reach_px pixels; 0 = the paper
    junction_weight: float = 0.0
    junction_reach_px: int = 5
    # cGAN only: hold the junctions per street pixel instead of per tile pixel, so that the term pays for
    # branching the street the tile has, not for more street (measured: it adds unbranched street where a
    # tile has too many junctions per street pixel; docs/design.md)
    junction_per_street: bool = False
    # cGAN only: weight of the street missing on the cheapest paths that would join G's pieces, where they come
    # within bridge_reach_px of its largest piece, to that piece, on the tiles whose real largest piece holds
    # more of their street (streetlib.train.losses.bridge_loss); 0 = the paper
    bridge_weight: float = 0.0
    bridge_reach_px: float = 12.0
    # cGAN only: weight of G's street on the water it is shown where the paired real tile has none (bridges stay
    # free; streetlib.train.losses.water_loss); 0 = the paper
    water_weight: float = 0.0
    # cGAN only, with generator.street_share_input: the share of items for which G is not told the paired tile's
    # street share (so that a model asked for none still draws what the conditions say)
    street_share_dropout: float = 0.5
    # cGAN only, with generator.street_share_input and density_weight: extra weight of the street-share term on
    # the items told their share, so that a G told the amount draws it against the other terms (the junction
    # term adds street); 0 = every item alike
    told_density_weight: float = 0.0


@dataclasses.dataclass(frozen=True)
class Loader:
    workers: int = 0  # DataLoader worker processes (0: load in the training process)
    augment: bool = True  # flips and 90-degree rotations, seeded per (seed, epoch, tile)
    # with augment, rotate by any angle instead, cut from the tile and its stride neighbours
    # (streetlib.tileset.rotate_context); items whose neighbours do not cover the turned tile keep
    # the 90-degree rotation. Right angles alone keep the training set's north-facing grids (docs/design.md)
    any_angle: bool = False
    select_split: str = "test"  # held-out split for keeping the best autoencoder (paper: test set)
    sample_tiles: int = 4  # held-out tiles shown in sample grids
    validation_tiles: int = 160  # held-out tiles (spread evenly over select_split) that validate_every scores
    # training tiles need at least this share of pixels in a land-use class other than "other": a tile
    # whose land use is unmapped would teach G that "other" stands for its streets (0: keep every tile)
    min_landuse_mapped: float = 0.0
    # share of training items whose land use is erased (every class but water and parkland becomes "other", which
    # the encoding then reads as unknown), as on a city whose land-use polygons nobody drew; only items with people
    # living on them, so that G learns unknown land's streets from the population instead of from the outlines
    # (streetlib.train.data.erase_landuse); 0 = off
    landuse_dropout: float = 0.0
    # training targets with a soft background, -min(d / reach, 1) at d px from the nearest street
    # pixel, in place of the binary -1 (streetlib.encoding.streets_to_target); 0 = binary, the paper
    target_reach_px: float = 0.0


@dataclasses.dataclass(frozen=True)
class Precision:
    """CUDA only (ignored on CPU): bf16 autocast and channels_last memory format."""

    bf16: bool = True
    channels_last: bool = True


@dataclasses.dataclass(frozen=True)
class Profile:
    """A whole training profile: data, networks, both phases."""

    name: str
    tile_size_px: int = 512  # paper: 512
    seed: int = 0
    data: str = ""  # dataset directory (overridable with --data)
    run: str = ""  # run directory (overridable with --run); default runs/<name>
    device: Literal["auto", "cpu", "cuda"] = "auto"
    threads: int = 0  # torch.set_num_threads for training; 0 keeps torch's default (one per core)
    encoding: Encoding = Encoding()
    autoencoder: AutoencoderOptions = AutoencoderOptions()
    generator: GeneratorOptions = GeneratorOptions()
    discriminator: DiscriminatorOptions = DiscriminatorOptions()
    train_autoencoder: Phase = Phase()
    train_cgan: Phase = Phase()
    loader: Loader = Loader()
    precision: Precision = Precision()
    source_path: str = ""  # filled in by load_profile

    def __post_init__(self) -> None:
        where = f"profile {self.source_path or self.name}"
        if self.tile_size_px < 8 or self.tile_size_px % 8:
            raise StreetlibError(f"{where}: tile_size_px must be a positive multiple of 8, got {self.tile_size_px}")
        for phase in ("train_autoencoder", "train_cgan"):
            p = getattr(self, phase)
            if p.steps < 0 or p.batch_size < 1:
                raise StreetlibError(f"{where}: {phase}.steps must be >= 0 and batch_size >= 1")
            if p.optim.lr_step < 1 or not 0 < p.optim.lr_gamma <= 1:
                raise StreetlibError(f"{where}: {phase}.optim.lr_step must be >= 1 and lr_gamma in (0, 1]")
            if p.optim.decay_from < 0:
                raise StreetlibError(f"{where}: {phase}.optim.decay_from must be >= 0, got {p.optim.decay_from}")
            if min(p.log_every, p.checkpoint_every, p.eval_every) < 1 or min(p.sample_every, p.validate_every, p.snapshot_every) < 0:
                raise StreetlibError(f"{where}: {phase}: log/checkpoint/eval_every must be >= 1, sample/validate/snapshot_every >= 0")
            if min(p.l1_weight, p.cldice_weight, p.feature_matching_weight, p.diversity_weight, p.density_weight,
                   p.junction_weight, p.bridge_weight, p.water_weight) < 0 or p.diversity_cap <= 0 or p.density_cell_px < 1 or p.junction_reach_px < 2 \
                    or (p.diversity_per_street and p.diversity_cap > 1):
                raise StreetlibError(f"{where}: {phase}: l1, cldice, feature_matching, diversity, density, junction, "
                                     "bridge and water weights must be >= 0, diversity_cap > 0 (at most 1 with diversity_per_street, "
                                     "a share), density_cell_px >= 1 and junction_reach_px >= 2")
            if not (p.bridge_reach_px >= 1 and math.isfinite(p.bridge_reach_px)):
                raise StreetlibError(f"{where}: {phase}.bridge_reach_px must be a distance >= 1 in pixels, "
                                     f"got {p.bridge_reach_px}")
            if not 0 <= p.street_share_dropout <= 1:
                raise StreetlibError(f"{where}: {phase}.street_share_dropout must be in [0, 1]")
            if p.told_density_weight < 0:
                raise StreetlibError(f"{where}: {phase}.told_density_weight must be >= 0 (0 = off)")
            if not 0 <= p.ema_decay < 1:
                raise StreetlibError(f"{where}: {phase}.ema_decay must be in [0, 1) (0 turns the average off)")

        if not 0.0 <= self.loader.landuse_dropout <= 1.0:
            raise StreetlibError(f"{where}: loader.landuse_dropout must be in [0, 1], got {self.loader.landuse_dropout}")
        if not (self.loader.target_reach_px >= 0 and math.isfinite(self.loader.target_reach_px)):
            raise StreetlibError(f"{where}: loader.target_reach_px must be a distance >= 0 in pixels (0 = binary "
                                 f"targets), got {self.loader.target_reach_px}")
        if self.loader.landuse_dropout > 0 and self.encoding.unmapped_below <= 0:
            raise StreetlibError(f"{where}: loader.landuse_dropout needs encoding.unmapped_below > 0 (erased land use "
                                 "must read as unknown, not as open land)")
        if min(self.discriminator.input_noise, self.discriminator.input_blur_px) < 0:
            raise StreetlibError(f"{where}: discriminator.input_noise and input_blur_px must be >= 0 (0 = off)")
        if self.train_cgan.density_weight > 0 and self.tile_size_px % self.train_cgan.density_cell_px:
            raise StreetlibError(f"{where}: train_cgan.density_cell_px ({self.train_cgan.density_cell_px}) must divide "
                                 f"tile_size_px ({self.tile_size_px})")
        if self.train_cgan.told_density_weight > 0 and not (self.generator.street_share_input
                                                             and self.train_cgan.density_weight > 0):
            raise StreetlibError(f"{where}: train_cgan.told_density_weight needs generator.street_share_input (items "
                                 "told their share) and train_cgan.density_weight > 0 (the term it weighs)")
        if self.train_cgan.diversity_weight > 0 and self.generator.latent_channels < 1:
            raise StreetlibError(f"{where}: train_cgan.diversity_weight needs generator.latent_channels >= 1 "
                                 "(a term on two latent codes needs a latent code)")

    @property
    def generator_input_channels(self) -> int:
        """Channels G and D read per cell of F_s: F_s's, plus the encoded bands with ``generator.condition_bands``,
        plus two with ``generator.street_share_input``."""
        return (self.autoencoder.feature_channels + (self.encoding.channels if self.generator.condition_bands else 0)
                + (2 if self.generator.street_share_input else 0))

    def replace(self, **changes: Any) -> Profile:
        return dataclasses.replace(self, **changes)


def load_profile(path: str | Path) -> Profile:
    """Read and validate a training profile YAML (e.g. ``configs/sample.yaml``).

    A profile may start from another with ``extends: OTHER.yaml`` (a path
    relative to the profile's own file) and give only what differs: mappings
    merge key by key, any other value (lists included) replaces the base's.
    """
    profile = from_dict(Profile, _profile_data(Path(path), ()), where=f"profile {path}")
    return dataclasses.replace(profile, source_path=str(path))


def _profile_data(path: Path, chain: tuple[Path, ...]) -> Any:
    data = read_yaml(path, what="profile")
    if not isinstance(data, dict) or "extends" not in data:
        return data
    data = dict(data)
    base = path.parent / str(data.pop("extends"))
    if base.resolve() in chain + (path.resolve(),):
        raise StreetlibError(f"profile {path}: 'extends: {base}' leads back to itself")
    return _merge(_profile_data(base, chain + (path.resolve(),)), data)


def _merge(base: Any, override: dict[str, Any]) -> dict[str, Any]:
    if not isinstance(base, dict):
        return override
    merged = dict(base)
    for key, value in override.items():
        merged[key] = _merge(base[key], value) if isinstance(value, dict) and isinstance(base.get(key), dict) else value
    return merged


def profile_to_dict(profile: Profile) -> dict[str, Any]:
    """Plain JSON-able dict (tuples become lists) that :func:`profile_from_dict` reads back."""
    data = dataclasses.asdict(profile)
    data.pop("source_path", None)
    return json.loads(json.dumps(data))


def profile_from_dict(data: dict[str, Any], *, where: str) -> Profile:
    return from_dict(Profile, data, where=where)


def architecture(profile: Profile) -> dict[str, Any]:
    """The part of a profile that decides tensor shapes and what the input bands mean (compared on resume).

    Which land counts as unknown (``encoding.unmapped_below``, ``unmapped_window_px``) is left out:
    it changes no band, only which pixels are all zero in the land-use bands, and a trained model
    can be taught it by resuming (benchmarks/profiles/world_unknown_finetune.yaml). So is the
    padding of the encoder's last conv (``autoencoder.output_padding``) and of D's head
    (``discriminator.head_padding``), which have no weights.
    """
    data = profile_to_dict(profile)
    out = {key: data[key] for key in ("tile_size_px", "encoding", "autoencoder", "generator", "discriminator")}
    out["encoding"] = {k: v for k, v in out["encoding"].items() if k not in ("unmapped_below", "unmapped_window_px")}
    out["autoencoder"] = {k: v for k, v in out["autoencoder"].items() if k != "output_padding"}
    out["discriminator"] = {k: v for k, v in out["discriminator"].items() if k != "head_padding"}
    return out
