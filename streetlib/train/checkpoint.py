"""Checkpoints: one format for training, resuming and shipping; atomic writes; ``weights_only`` loads.

A checkpoint is a dict saved with ``torch.save``::

    format      "streetlib-checkpoint/1"
    kind        "autoencoder" or "cgan"
    step        steps completed
    config      the resolved profile (streetlib.profile.profile_to_dict)
    models      name -> state dict ("autoencoder"; or "encoder", "generator",
                "discriminator" and, with a moving average, "generator_ema")
    optimizers  name -> state dict (training checkpoints only; the learning-rate schedule is not
                saved: on resume the profile's schedule is fast-forwarded to ``step``, and a
                ``schedulers`` entry of an older checkpoint is ignored)
    rng         torch / numpy / python RNG states (training checkpoints only)
    world_size  processes that trained it
    extra       seconds, best held-out scores, moving-average updates, ...

Everything in it is a tensor, a number, a string or a container of them, so
:func:`load_checkpoint` reads it with ``torch.load(weights_only=True)``.
A shipped model (:func:`export_model`) is a checkpoint of kind ``cgan`` with
only the encoder and G, in fp16.
"""

from __future__ import annotations

import io
import pickle
import random
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from torch import nn

from streetlib.atomic import write_bytes_atomic
from streetlib.errors import StreetlibError
from streetlib.nn import define_autoencoder
from streetlib.nn.autoencoder import Encoder
from streetlib.profile import Profile, architecture, profile_from_dict, profile_to_dict

CHECKPOINT_FORMAT = "streetlib-checkpoint/1"
AUTOENCODER, CGAN = "autoencoder", "cgan"


def save_checkpoint(path: Path, payload: dict[str, Any]) -> None:
    """``torch.save`` to a temporary name, then rename: a crash never leaves half a checkpoint.

    Serialised in memory first (checkpoints are megabytes): torch's file writer reports a full
    disk as "iostream error", Python's as ENOSPC, which :func:`streetlib.atomic.atomic_path`
    turns into one line naming the file.
    """
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    write_bytes_atomic(path, buffer.getvalue())


def load_checkpoint(path: str | Path, *, kind: str | None = None, map_location: Any = "cpu") -> dict[str, Any]:
    """Read a streetlib checkpoint with ``torch.load(weights_only=True)``.

    Raises
    ------
    StreetlibError
        One line, for a missing, truncated or foreign file, or one of another
        ``kind`` (``"autoencoder"`` or ``"cgan"``).
    """
    path = Path(path)
    if not path.is_file():
        raise StreetlibError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except (RuntimeError, EOFError, OSError, ValueError, pickle.UnpicklingError, zipfile.BadZipFile) as error:
        reason = str(error).strip().splitlines()[0][:160] if str(error).strip() else type(error).__name__
        raise StreetlibError(
            f"checkpoint {path} is unreadable (truncated or not a torch checkpoint: {reason}); "
            "use an earlier checkpoint or train again"
        ) from None
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise StreetlibError(f"{path} is not a streetlib checkpoint (expected format {CHECKPOINT_FORMAT})")
    if kind is not None and payload.get("kind") != kind:
        raise StreetlibError(f"{path} is a {payload.get('kind')} checkpoint, expected a {kind} checkpoint")
    return payload


def checkpoint_profile(payload: Mapping[str, Any], path: str | Path) -> Profile:
    """The resolved profile stored in a checkpoint."""
    return profile_from_dict(payload["config"], where=f"checkpoint {path} config")


def load_weights(module: nn.Module, state: Mapping[str, Any], *, path: str | Path, name: str) -> None:
    """``load_state_dict`` (strict) with a one-line error when the architecture differs."""
    try:
        module.load_state_dict(state)
    except RuntimeError as error:
        lines = [line.strip() for line in str(error).splitlines() if line.strip()]
        detail = (lines[1] if len(lines) > 1 else lines[0])[:200]
        raise StreetlibError(
            f"checkpoint {path}: the {name} weights do not fit this architecture ({detail}); "
            "use the profile the checkpoint was trained with"
        ) from None


