"""Autoencoder A: pretrained alone with the L2 reconstruction loss; the best model on a held-out split is kept.

Paper ("Implementation Details"): Adam (lr 2e-4, betas 0.5/0.999), lr x0.1
every 300 steps, the best model on a held-out set kept; then A is frozen for
the cGAN (:mod:`streetlib.train.cgan`).

Run directory ``runs/NAME/autoencoder/``: ``config.yaml`` (the resolved
profile), ``losses.csv`` (step, seconds, lr, l2 [, heldout_l2 on evaluation
steps]), ``best.pt`` (best held-out L2; what the cGAN phase reads), ``last.pt``
(everything needed to resume) and ``samples/step_NNNNNN.png`` (+ .pdf).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from streetlib.nn import define_autoencoder
from streetlib.nn.autoencoder import Autoencoder
from streetlib.profile import Profile, profile_to_dict
from streetlib.train.checkpoint import (
    AUTOENCODER,
    CHECKPOINT_FORMAT,
    check_same_architecture,
    load_checkpoint,
    load_weights,
    rng_state,
    save_checkpoint,
    set_rng_state,
)
from streetlib.train.data import heldout_batch, make_loader
from streetlib.train.distributed import cpu_threads, process_group, run_lock, sync_report, wrap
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


def train_autoencoder(
    config: Profile | str | Path | Mapping[str, Any],
    *,
    data: str | Path | None = None,
    run: str | Path | None = None,
    device: str | None = None,
    resume: bool = False,
    steps: int | None = None,
    progress: bool = True,
) -> TrainResult:
    """Pretrain autoencoder A with the L2 reconstruction loss; keep the best model on the held-out split.

    Parameters
    ----------
    config : a :class:`~streetlib.profile.Profile`, a profile YAML path, or a dict
    data, run, device : override the profile's ``data``, ``run`` and ``device``
    resume : continue from ``<run>/autoencoder/last.pt`` (same architecture required; from step 0,
        with a warning, when the run stopped before its first checkpoint)
    steps : total steps of the phase (overrides ``train_autoencoder.steps``)
    progress : show a tqdm bar

    Returns
    -------
    TrainResult; ``best`` is ``<run>/autoencoder/best.pt``, what :func:`train_cgan` reads.
    """
    profile, data_dir, run_dir = resolve_run(as_profile(config), data, run, device, steps, AUTOENCODER)
    phase = profile.train_autoencoder
    out = run_dir / AUTOENCODER
    with process_group(profile.device) as process, cpu_threads(profile, process), run_lock(out, process):
        return _train_autoencoder(profile, phase, data_dir, out, process, resume, progress)


def _train_autoencoder(profile, phase, data_dir, out, process, resume, progress) -> TrainResult:
    started = time.perf_counter()
    device = resolve_device(profile.device, local_rank=process.local_rank)
    autocast, fmt = precision(profile, device)
    seed_everything(profile.seed)
    model = define_autoencoder(profile.encoding.channels, profile.autoencoder, profile.tile_size_px)
    model.to(device=device, memory_format=fmt)
    opt, sched = make_optimizer(model, phase)
    state = LoopState(0, started=started)
    best, best_step = math.inf, -1
    last = out / "last.pt"
    resume = resumable(last, resume)
    if resume:
        payload = load_checkpoint(last, kind=AUTOENCODER)
        check_same_architecture(profile, payload, last)
        load_weights(model, payload["models"]["autoencoder"], path=last, name="autoencoder")
        opt.load_state_dict(payload["optimizers"]["autoencoder"])
        state.step, state.seconds0 = int(payload["step"]), float(payload["extra"]["seconds"])
        fast_forward(sched, state.step)  # the profile's schedule, as in the cGAN phase
        best, best_step = float(payload["extra"]["best"]), int(payload["extra"]["best_step"])
        set_rng_state(payload["rng"])
    if process.rank > 0:
        seed_everything(profile.seed + 7919 * process.rank + state.step)
    heldout = heldout_batch(profile, data_dir, profile.loader.select_split) if process.main else None
    shown = heldout_batch(profile, data_dir, profile.loader.select_split, profile.loader.sample_tiles) if process.main else None
    ddp_model = wrap(model, process, device)
    log = None
    if process.main:
        write_config(out, profile)
        log = LossLog(out / "losses.csv", ["step", "seconds", "lr", "l2", "heldout_l2"],
                      resume_step=state.step if resume else None)

    def payload() -> dict[str, Any]:
        return {
            "format": CHECKPOINT_FORMAT, "kind": AUTOENCODER, "step": state.step, "config": profile_to_dict(profile),
            "models": {"autoencoder": model.state_dict()},
            "optimizers": {"autoencoder": opt.state_dict()},
            "rng": rng_state(), "world_size": process.world,
            "extra": {"best": best, "best_step": best_step, "seconds": state.seconds()},
        }

    def evaluate() -> None:
        nonlocal best, best_step
        loss = heldout_l2(model, heldout["condition"], device=device, autocast=autocast, fmt=fmt)
        log.write({"step": state.step, "seconds": state.seconds(), "heldout_l2": loss})
        if loss < best:
            best, best_step = loss, state.step
            save_checkpoint(out / "best.pt", {
                "format": CHECKPOINT_FORMAT, "kind": AUTOENCODER, "step": state.step, "config": profile_to_dict(profile),
                "models": {"autoencoder": model.state_dict()}, "extra": {"heldout_l2": loss},
            })

    def sample_grid() -> None:
        import matplotlib.pyplot as plt

        from streetlib.plot import plot_reconstructions, save_figure

        was_training = model.training
        model.eval()
        with torch.no_grad():
            recon, _ = model(shown["condition"].to(device).contiguous(memory_format=fmt))
        model.train(was_training)
        fig = plot_reconstructions(condition_views(shown["condition"], profile),
                                   condition_views(recon.float().cpu(), profile), shown["ids"])
        fig.suptitle(f"autoencoder, step {state.step}: held-out tiles", fontsize=9)
        fig.tight_layout()
        save_figure(fig, out / "samples" / f"step_{state.step:06d}.png", dpi=80)
        plt.close(fig)

    def step_fn(batch) -> tuple[dict[str, float], float]:
        cond = batch["condition"].to(device, non_blocking=True).contiguous(memory_format=fmt)
        with autocast():
            recon, _ = ddp_model(cond)
        loss = F.mse_loss(recon.float(), cond)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        lr = opt.param_groups[0]["lr"]
        sched.step()
        return {"l2": float(loss.detach())}, lr

    model.train()
    try:
        run_loop(
            desc="autoencoder", batches=make_loader(profile, phase, data_dir, process, state.step, phase.steps),
            state=state, phase=phase, step_fn=step_fn, payload=payload, last=last, log=log, process=process,
            device=device, hooks=[(phase.eval_every, evaluate), (phase.sample_every, sample_grid)],
            postfix=lambda values: {"l2": f"{values['l2']:.4f}"}, progress=progress,
        )
        if process.main and state.step == phase.steps and not (out / "best.pt").exists():
            evaluate()  # zero-step runs and resumed-at-the-end runs still leave a best.pt
            save_checkpoint(last, payload())
    finally:
        if log is not None:
            log.close()
    sync_report({"autoencoder": model}, process, out)
    return TrainResult(AUTOENCODER, out, last, out / "best.pt", out / "losses.csv", state.step, time.perf_counter() - started)


@torch.no_grad()
def heldout_l2(model: Autoencoder, conditions: torch.Tensor, *, device: torch.device, autocast=nullcontext,
               fmt=torch.contiguous_format, batch_size: int = 16) -> float:
    """Mean squared reconstruction error of ``conditions`` (B, C, S, S) in eval mode (BatchNorm frozen)."""
    was_training = model.training
    model.eval()
    total, count = 0.0, 0
    for chunk in conditions.split(batch_size):
        x = chunk.to(device).contiguous(memory_format=fmt)
        with autocast():
            recon, _ = model(x)
        total += float(F.mse_loss(recon.float(), x, reduction="sum"))
        count += x.numel()
    model.train(was_training)
    return total / max(count, 1)


def condition_views(conditions: torch.Tensor, profile: Profile) -> list[dict[str, np.ndarray]]:
    """Encoded conditions (B, C, S, S) -> per tile {band name: (S, S) array} for display.

    One-hot land use is shown as argmax code / 9, so both encodings draw alike.
    """
    enc = profile.encoding
    names = []
    if enc.terrain in ("elevation", "elevation+slope"):
        names.append("elevation")
    if enc.terrain in ("slope", "elevation+slope"):
        names.append("slope")
    names.append("population")
    views = []
    for x in conditions.detach().cpu().float():
        view = {name: x[i].numpy() for i, name in enumerate(names)}
        rest = x[len(names):]
        view["land use"] = (rest.argmax(0).float() / 9.0).numpy() if enc.landuse == "onehot" else rest[0].numpy()
        views.append(view)
    return views
