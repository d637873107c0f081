"""The conditional GAN: G and D trained with the paper's least-squares losses on F_s of the frozen encoder.

Paper ("Implementation Details"): the encoder of A is frozen; each step is
one D step on L_D, then one G step on L_G.

Run directory ``runs/NAME/cgan/``: ``config.yaml``, ``losses.csv`` (step,
seconds, lr, loss_d, loss_g, d_real, d_fake, l1), ``last.pt`` (self-contained:
it holds the frozen encoder too, and with ``train_cgan.ema_decay > 0`` the
moving average of G that synthesis uses), ``samples/step_NNNNNN.png``
(conditions, real, G(F_s) without and with dropout), with ``validate_every``
``validation.csv`` and ``best.pt`` (the best validation score), with ``snapshot_every``
``snapshots/step_NNNNNN.pt`` (the networks, to choose from later), and for
multi-process runs ``ddp_sync.json`` (per-rank parameter fingerprints at the end).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Mapping
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn

from streetlib import legend
from streetlib.encoding import landuse_mask, target_to_streets
from streetlib.errors import StreetlibError
from streetlib.nn import define_discriminator, define_generator
from streetlib.nn.generator import Generator
from streetlib.profile import DiscriminatorOptions, Profile, architecture, profile_to_dict
from streetlib.tileset import load_manifest
from streetlib.train.checkpoint import (
    AUTOENCODER,
    CGAN,
    CHECKPOINT_FORMAT,
    check_same_architecture,
    checkpoint_profile,
    freeze,
    frozen_encoder,
    load_checkpoint,
    load_encoder,
    load_matching,
    load_weights,
    reads_like,
    rng_state,
    save_checkpoint,
    set_rng_state,
)
from streetlib.train.data import heldout_batch, make_loader
from streetlib.train.distributed import cpu_threads, process_group, run_lock, sync_report, unwrap, wrap
from streetlib.train.loop import (
    LoopState,
    LossLog,
    TrainResult,
    as_profile,
    fast_forward,
    make_optimizer,
    precision,
    resolve_device,
    resolve_run,
    resumable,
    run_loop,
    seed_everything,
    write_config,
)
from streetlib.train.losses import (
    bridge_loss,
    cldice_loss,
    density_loss,
    diversity_ratio,
    feature_matching_loss,
    gaussian_blur,
    junction_loss,
    lsgan_discriminator_loss,
    lsgan_generator_loss,
    street_disagreement,
    water_loss,
)


def train_cgan(
    config: Profile | str | Path | Mapping[str, Any],
    *,
    data: str | Path | None = None,
    run: str | Path | None = None,
    device: str | None = None,
    resume: bool = False,
    steps: int | None = None,
    autoencoder: str | Path | None = None,
    init_from: str | Path | None = None,
    progress: bool = True,
    discriminator: Callable[[int, DiscriminatorOptions, int], nn.Module] = define_discriminator,
    generator_loss: Callable[[torch.Tensor], torch.Tensor] = lsgan_generator_loss,
) -> TrainResult:
    """Train G and D with the paper's least-squares losses on F_s of the frozen encoder.

    Each step: one D step on L_D (real and fake tiles in one batch), then one
    G step on L_G (+ ``l1_weight`` x L1(G(F), y); the weight is 0 by default,
    which is the paper). With ``ema_decay`` > 0 a moving average of G's
    weights is kept beside G (:func:`generator_average`) and saved as
    ``generator_ema``, which synthesis loads by default.

    Parameters
    ----------
    config, data, run, device, resume, steps, progress : as :func:`train_autoencoder`
    autoencoder : checkpoint of A (default ``<run>/autoencoder/best.pt``); its
        encoding and autoencoder options must match the profile's
    init_from : a cGAN checkpoint to start from instead of A alone: its encoder, and its G, G's
        average and D wherever the profile's networks have the same parts
        (:func:`~streetlib.train.checkpoint.load_matching`; new parts such as a latent code or
        coarser D scales start fresh), at its step with fresh optimizers; ignored on ``resume``
    discriminator : builds D from (feature channels, the profile's discriminator options, tile
        size); default the PatchGAN of :mod:`streetlib.nn.discriminator`
    generator_loss : L_G from D's scores of the fakes (default the paper's eq. (2)); a variant
        may add terms that read D's state after that forward (``benchmarks/cgan_variants.py``)

    Returns
    -------
    TrainResult; ``last`` is the self-contained checkpoint :func:`streetlib.synthesize.synthesize` reads.
    """
    profile, data_dir, run_dir = resolve_run(as_profile(config), data, run, device, steps, CGAN)
    with process_group(profile.device) as process, cpu_threads(profile, process), run_lock(run_dir / CGAN, process):
        return _train_cgan(profile, profile.train_cgan, data_dir, run_dir, process, resume, progress, autoencoder,
                           init_from, discriminator, generator_loss)


def _train_cgan(profile, phase, data_dir, run_dir, process, resume, progress, autoencoder, init_from, define_d,
                generator_loss) -> TrainResult:
    started = time.perf_counter()
    out = run_dir / CGAN
    device = resolve_device(profile.device, local_rank=process.local_rank)
    autocast, fmt = precision(profile, device)
    last = out / "last.pt"
    seed_everything(profile.seed)
    generator = define_generator(profile.generator_input_channels, profile.generator, profile.tile_size_px)
    discriminator = define_d(profile.generator_input_channels, profile.discriminator, profile.tile_size_px)
    if phase.diversity_weight > 0 and process.world > 1:
        raise StreetlibError("train_cgan.diversity_weight runs a second G forward per step, which "
                             "DistributedDataParallel does not allow; train it in one process")
    resume = resumable(last, resume)
    payload = load_checkpoint(last, kind=CGAN) if resume else None
    start = load_checkpoint(init_from, kind=CGAN) if init_from and payload is None else None
    if payload is not None:
        check_same_architecture(profile, payload, last)
        encoder = frozen_encoder(payload["models"]["encoder"], profile, path=last)
    elif start is not None:
        theirs = architecture(checkpoint_profile(start, init_from))
        ours = architecture(profile)
        for key in ("tile_size_px", "encoding", "autoencoder"):
            if theirs[key] != ours[key]:
                raise StreetlibError(f"--init-from {init_from} was trained with a different {key} than profile "
                                     f"{profile.name}; start from a checkpoint of the same encoder")
        encoder = frozen_encoder(start["models"]["encoder"], profile, path=init_from)
    else:
        ae_path = Path(autoencoder or run_dir / AUTOENCODER / "best.pt")
        if not ae_path.is_file():
            raise StreetlibError(f"no autoencoder checkpoint at {ae_path}; run `streetlib train autoencoder` first")
        encoder, ae_profile = load_encoder(ae_path)
        for key in ("encoding", "autoencoder", "tile_size_px"):
            if getattr(ae_profile, key) != getattr(profile, key):
                raise StreetlibError(
                    f"autoencoder {ae_path} was trained with a different {key} than profile {profile.name}; "
                    "train the autoencoder with this profile first"
                )
        reads_like(encoder, profile)
    encoder.to(device=device, memory_format=fmt)
    generator.to(device=device, memory_format=fmt)
    discriminator.to(device=device, memory_format=fmt)
    opt_g, sched_g = make_optimizer(generator, phase)
    opt_d, sched_d = make_optimizer(discriminator, phase)
    average = generator_average(generator, phase.ema_decay)
    state, best_score = LoopState(0, started=started), math.inf
    if payload is not None:
        load_weights(generator, payload["models"]["generator"], path=last, name="generator")
        if average is not None and "generator_ema" in payload["models"]:
            load_weights(average.module, payload["models"]["generator_ema"], path=last, name="generator_ema")
            average.n_averaged.fill_(int(payload["extra"]["ema_updates"]))
        load_weights(discriminator, payload["models"]["discriminator"], path=last, name="discriminator")
        if payload["optimizers"]:
            opt_g.load_state_dict(payload["optimizers"]["generator"])
            opt_d.load_state_dict(payload["optimizers"]["discriminator"])
        else:  # a resume state without Adam's moments (export_resume_state): they are rebuilt as training goes
            warnings.warn(f"{last} holds no optimizer state: Adam starts afresh from its weights", stacklevel=2)
        # the schedule is the profile's, put at the checkpoint's step: loading the saved scheduler would
        # bring back its LinearDecay's old end, so a resume that changes steps or decay_from kept the old one
        fast_forward(sched_g, int(payload["step"]))
        fast_forward(sched_d, int(payload["step"]))
        state.step, state.seconds0 = int(payload["step"]), float(payload["extra"]["seconds"])
        best_score = float(payload["extra"].get("best_score", math.inf))
        set_rng_state(payload["rng"])
    elif start is not None:
        models = start["models"]
        new = load_matching(generator, models["generator"], path=init_from, name="generator")
        if average is not None:
            load_matching(average.module, models.get("generator_ema", models["generator"]), path=init_from,
                          name="generator_ema")
            average.n_averaged.fill_(int(start["extra"].get("ema_updates", 1)))
        if "discriminator" in models:
            new += load_matching(discriminator, models["discriminator"], path=init_from, name="discriminator")
        else:  # an exported model (streetlib export) keeps only what sampling needs
            new.append("discriminator")
        if new and process.main:
            parts = sorted({key.split(".")[0] for key in new})
            print(f"started from {init_from} at step {start['step']}; new or widened: {', '.join(parts)}")
        fast_forward(sched_g, int(start["step"]))
        fast_forward(sched_d, int(start["step"]))
        state.step, state.seconds0 = int(start["step"]), float(start["extra"].get("seconds", 0.0))
    if process.rank > 0:
        seed_everything(profile.seed + 7919 * process.rank + state.step)
    shown = heldout_batch(profile, data_dir, profile.loader.select_split, profile.loader.sample_tiles) if process.main else None
    g, d = wrap(generator, process, device), wrap(discriminator, process, device)
    log = None
    if process.main:
        write_config(out, profile)
        columns = ["step", "seconds", "lr", "loss_d", "loss_g", "d_real", "d_fake", "l1"]
        columns += [name for name, weight in (("cldice", phase.cldice_weight), ("feature_matching",
                    phase.feature_matching_weight), ("diversity", phase.diversity_weight), ("density", phase.density_weight),
                    ("junctions", phase.junction_weight), ("bridges", phase.bridge_weight),
                    ("told_density", phase.told_density_weight), ("water", phase.water_weight)) if weight > 0]
        log = LossLog(out / "losses.csv", columns, resume_step=state.step if resume else None)
    validation = Validation(profile, data_dir, out, resume_step=state.step if resume else None) \
        if process.main and phase.validate_every else None
    sampled = generator if average is None else average.module  # what synthesis will load

    def payload_now() -> dict[str, Any]:
        models = {"encoder": encoder.state_dict(), "generator": generator.state_dict(),
                  "discriminator": discriminator.state_dict()}
        extra = {"seconds": state.seconds(), "best_score": best_score}
        if average is not None:
            models["generator_ema"] = average.module.state_dict()
            extra["ema_updates"] = int(average.n_averaged)
        return {
            "format": CHECKPOINT_FORMAT, "kind": CGAN, "step": state.step, "config": profile_to_dict(profile),
            "models": models,
            "optimizers": {"generator": opt_g.state_dict(), "discriminator": opt_d.state_dict()},
            "rng": rng_state(), "world_size": process.world, "extra": extra,
        }

    def step_fn(batch) -> tuple[dict[str, float], float]:
        cond = batch["condition"].to(device, non_blocking=True).contiguous(memory_format=fmt)
        real = batch["target"].to(device, non_blocking=True).contiguous(memory_format=fmt)
        water = landuse_mask(cond, legend.WATER, profile.encoding).unsqueeze(1) if phase.water_weight > 0 else None
        result = cgan_step(encoder, g, d, opt_g, opt_d, cond, real, autocast=autocast, l1_weight=phase.l1_weight,
                           cldice_weight=phase.cldice_weight, input_noise=profile.discriminator.input_noise,
                           input_blur_px=profile.discriminator.input_blur_px,
                           feature_matching_weight=phase.feature_matching_weight,
                           feature_matching_pool=phase.feature_matching_pool,
                           diversity_weight=phase.diversity_weight, diversity_cap=phase.diversity_cap,
                           diversity_per_street=phase.diversity_per_street,
                           density_weight=phase.density_weight, density_cell_px=phase.density_cell_px,
                           junction_weight=phase.junction_weight, junction_reach_px=phase.junction_reach_px,
                           junction_per_street=phase.junction_per_street, bridge_weight=phase.bridge_weight,
                           bridge_reach_px=phase.bridge_reach_px,
                           street_share_dropout=phase.street_share_dropout,
                           told_density_weight=phase.told_density_weight, water_weight=phase.water_weight,
                           water=water, generator_loss=generator_loss)
        lr = opt_g.param_groups[0]["lr"]
        sched_g.step()
        sched_d.step()
        if average is not None:
            average.update_parameters(generator)
        return {k: float(v) for k, v in result.items()}, lr

    def sample_grid() -> None:
        import matplotlib.pyplot as plt

        from streetlib.plot import plot_cgan_samples, save_figure

        rate = profile.generator.train_dropout
        plain, dropped = sample_rasters(encoder, sampled, shown["condition"], rate, seed=profile.seed, device=device, fmt=fmt)
        fig = plot_cgan_samples(target_to_streets(shown["target"]), plain, dropped, shown["landuse"].numpy(), shown["ids"],
                                rate=rate, step=state.step)
        save_figure(fig, out / "samples" / f"step_{state.step:06d}.png", dpi=80)
        plt.close(fig)

    validated_step, validated_scores = -1, {}  # the latest validation, for a snapshot of the same step

    def validate() -> None:
        nonlocal best_score, validated_step, validated_scores
        validated_step, validated_scores = state.step, validation.run(encoder, sampled, device, state.step, state.seconds())
        if validated_scores["score"] < best_score:
            best_score = validated_scores["score"]
            now = payload_now()
            save_checkpoint(out / "best.pt", {**now, "optimizers": {}, "extra": {**now["extra"], "validation": validated_scores}})

    def snapshot() -> None:
        now = payload_now()
        extra = {**now["extra"], "validation": validated_scores} if validated_step == state.step else now["extra"]
        save_checkpoint(out / "snapshots" / f"step_{state.step:06d}.pt", {**now, "optimizers": {}, "extra": extra})

    generator.train()
    discriminator.train()
    try:
        run_loop(
            desc="cgan", batches=make_loader(profile, phase, data_dir, process, state.step, phase.steps),
            state=state, phase=phase, step_fn=step_fn, payload=payload_now, last=last, log=log, process=process,
            device=device, hooks=[(phase.sample_every, sample_grid), (phase.validate_every if validation else 0, validate),
                                  (phase.snapshot_every, snapshot)],
            postfix=lambda values: {"d": f"{values['loss_d']:.3f}", "g": f"{values['loss_g']:.3f}"}, progress=progress,
        )
        if process.main and not last.exists():
            save_checkpoint(last, payload_now())
    finally:
        if log is not None:
            log.close()
        if validation is not None:
            validation.close()
    sync_report({"generator": generator, "discriminator": discriminator}, process, out)
    return TrainResult(CGAN, out, last, None, out / "losses.csv", state.step, time.perf_counter() - started)


class Validation:
    """``validate_every``: G's layouts on held-out tiles scored (:func:`streetlib.quality.validation_score`),
    one row of ``validation.csv`` per evaluation."""

    def __init__(self, profile: Profile, data: Path, out: Path, *, resume_step: int | None):
        from streetlib.metrics import PAPER_METRICS
        from streetlib.quality import raster_scores
        from streetlib.tileset import read_tile, tile_areas, tile_ids

        manifest = load_manifest(data)
        ids = tile_ids(manifest, profile.loader.select_split)
        if not ids:
            raise StreetlibError(f"validate_every: dataset {data} has no tiles in split {profile.loader.select_split!r}")
        picks = np.unique(np.linspace(0, len(ids) - 1, min(profile.loader.validation_tiles, len(ids))).round().astype(int))
        chosen = [ids[int(i)] for i in picks]
        self.tiles = [read_tile(data, i, manifest) for i in chosen]
        self.areas = tile_areas(manifest, chosen)
        self.real_rows = [raster_scores(t.streets, t, seed=profile.seed + i) for i, t in enumerate(self.tiles)]
        self.profile = profile
        self.columns = ["step", "seconds", "score", "area_balanced_score", "ks", "largest_piece_median",
                        "junction_free_share", "dead_end_ratio",
                        "water_share_of_streets", "street_share_parkland", "street_share_residential", "explained_share",
                        *(f"{kind}_{m}" for kind in ("w1", "synthesized_mean") for m in PAPER_METRICS)]
        self.log = LossLog(out / "validation.csv", self.columns, resume_step=resume_step)

    def run(self, encoder: nn.Module, generator: Generator, device: torch.device, step: int, seconds: float) -> dict[str, Any]:
        from streetlib.quality import validation_score
        from streetlib.synthesize import Synthesizer

        synth = Synthesizer(encoder, generator, self.profile, device, Path("training"))
        scores = validation_score(synth, self.tiles, seed=self.profile.seed, real_rows=self.real_rows, areas=self.areas)
        self.log.write({"step": step, "seconds": seconds, **{k: scores.get(k) for k in self.columns[2:]}})
        # plain floats: the best checkpoint holds them and loads with weights_only=True
        return {k: float(v) for k, v in scores.items() if isinstance(v, (int, float, np.number))}

    def close(self) -> None:
        self.log.close()


def generator_average(generator: Generator, decay: float) -> AveragedModel | None:
    """An exponential moving average of G's weights (``None`` for ``decay`` 0: off, the paper).

    GAN weights oscillate around what the two players agree on; the average
    over the last ~1 / (1 - decay) steps is a steadier generator than the
    last step's (Karras et al. 2018, Yazici et al. 2019). The first update
    copies G; buffers (BatchNorm statistics) follow G instead of being averaged.
    ``average.module`` is the averaged generator.
    """
    if decay <= 0:
        return None
    average = AveragedModel(generator, multi_avg_fn=get_ema_multi_avg_fn(decay), use_buffers=False)
    return freeze(average)


def cgan_step(
    encoder: nn.Module,
    g: nn.Module,
    d: nn.Module,
    opt_g: torch.optim.Optimizer,
    opt_d: torch.optim.Optimizer,
    cond: torch.Tensor,
    real: torch.Tensor,
    *,
    autocast=nullcontext,
    l1_weight: float = 0.0,
    cldice_weight: float = 0.0,
    input_noise: float = 0.0,
    input_blur_px: float = 0.0,
    feature_matching_weight: float = 0.0,
    feature_matching_pool: bool = False,
    diversity_weight: float = 0.0,
    diversity_cap: float = 0.5,
    diversity_per_street: bool = False,
    density_weight: float = 0.0,
    density_cell_px: int = 16,
    junction_weight: float = 0.0,
    junction_reach_px: int = 5,
    junction_per_street: bool = False,
    bridge_weight: float = 0.0,
    bridge_reach_px: float = 12.0,
    street_share_dropout: float = 0.5,
    told_density_weight: float = 0.0,
    water_weight: float = 0.0,
    water: torch.Tensor | None = None,
    generator_loss: Callable[[torch.Tensor], torch.Tensor] = lsgan_generator_loss,
) -> dict[str, torch.Tensor]:
    """One training step of the cGAN: one D step, then one G step (the paper's alternation).

    Parameters
    ----------
    encoder : the frozen encoder of A (eval mode, no gradients)
    g, d : generator and discriminator (plain or DistributedDataParallel-wrapped), train mode
    cond : (B, C_in, S, S) encoded conditions; real : (B, 1, S, S) street targets in [-1, 1]
    autocast : context factory (bf16 autocast on CUDA, else a no-op)
    l1_weight : weight of the optional L1(G(F), y) term in L_G (0 = the paper)
    cldice_weight : weight of the optional 1 - clDice(G(F), y) term in L_G
        (:func:`streetlib.train.losses.cldice_loss`: street connectivity against the paired tile; 0 = the paper)
    input_noise : std of Gaussian noise added to every image D sees, real and fake
        (instance noise; 0 = the paper). Real streets are exactly -1/+1, which tanh only
        reaches in saturation: without noise D can tell fakes by their exactness and push
        G into saturated tanh units whose gradients vanish.
    input_blur_px : std (px) of a Gaussian blur of every image D sees, before the noise (0 = the paper):
        blurred, a real stroke and G's have the same soft profile, so D must judge the layout
    feature_matching_weight : weight of L1 between D's activations on the real tile and on G's
        (:func:`streetlib.train.losses.feature_matching_loss`; 0 = the paper)
    feature_matching_pool : match each block's per-channel means over the tile instead of every position
    diversity_weight, diversity_cap : the diversity-sensitive term: L_G -= weight *
        min(mean |G(F, z1) - G(F, z2)| / mean |z1 - z2|, cap), on the first half of the batch with
        a second latent code (G needs one; 0 = off). Without it a conditional G learns to ignore z
        (pix2pix's finding).
    diversity_per_street : measure it as :func:`streetlib.train.losses.street_disagreement` instead,
        capped per tile: L_G -= weight * mean over tiles of min(disagreement, cap)
    density_weight, density_cell_px : weight of the street-share term
        (:func:`streetlib.train.losses.density_loss` over cells of ``density_cell_px``; 0 = the paper)
    junction_weight, junction_reach_px, junction_per_street : weight of the junction term
        (:func:`streetlib.train.losses.junction_loss`, streets counted that run on for ``junction_reach_px``,
        junctions per tile pixel or per street pixel; 0 = the paper)
    bridge_weight, bridge_reach_px : weight of the bridge term (:func:`streetlib.train.losses.bridge_loss`: the
        street missing on the cheapest paths that would join G's pieces within ``bridge_reach_px`` to its
        largest piece, where the real tile's largest piece holds more of its street; 0 = the paper)
    street_share_dropout : where the encoder appends the street share asked for
        (``encoder.street_share_input``), the share of tiles not told their real tile's share
    told_density_weight : extra weight of the street-share term on the tiles told their share (its sum
        over those tiles over the batch size, so that the weight compares with ``density_weight``;
        with ``density_weight`` > 0 only)
    water_weight, water : weight of the water term (:func:`streetlib.train.losses.water_loss`) and the (B, 1, S, S)
        bool water G is shown (needed when the weight is > 0)
    generator_loss : L_G from D's scores of the fakes (default the paper's eq. (2)); with several
        scales, the mean over scales

    Returns
    -------
    detached scalar tensors ``loss_d``, ``loss_g``, ``d_real``, ``d_fake`` (mean patch
    scores of the finest scale in the D step), ``l1`` (mean |G(F) - y|, logged even when not
    trained on), and ``cldice``, ``feature_matching``, ``diversity``, ``density``, ``junctions``, ``bridges``, ``told_density``,
    ``water`` where those terms are on.
    """
    generator = unwrap(g)
    rich = feature_matching_weight > 0 or getattr(unwrap(d), "coarse", None) is not None
    share = None
    if getattr(encoder, "street_share_input", False):
        share = (real > 0).float().mean(dim=(1, 2, 3))
        untold = torch.rand(share.shape, device=share.device) < street_share_dropout
        share = torch.where(untold, torch.full_like(share, float("nan")), share)
    with torch.no_grad(), autocast():
        features = encoder(cond) if share is None else encoder(cond, share)
        z = generator.draw_latent(features) if diversity_weight > 0 else None
    with autocast():
        fake = g(features) if z is None else g(features, z)
    # D step on one batch [real; fake]. The G step scores the fakes inside the same kind of
    # batch, so D's BatchNorm normalises them alike in both steps (scoring fakes alone would
    # give G a different D from the one just trained).
    pair = torch.cat([features, features])

    def noisy(y: torch.Tensor) -> torch.Tensor:
        y = gaussian_blur(y, input_blur_px)
        return y + input_noise * torch.randn_like(y) if input_noise > 0 else y

    def judged(net: nn.Module, y: torch.Tensor) -> list[tuple[torch.Tensor, list[torch.Tensor]]]:
        with autocast():
            return net(noisy(y), pair, everything=True) if rich else [(net(noisy(y), pair), [])]

    halves = [scores.float().chunk(2) for scores, _ in judged(d, torch.cat([real, fake.detach()]))]
    loss_d = torch.stack([lsgan_discriminator_loss(r, f) for r, f in halves]).mean()
    opt_d.zero_grad(set_to_none=True)
    loss_d.backward()
    opt_d.step()
    # G step through the unwrapped D: D's gradients here are not all-reduced (opt_d zeroes them)
    scales = judged(unwrap(d), torch.cat([real, fake]))
    loss_g = torch.stack([generator_loss(scores.float().chunk(2)[1]) for scores, _ in scales]).mean()
    with torch.set_grad_enabled(l1_weight > 0):
        l1 = torch.mean(torch.abs(fake.float() - real))
    if l1_weight > 0:
        loss_g = loss_g + l1_weight * l1
    out = {}
    if cldice_weight > 0:
        street = (real > 0).float()  # the street mask, whatever the soft profile of the background
        topology = cldice_loss((fake.float() + 1) / 2, street)
        loss_g = loss_g + cldice_weight * topology
        out["cldice"] = topology.detach()
    if feature_matching_weight > 0:
        matching = feature_matching_loss([kept for _, kept in scales], pool=feature_matching_pool)
        loss_g = loss_g + feature_matching_weight * matching
        out["feature_matching"] = matching.detach()
    if density_weight > 0:
        per_tile = density_loss(fake, real, density_cell_px, per_tile=True)
        shortfall = per_tile.mean()
        loss_g = loss_g + density_weight * shortfall
        out["density"] = shortfall.detach()
        if told_density_weight > 0:  # the same term again on the tiles told their share (0 on the rest)
            held = torch.mean(per_tile * ~torch.isnan(share))
            loss_g = loss_g + told_density_weight * held
            out["told_density"] = held.detach()
    if junction_weight > 0:
        junctions = junction_loss(fake, real, junction_reach_px, per_street=junction_per_street)
        loss_g = loss_g + junction_weight * junctions
        out["junctions"] = junctions.detach()
    if bridge_weight > 0:
        bridges = bridge_loss(fake, real, bridge_reach_px)
        loss_g = loss_g + bridge_weight * bridges
        out["bridges"] = bridges.detach()
    if water_weight > 0:
        wet = water_loss(fake, real, water)
        loss_g = loss_g + water_weight * wet
        out["water"] = wet.detach()
    if diversity_weight > 0:
        half = max(1, len(fake) // 2)
        with torch.no_grad():
            z2 = generator.draw_latent(features[:half])
        with autocast():
            other = generator(features[:half], z2)
        if diversity_per_street:
            per_tile = street_disagreement(fake[:half], other)
            diversity, reward = per_tile.mean(), torch.clamp(per_tile, max=diversity_cap).mean()
        else:
            diversity = diversity_ratio(fake[:half], other, z[:half], z2)
            reward = torch.clamp(diversity, max=diversity_cap)
        loss_g = loss_g - diversity_weight * reward
        out["diversity"] = diversity.detach()
    opt_g.zero_grad(set_to_none=True)
    loss_g.backward()
    opt_g.step()
    d_real, d_fake = halves[0]
    return {"loss_d": loss_d.detach(), "loss_g": loss_g.detach(), "d_real": d_real.detach().mean(),
            "d_fake": d_fake.detach().mean(), "l1": l1.detach(), **out}


@torch.no_grad()
def sample_rasters(encoder: nn.Module, generator: Generator, conditions: torch.Tensor, rate: float, *, seed: int,
                   device: torch.device, fmt=torch.contiguous_format) -> tuple[np.ndarray, np.ndarray]:
    """G's rasters for encoded conditions (B, C, S, S) without dropout (seeded by ``seed``) and with
    dropout ``rate`` in all its dropout blocks (seeded by ``seed + 1``): two uint8 arrays (B, S, S), for
    the training sample grids."""
    features = encoder(conditions.to(device).contiguous(memory_format=fmt))
    # seeded even without dropout: a latent code is drawn too, and never from the RNG training draws from;
    # another seed for the second column, so a latent G's two columns show two codes, not one
    with generator.sampling(0.0, "none", torch.Generator(device=device).manual_seed(seed)):
        plain = target_to_streets(generator(features).float())
    with generator.sampling(rate, "all", torch.Generator(device=device).manual_seed(seed + 1)):
        dropped = target_to_streets(generator(features).float())
    return plain, dropped