def load_matching(module: nn.Module, state: Mapping[str, Any], *, path: str | Path, name: str) -> list[str]:
    """Load every tensor of ``state`` into ``module``, whose new parts keep their initial weights.

    For starting a network that adds parts (a latent code, coarser discriminator scales, more input
    channels) from a trained one: every tensor of ``state`` must exist in ``module`` with the same
    shape, except convolution weights that gained input channels, which are loaded into their
    first channels with zeros for the new ones (the network computes what it did until the new
    inputs are learnt), and the power-iteration vectors of spectral normalisation that grew with
    them, which are drawn afresh.

    Returns
    -------
    the names of ``module``'s tensors that ``state`` does not hold as they are (its new or widened parts)
    """
    own = module.state_dict()
    loaded, changed = {}, []
    for key, value in state.items():
        target = own.get(key)
        if target is not None and target.shape == value.shape:
            loaded[key] = value
        elif target is not None and _widened(target.shape, value.shape):
            grown = torch.zeros_like(target)
            grown[:, : value.shape[1]] = value
            loaded[key] = grown
            changed.append(key)
        elif target is not None and key.endswith("._v") and target.dim() == value.dim() == 1:
            changed.append(key)  # spectral norm's right singular vector estimate: its length is the inputs'
        else:
            found = "is not in this architecture" if target is None else f"has shape {tuple(value.shape)}, here {tuple(target.shape)}"
            raise StreetlibError(f"checkpoint {path}: the {name} weight {key} {found}; a network can only be started "
                                 "from one it extends (the same widths and blocks, parts or input channels added)")
    module.load_state_dict(loaded, strict=False)
    return [key for key in own if key not in state] + changed


def _widened(ours: torch.Size, theirs: torch.Size) -> bool:
    """A convolution weight (out, in, k, k) with more input channels than the one it starts from."""
    return len(ours) == len(theirs) == 4 and ours[0] == theirs[0] and ours[2:] == theirs[2:] and ours[1] > theirs[1]


def check_same_architecture(profile: Profile, payload: Mapping[str, Any], path: Path) -> None:
    theirs = architecture(checkpoint_profile(payload, path))
    ours = architecture(profile)
    if theirs != ours:
        key = _first_difference(ours, theirs)
        raise StreetlibError(
            f"checkpoint {path} was trained with a different architecture ({key}); "
            "resume with the profile it was trained with, or start a new --run"
        )


def _first_difference(a: Any, b: Any, prefix: str = "") -> str:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                return _first_difference(a.get(key), b.get(key), f"{prefix}.{key}" if prefix else key)
    return f"{prefix}: checkpoint {b!r}, profile {a!r}"


def rng_state() -> dict[str, Any]:
    np_state = np.random.get_state()
    state = {
        "torch": torch.get_rng_state(),
        "numpy_key": torch.from_numpy(np_state[1].astype(np.int64)),
        "numpy_rest": [int(np_state[2]), int(np_state[3]), float(np_state[4])],
        "python": random.getstate(),
    }
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: Mapping[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    pos, has_gauss, cached = state["numpy_rest"]
    np.random.set_state(("MT19937", state["numpy_key"].numpy().astype(np.uint32), int(pos), int(has_gauss), cached))
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    if "cuda" in state and torch.cuda.is_available() and len(state["cuda"]) == torch.cuda.device_count():
        torch.cuda.set_rng_state_all(state["cuda"])


def frozen_encoder(state: Mapping[str, Any], profile: Profile, *, path: str | Path) -> Encoder:
    """The encoder of ``profile`` with a cGAN checkpoint's ``models["encoder"]`` weights, frozen; it appends
    the encoded bands and the street share asked for to F_s where the profile's G reads them
    (``generator.condition_bands``, ``generator.street_share_input``)."""
    encoder = define_autoencoder(profile.encoding.channels, profile.autoencoder, profile.tile_size_px).encoder
    load_weights(encoder, state, path=path, name="encoder")
    return freeze(reads_like(encoder, profile))


def reads_like(encoder: Encoder, profile: Profile) -> Encoder:
    """``encoder``, set to append to F_s what ``profile``'s G reads beside it (no weights)."""
    encoder.append_bands = profile.generator.condition_bands
    encoder.street_share_input = profile.generator.street_share_input
    return encoder


def load_encoder(checkpoint: str | Path, *, device: torch.device | str = "cpu") -> tuple[Encoder, Profile]:
    """The frozen encoder of an autoencoder (``best.pt``/``last.pt``) or cGAN checkpoint, in eval mode."""
    payload = load_checkpoint(checkpoint)
    profile = checkpoint_profile(payload, checkpoint)
    if payload["kind"] != AUTOENCODER:
        return frozen_encoder(payload["models"]["encoder"], profile, path=checkpoint).to(device), profile
    autoencoder = define_autoencoder(profile.encoding.channels, profile.autoencoder, profile.tile_size_px)
    load_weights(autoencoder, payload["models"]["autoencoder"], path=checkpoint, name="autoencoder")
    return freeze(autoencoder.encoder).to(device), profile


def freeze(module: nn.Module) -> nn.Module:
    """No gradients and eval mode (BatchNorm statistics fixed): the paper freezes A for cGAN training."""
    module.requires_grad_(False)
    module.eval()
    return module


def _validation_row(checkpoint: str | Path, step: int) -> dict[str, float]:
    """The row of the run's ``validation.csv`` at ``step``, for a snapshot written before snapshots
    kept their scores; ``{}`` where there is none."""
    from streetlib.train.loop import read_losses

    for directory in (Path(checkpoint).parent, Path(checkpoint).parent.parent):
        if (directory / "validation.csv").is_file():
            table = read_losses(directory / "validation.csv")
            rows = table[table["step"] == step]
            if len(rows):
                return {k: float(v) for k, v in rows.iloc[-1].items() if v == v}  # NaN: a column added later
    return {}


def _half(state: Mapping[str, Any]) -> dict[str, Any]:
    """A state dict with its floating-point tensors in fp16 (integers, e.g. BatchNorm counters, kept)."""
    return {k: v.half() if isinstance(v, torch.Tensor) and v.is_floating_point() else v for k, v in state.items()}


def export_resume_state(checkpoint: str | Path, out: str | Path, *, optimizer: bool = False) -> Path:
    """What a later session needs to continue a cGAN run, small enough to commit.

    Every network of ``checkpoint`` (a training ``last.pt``) in fp16, the step, RNG states and
    extras; Adam's moments only with ``optimizer`` (in fp16). Copied to
    ``RUN/cgan/last.pt``, it resumes with ``train_cgan(..., resume=True)``; without optimizer
    state Adam starts afresh from the weights (docs/model.md measures what that costs).
    """
    payload = load_checkpoint(checkpoint, kind=CGAN)
    state = {key: value for key, value in payload.items() if key not in ("models", "optimizers")}
    state["models"] = {name: _half(weights) for name, weights in payload["models"].items()}
    state["optimizers"] = {}
    if optimizer:
        for name, opt in payload["optimizers"].items():
            state["optimizers"][name] = {
                # Adam's step counts stay as they are: fp16 holds whole numbers only up to 2048
                "state": {k: {**_half(v), "step": v["step"]} if "step" in v else _half(v) for k, v in opt["state"].items()},
                "param_groups": opt["param_groups"],
            }
    save_checkpoint(Path(out), state)
    return Path(out)


def average_snapshots(checkpoints: Sequence[str | Path]) -> dict[str, Any]:
    """The equal-weight mean of G over snapshots of one cGAN run (Polyak averaging of its weights).

    Each snapshot contributes its moving average of G where it saved one, else its G. Averaging
    weights makes sense along one run only (two runs' networks are not aligned unit for unit), so
    the snapshots must share the run's name, seed, architecture and frozen encoder.

    Parameters
    ----------
    checkpoints : at least two cGAN checkpoints of one run at different steps, e.g.
        ``runs/NAME/cgan/snapshots/step_0{17..24}000.pt``

    Returns
    -------
    The latest snapshot as a checkpoint dict whose ``models`` are its encoder and the mean G
    (float32), with ``extra["averaged_steps"]`` and ``extra["averaged_from"]`` (the paths).
    """
    if len(checkpoints) < 2:
        raise StreetlibError("averaging needs at least two snapshots of one run; pass their paths")
    loaded = sorted(((load_checkpoint(path, kind=CGAN), Path(path)) for path in checkpoints),
                    key=lambda item: int(item[0]["step"]))
    latest, latest_path = loaded[-1]
    steps = [int(payload["step"]) for payload, _ in loaded]
    if len(set(steps)) < len(steps):
        raise StreetlibError(f"two of the snapshots to average are at the same step ({steps}); pass each step once")
    profile = checkpoint_profile(latest, latest_path)
    encoder = latest["models"]["encoder"]
    total: dict[str, torch.Tensor] = {}
    for payload, path in loaded:
        theirs = checkpoint_profile(payload, path)
        if (theirs.name, theirs.seed) != (profile.name, profile.seed):
            raise StreetlibError(
                f"{path} is from run {theirs.name!r} (seed {theirs.seed}), {latest_path} from {profile.name!r} "
                f"(seed {profile.seed}): average snapshots of one run only")
        check_same_architecture(profile, payload, path)
        if any(not torch.equal(tensor, encoder[name]) for name, tensor in payload["models"]["encoder"].items()):
            raise StreetlibError(f"{path} holds another encoder than {latest_path}: average snapshots of one run only")
        models = payload["models"]
        for name, tensor in models.get("generator_ema", models["generator"]).items():
            if tensor.is_floating_point():
                total[name] = total.get(name, 0) + tensor.double()
    models = latest["models"]
    generator = {name: (total[name] / len(loaded)).float() if name in total else tensor  # counters: the latest's
                 for name, tensor in models.get("generator_ema", models["generator"]).items()}
    extra = {**latest["extra"], "averaged_steps": steps, "averaged_from": [str(path) for _, path in loaded]}
    return {**latest, "models": {"encoder": encoder, "generator": generator}, "extra": extra}


def export_model(
    checkpoint: str | Path | Sequence[str | Path],
    out: str | Path,
    *,
    recipe: str | Path | None = None,
    notes: Mapping[str, Any] | None = None,
) -> Path:
    """Write a cGAN checkpoint's encoder and G (its moving average when it has one) as a shipped model.

    The file is a streetlib checkpoint of kind ``cgan`` that :func:`streetlib.synthesize.load_synthesizer`
    loads like any other, with only what sampling needs, floating-point tensors in fp16 (about a
    quarter of a training checkpoint). ``extra`` keeps the source's step, wall time and validation
    scores, and the SHA-256 of the profile and of ``recipe`` (the data recipe it was trained on).

    Parameters
    ----------
    checkpoint : ``runs/NAME/cgan/best.pt`` or ``last.pt``; or several snapshots of one run, whose
        G's are averaged (:func:`average_snapshots`; the latest supplies the encoder, step and
        wall time, and ``extra["averaged_steps"]`` lists the steps)
    out : e.g. ``streetlib/models/world.pt`` (written atomically)
    recipe : the data recipe YAML the model was trained on, recorded by name and SHA-256
    notes : more JSON-able facts to keep in ``extra`` (e.g. the machine it was trained on)
    """
    import hashlib
    import platform

    if isinstance(checkpoint, (str, Path)):
        payload = load_checkpoint(checkpoint, kind=CGAN)
        models = payload["models"]
        generator = models.get("generator_ema", models["generator"])
        weights = "moving average of G" if "generator_ema" in models else "last G"
        validation = dict(payload["extra"].get("validation", {})) or _validation_row(checkpoint, int(payload["step"]))
        source: Any = str(checkpoint)
        averaged: dict[str, Any] = {}
    else:
        payload = average_snapshots(checkpoint)
        models = payload["models"]
        generator = models["generator"]
        steps = payload["extra"]["averaged_steps"]
        weights = f"equal-weight mean of G (its moving average where saved) at {len(steps)} snapshots"
        validation = {}  # the snapshots' scores are not the mean's
        source = payload["extra"]["averaged_from"]
        averaged = {"averaged_steps": steps}
        checkpoint = source[-1]

    profile = checkpoint_profile(payload, checkpoint)
    extra: dict[str, Any] = {
        "source": source,
        "source_step": int(payload["step"]),
        "seconds": float(payload["extra"].get("seconds", 0.0)),
        "weights": weights,
        **averaged,
        "validation": validation,
        "profile_sha256": hashlib.sha256(yaml.safe_dump(profile_to_dict(profile), sort_keys=True).encode()).hexdigest(),
        "torch": str(torch.__version__),
        # the system and architecture (float results differ between them), not the machine's kernel string
        "exported_on": f"{platform.system()} {platform.machine()}",
        **dict(notes or {}),
    }
    if recipe is not None:
        extra["recipe"] = str(recipe)
        extra["recipe_sha256"] = hashlib.sha256(Path(recipe).read_bytes()).hexdigest()
    shipped = {
        "format": CHECKPOINT_FORMAT, "kind": CGAN, "step": int(payload["step"]), "config": payload["config"],
        "models": {"encoder": _half(models["encoder"]), "generator": _half(generator)}, "extra": extra,
    }
    out = Path(out)
    save_checkpoint(out, shipped)
    return out
