"""Training: autoencoder pretraining, then the conditional GAN; checkpoints that resume exactly.

Paper ("Implementation Details"): A is pretrained alone with an L2
reconstruction loss, Adam (lr 2e-4, betas 0.5/0.999), lr x0.1 every 300
steps, and the best model on a held-out set is kept. Then the encoder is
frozen and the cGAN is trained with least-squares losses, alternating one D
step and one G step.

Run directory (``Profile.run``, default ``runs/<profile name>``)::

    runs/NAME/autoencoder/
        config.yaml     the resolved profile
        losses.csv      step, seconds, lr, l2 [, heldout_l2 on evaluation steps]
        best.pt         best held-out L2 (model + config); the cGAN phase reads it
        last.pt         everything needed to resume (written every checkpoint_every steps,
                        at the end, and on SIGINT/SIGTERM)
        samples/step_NNNNNN.png (+ .pdf)   inputs vs reconstructions of held-out tiles
    runs/NAME/cgan/
        config.yaml, losses.csv (step, seconds, lr, loss_d, loss_g, d_real, d_fake, l1),
        last.pt (also holds the frozen encoder: synthesis needs only this file, and, with
                 train_cgan.ema_decay > 0, the moving average of G that synthesis uses),
        samples/step_NNNNNN.png            conditions, real, G(F_s) without and with dropout
        ddp_sync.json   (multi-process runs) per-rank parameter fingerprints at the end

Resume (``resume=True``) reloads ``last.pt``: weights, optimizer and
scheduler state, step, RNG states; the data order is a pure function of
(seed, epoch, step), so on one CPU process N steps + resume + M steps gives
the same weights as N + M steps straight. Under DDP the same holds for the
weights' data, but dropout masks on ranks > 0 are reseeded at resume.

Scale-out: run the same command under ``torchrun --nproc_per_node N``;
each process takes ``batch_size`` tiles per step from its shard of a
per-epoch permutation (the DistributedSampler scheme: pad by wrapping, rank
r takes every N-th index from r), models are wrapped in
DistributedDataParallel and rank 0 writes all files.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import pickle
import random
import signal
import time
import zipfile
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as F
import yaml
from torch import nn
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn
from tqdm.auto import tqdm

from streetlib.dataset import TileDataset, augment_array, load_manifest
from streetlib.encoding import encode_conditions, streets_to_target
from streetlib.errors import StreetlibError
from streetlib.metrics import PAPER_METRICS
from streetlib.nn import define_autoencoder, define_discriminator, define_generator
from streetlib.nn.autoencoder import Autoencoder, Encoder
from streetlib.nn.generator import Generator
from streetlib.nn.options import (
    Phase,
    Profile,
    architecture,
    load_profile,
    profile_from_dict,
    profile_to_dict,
)

CHECKPOINT_FORMAT = "streetlib-checkpoint/1"
AUTOENCODER, CGAN = "autoencoder", "cgan"


# --------------------------------------------------------------------------- losses


def lsgan_discriminator_loss(d_real: torch.Tensor, d_fake: torch.Tensor) -> torch.Tensor:
    """Paper eq. (3): L_D = 1/2 E[(D(y, F) - 1)^2] + 1/2 E[D(G(F), F)^2].

    Parameters
    ----------
    d_real, d_fake : float, any shape (one raw score per patch); means over all elements

    Returns
    -------
    scalar float tensor, >= 0
    """
    return 0.5 * torch.mean((d_real - 1.0) ** 2) + 0.5 * torch.mean(d_fake**2)


def lsgan_generator_loss(d_fake: torch.Tensor) -> torch.Tensor:
    """Paper eq. (2): L_G = E[(D(G(F), F) - 1)^2]. ``d_fake``: raw patch scores, any shape."""
    return torch.mean((d_fake - 1.0) ** 2)


# --------------------------------------------------------------------------- results and losses CSV


@dataclasses.dataclass(frozen=True)
class TrainResult:
    """What a training phase produced."""

    phase: str  # "autoencoder" or "cgan"
    directory: Path  # runs/NAME/<phase>
    last: Path  # last.pt
    best: Path | None  # best.pt (autoencoder only)
    losses: Path  # losses.csv
    step: int  # steps completed
    seconds: float  # wall time of this call

    def read_losses(self):
        return read_losses(self.losses)


def read_losses(path: str | Path):
    """Read a ``losses.csv`` (or the one in a phase directory) into a pandas DataFrame.

    Columns: ``step``, ``seconds`` (since the phase started, summed over
    resumes), ``lr`` and the phase's losses; empty cells (e.g. ``heldout_l2``
    off evaluation steps) are NaN.
    """
    import pandas as pd

    path = Path(path)
    if path.is_dir():
        path = path / "losses.csv"
    if not path.is_file():
        raise StreetlibError(f"no losses file at {path}; train first (streetlib train ...)")
    return pd.read_csv(path)


class _LossLog:
    """Append rows to losses.csv; on resume, rows after the checkpoint's step are dropped."""

    def __init__(self, path: Path, columns: list[str], *, resume_step: int | None):
        self.path, self.columns = path, columns
        kept: list[dict[str, str]] = []
        if resume_step is not None and path.is_file():
            with open(path, newline="") as handle:
                kept = [row for row in csv.DictReader(handle) if int(row["step"]) <= resume_step]
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "w", newline="") as handle:
            writer = csv.DictWriter(handle, columns)
            writer.writeheader()
            writer.writerows({k: row.get(k, "") for k in columns} for row in kept)
        os.replace(tmp, path)
        self.handle = open(path, "a", newline="")
        self.writer = csv.DictWriter(self.handle, columns)

    def write(self, row: Mapping[str, Any]) -> None:
        self.writer.writerow({k: _fmt(row.get(k)) for k in self.columns})
        self.handle.flush()

    def close(self) -> None:
        self.handle.close()


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


# --------------------------------------------------------------------------- devices, seeds, processes


def resolve_device(name: str = "auto", *, local_rank: int = 0) -> torch.device:
    """``auto`` -> CUDA when available, else CPU; ``cuda`` without CUDA is an error."""
    if name not in ("auto", "cpu", "cuda"):
        raise StreetlibError(f"device must be auto, cpu or cuda, got {name!r}")
    if name == "cuda" and not torch.cuda.is_available():
        raise StreetlibError("--device cuda: no CUDA device is available here; use --device cpu or auto")
    if name == "cpu" or not torch.cuda.is_available():
        return torch.device("cpu")
    return torch.device("cuda", local_rank)


def seed_everything(seed: int) -> None:
    """Seed python's ``random``, numpy's global RNG and torch (CPU and CUDA)."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def _worker_init(worker_id: int) -> None:
    # items are deterministic from their (index, epoch) key; this only tames other libraries
    seed = torch.initial_seed() % 2**32
    random.seed(seed)
    np.random.seed(seed)


@dataclasses.dataclass(frozen=True)
class _Process:
    rank: int = 0
    world: int = 1
    local_rank: int = 0
    started_group: bool = False

    @property
    def main(self) -> bool:
        return self.rank == 0


def _init_process(device_name: str) -> _Process:
    """Join the process group when started by torchrun (WORLD_SIZE > 1 in the environment)."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return _Process()
    rank, local_rank = int(os.environ["RANK"]), int(os.environ.get("LOCAL_RANK", "0"))
    if dist.is_initialized():
        return _Process(rank, world, local_rank, started_group=False)
    use_cuda = device_name != "cpu" and torch.cuda.is_available()
    if use_cuda:
        torch.cuda.set_device(local_rank)
    dist.init_process_group("nccl" if use_cuda else "gloo")
    return _Process(rank, world, local_rank, started_group=True)


@contextmanager
def _cpu_threads(profile: Profile, process: _Process) -> Iterator[None]:
    """Set torch's CPU threads for one training call (``Profile.threads``), then restore them."""
    previous = torch.get_num_threads()
    if profile.threads > 0:
        torch.set_num_threads(profile.threads)
    elif process.world > 1 and "OMP_NUM_THREADS" not in os.environ:
        # several processes on one machine would otherwise each start one thread per core
        torch.set_num_threads(max(1, (os.cpu_count() or 1) // process.world))
    try:
        yield
    finally:
        torch.set_num_threads(previous)


# --------------------------------------------------------------------------- data


class _TrainItems(torch.utils.data.Dataset):
    """Encoded (condition, target) pairs keyed by (tile index, epoch).

    The flip/rotation of an item is drawn from ``default_rng([seed, epoch,
    index])``, never from a global RNG, so batches do not depend on workers,
    processes or where a run was resumed.
    """

    def __init__(self, tiles: TileDataset, profile: Profile, resolution_m: float, *, augment: bool):
        self.tiles, self.profile, self.resolution_m, self.augment = tiles, profile, resolution_m, augment

    def __len__(self) -> int:
        return len(self.tiles)

    def __getitem__(self, key: tuple[int, int]) -> dict[str, torch.Tensor]:
        index, epoch = key
        item = self.tiles[index]
        bands = {name: item[name].numpy() for name in ("streets", "landuse", "population", "elevation")}
        if self.augment:
            rng = np.random.default_rng([self.profile.seed, epoch, index])
            k, flip = int(rng.integers(4)), bool(rng.integers(2))
            bands = {name: augment_array(a, k=k, flip=flip) for name, a in bands.items()}
        condition = encode_conditions(
            bands["landuse"], bands["population"], bands["elevation"],
            encoding=self.profile.encoding, resolution_m=self.resolution_m,
        )
        return {"condition": condition, "target": streets_to_target(bands["streets"]), "index": index}


class StepBatches(torch.utils.data.Sampler):
    """Batches of (index, epoch) keys for steps ``start`` .. ``stop - 1``, a pure function of the step.

    Epoch ``e`` shuffles all tiles with ``default_rng([seed, e])``, pads by
    wrapping to a multiple of ``world`` and gives rank ``r`` every
    ``world``-th index from ``r`` (as :class:`torch.utils.data.DistributedSampler`);
    each step takes the next ``batch_size`` of the rank's share; an
    incomplete last batch is dropped.
    """

    def __init__(self, n: int, batch_size: int, *, seed: int, start: int, stop: int, rank: int = 0, world: int = 1):
        per_rank = math.ceil(n / world)
        if per_rank < batch_size:
            raise StreetlibError(
                f"batch_size {batch_size} is larger than the {per_rank} training tiles per process "
                f"({n} tiles, {world} processes); lower batch_size in the profile"
            )
        self.n, self.batch_size, self.seed = n, batch_size, seed
        self.start, self.stop, self.rank, self.world = start, stop, rank, world
        self.per_rank = per_rank
        self.steps_per_epoch = per_rank // batch_size

    def __len__(self) -> int:
        return max(0, self.stop - self.start)

    def share(self, epoch: int) -> np.ndarray:
        order = np.random.default_rng([self.seed, epoch]).permutation(self.n)
        padded = np.resize(order, self.per_rank * self.world)
        return padded[self.rank :: self.world]

    def __iter__(self) -> Iterator[list[tuple[int, int]]]:
        share, share_epoch = None, -1
        for step in range(self.start, self.stop):
            epoch, b = divmod(step, self.steps_per_epoch)
            if epoch != share_epoch:
                share, share_epoch = self.share(epoch), epoch
            yield [(int(i), epoch) for i in share[b * self.batch_size : (b + 1) * self.batch_size]]


def _collate(items: list[dict[str, Any]]) -> dict[str, torch.Tensor]:
    return {
        "condition": torch.stack([i["condition"] for i in items]),
        "target": torch.stack([i["target"] for i in items]),
        "index": torch.tensor([i["index"] for i in items]),
    }


def _loader(profile: Profile, phase: Phase, data: Path, process: _Process, start: int, stop: int):
    manifest = load_manifest(data)
    if manifest["tile_size_px"] != profile.tile_size_px:
        raise StreetlibError(
            f"dataset {data} has {manifest['tile_size_px']} px tiles but profile {profile.name} expects "
            f"{profile.tile_size_px}; use a matching dataset or set tile_size_px"
        )
    tiles = TileDataset(data, "train", augment=False, cache=True, min_landuse_mapped=profile.loader.min_landuse_mapped)
    items = _TrainItems(tiles, profile, manifest["resolution_m"], augment=profile.loader.augment)
    sampler = StepBatches(
        len(items), phase.batch_size, seed=profile.seed, start=start, stop=stop, rank=process.rank, world=process.world
    )
    workers = profile.loader.workers
    return torch.utils.data.DataLoader(
        items,
        batch_sampler=sampler,
        num_workers=workers,
        collate_fn=_collate,
        worker_init_fn=_worker_init if workers else None,
        generator=torch.Generator().manual_seed(profile.seed),  # keeps the global RNG untouched
        persistent_workers=False,
        pin_memory=False,
    )


def heldout_batch(profile: Profile, data: Path, split: str, n: int | None = None) -> dict[str, Any]:
    """Encoded tiles of a split (n spread evenly, or all): conditions, targets, raw land use, ids."""
    manifest = load_manifest(data)
    tiles = TileDataset(data, split, augment=False, cache=False)
    picks = range(len(tiles)) if n is None else sorted(set(np.linspace(0, len(tiles) - 1, min(n, len(tiles))).round().astype(int)))
    items = [tiles[int(i)] for i in picks]
    cond = torch.stack([
        encode_conditions(i["landuse"], i["population"], i["elevation"], encoding=profile.encoding,
                          resolution_m=manifest["resolution_m"])
        for i in items
    ])
    return {
        "condition": cond,
        "target": torch.stack([streets_to_target(i["streets"]) for i in items]),
        "landuse": torch.stack([i["landuse"] for i in items]),
        "ids": [i["tile_id"] for i in items],
    }


# --------------------------------------------------------------------------- checkpoints


def save_checkpoint(path: Path, payload: dict[str, Any]) -> None:
    """``torch.save`` to a temporary name, then rename: a crash never leaves half a checkpoint."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)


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


def export_model(
    checkpoint: str | Path,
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
    checkpoint : ``runs/NAME/cgan/best.pt`` or ``last.pt``
    out : e.g. ``streetlib/models/world.pt`` (written atomically)
    recipe : the data recipe YAML the model was trained on, recorded by name and SHA-256
    notes : more JSON-able facts to keep in ``extra`` (e.g. the machine it was trained on)
    """
    import hashlib
    import platform

    payload = load_checkpoint(checkpoint, kind=CGAN)
    models = payload["models"]
    generator = models.get("generator_ema", models["generator"])

    def half(state: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        return {k: v.half() if v.is_floating_point() else v for k, v in state.items()}

    profile = checkpoint_profile(payload, checkpoint)
    extra: dict[str, Any] = {
        "source": str(checkpoint),
        "source_step": int(payload["step"]),
        "seconds": float(payload["extra"].get("seconds", 0.0)),
        "weights": "moving average of G" if "generator_ema" in models else "last G",
        "validation": dict(payload["extra"].get("validation", {})),
        "profile_sha256": hashlib.sha256(yaml.safe_dump(profile_to_dict(profile), sort_keys=True).encode()).hexdigest(),
        "torch": str(torch.__version__),
        "exported_on": platform.platform(),
        **dict(notes or {}),
    }
    if recipe is not None:
        extra["recipe"] = str(recipe)
        extra["recipe_sha256"] = hashlib.sha256(Path(recipe).read_bytes()).hexdigest()
    shipped = {
        "format": CHECKPOINT_FORMAT, "kind": CGAN, "step": int(payload["step"]), "config": payload["config"],
        "models": {"encoder": half(models["encoder"]), "generator": half(generator)}, "extra": extra,
    }
    out = Path(out)
    save_checkpoint(out, shipped)
    return out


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


def _check_same_architecture(profile: Profile, payload: Mapping[str, Any], path: Path) -> None:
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


def _rng_state() -> dict[str, Any]:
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


def _set_rng_state(state: Mapping[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    pos, has_gauss, cached = state["numpy_rest"]
    np.random.set_state(("MT19937", state["numpy_key"].numpy().astype(np.uint32), int(pos), int(has_gauss), cached))
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    if "cuda" in state and torch.cuda.is_available() and len(state["cuda"]) == torch.cuda.device_count():
        torch.cuda.set_rng_state_all(state["cuda"])


# --------------------------------------------------------------------------- shared machinery


def _as_profile(config: Profile | str | Path | Mapping[str, Any]) -> Profile:
    if isinstance(config, Profile):
        return config
    if isinstance(config, Mapping):
        return profile_from_dict(dict(config), where="config")
    return load_profile(config)


def _resolve(profile: Profile, data: str | Path | None, run: str | Path | None, device: str | None, steps: int | None, phase: str) -> tuple[Profile, Path, Path]:
    data_dir = Path(data or profile.data or "")
    if not str(data or profile.data):
        raise StreetlibError(f"profile {profile.name}: no dataset; pass --data DIR or set 'data' in the profile")
    run_dir = Path(run or profile.run or f"runs/{profile.name}")
    changes: dict[str, Any] = {"data": str(data_dir), "run": str(run_dir)}
    if device is not None:
        changes["device"] = device
    if steps is not None:
        changes[f"train_{phase}"] = dataclasses.replace(getattr(profile, f"train_{phase}"), steps=int(steps))
    return profile.replace(**changes), data_dir, run_dir


class _StopFlag:
    """SIGINT/SIGTERM set a flag; the loop checkpoints after the current step and stops."""

    def __init__(self) -> None:
        self.raised: int | None = None

    @contextmanager
    def installed(self) -> Iterator["_StopFlag"]:
        import threading

        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

        def handler(signum, frame):
            if self.raised is not None:  # a second signal: stop now
                signal.signal(signum, previous[signum])
                raise KeyboardInterrupt
            self.raised = signum

        for sig in previous:
            signal.signal(sig, handler)
        try:
            yield self
        finally:
            for sig, old in previous.items():
                signal.signal(sig, old)


def _any_rank(flag: bool, process: _Process, device: torch.device) -> bool:
    if process.world == 1:
        return flag
    value = torch.tensor([1.0 if flag else 0.0], device=device)
    dist.all_reduce(value)
    return bool(value.item() > 0)


def _mean_over_ranks(values: dict[str, float], process: _Process, device: torch.device) -> dict[str, float]:
    if process.world == 1:
        return values
    t = torch.tensor(list(values.values()), device=device, dtype=torch.float64)
    dist.all_reduce(t)
    return dict(zip(values, (t / process.world).tolist()))


def _wrap(module: nn.Module, process: _Process, device: torch.device) -> nn.Module:
    if process.world == 1:
        return module
    from torch.nn.parallel import DistributedDataParallel

    return DistributedDataParallel(module, device_ids=[device.index] if device.type == "cuda" else None)


def _unwrap(module: nn.Module) -> nn.Module:
    return getattr(module, "module", module)


def _precision(profile: Profile, device: torch.device):
    """(autocast context factory, memory format): bf16 + channels_last only on CUDA."""
    cuda = device.type == "cuda"
    bf16 = cuda and profile.precision.bf16
    fmt = torch.channels_last if cuda and profile.precision.channels_last else torch.contiguous_format

    def autocast():
        return torch.autocast("cuda", dtype=torch.bfloat16) if bf16 else nullcontext()

    return autocast, fmt


def _optimizer(module: nn.Module, phase: Phase):
    opt = torch.optim.Adam(module.parameters(), lr=phase.optim.lr, betas=tuple(phase.optim.betas))
    if phase.optim.schedule == "linear":
        sched = torch.optim.lr_scheduler.LambdaLR(opt, LinearDecay(phase.optim.decay_from, phase.steps))
    else:
        sched = torch.optim.lr_scheduler.StepLR(opt, step_size=phase.optim.lr_step, gamma=phase.optim.lr_gamma)
    return opt, sched


@dataclasses.dataclass(frozen=True)
class LinearDecay:
    """Learning-rate factor of pix2pix's schedule: 1 up to step ``start``, then linearly to 0 at ``stop``."""

    start: int
    stop: int

    def __call__(self, step: int) -> float:
        if step < self.start:
            return 1.0
        return max(0.0, (self.stop - step) / max(1, self.stop - self.start))


def _write_config(directory: Path, profile: Profile) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    tmp = directory / ".config.yaml.tmp"
    tmp.write_text(yaml.safe_dump(profile_to_dict(profile), sort_keys=False))
    os.replace(tmp, directory / "config.yaml")


def fingerprint(module: nn.Module) -> list[float]:
    """Per-parameter sums (float64): equal lists mean equal weights to rounding."""
    return [float(p.detach().double().sum()) for p in _unwrap(module).parameters()]


def _sync_report(modules: Mapping[str, nn.Module], process: _Process, directory: Path) -> None:
    """Gather each rank's parameter fingerprints; rank 0 writes ddp_sync.json."""
    if process.world == 1:
        return
    import json

    mine = {name: fingerprint(m) for name, m in modules.items()}
    gathered: list[Any] = [None] * process.world
    dist.all_gather_object(gathered, mine)
    if process.main:
        in_sync = all(g == gathered[0] for g in gathered)
        (directory / "ddp_sync.json").write_text(
            json.dumps({"world_size": process.world, "in_sync": in_sync, "ranks": gathered}) + "\n"
        )


# --------------------------------------------------------------------------- autoencoder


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
    config : a :class:`~streetlib.nn.options.Profile`, a profile YAML path, or a dict
    data, run, device : override the profile's ``data``, ``run`` and ``device``
    resume : continue from ``<run>/autoencoder/last.pt`` (same architecture required)
    steps : total steps of the phase (overrides ``train_autoencoder.steps``)
    progress : show a tqdm bar

    Returns
    -------
    TrainResult; ``best`` is ``<run>/autoencoder/best.pt``, what :func:`train_cgan` reads.
    """
    profile, data_dir, run_dir = _resolve(_as_profile(config), data, run, device, steps, AUTOENCODER)
    phase = profile.train_autoencoder
    process = _init_process(profile.device)
    try:
        with _cpu_threads(profile, process):
            return _train_autoencoder(profile, phase, data_dir, run_dir / AUTOENCODER, process, resume, progress)
    finally:
        if process.started_group:
            dist.destroy_process_group()


def _train_autoencoder(profile, phase, data_dir, out, process, resume, progress) -> TrainResult:
    started = time.perf_counter()
    device = resolve_device(profile.device, local_rank=process.local_rank)
    autocast, fmt = _precision(profile, device)
    seed_everything(profile.seed)
    model = define_autoencoder(profile.encoding.channels, profile.autoencoder, profile.tile_size_px)
    model.to(device=device, memory_format=fmt)
    opt, sched = _optimizer(model, phase)
    step, best, best_step, seconds0 = 0, math.inf, -1, 0.0
    last = out / "last.pt"
    if resume:
        payload = load_checkpoint(last, kind=AUTOENCODER)
        _check_same_architecture(profile, payload, last)
        load_weights(model, payload["models"]["autoencoder"], path=last, name="autoencoder")
        opt.load_state_dict(payload["optimizers"]["autoencoder"])
        sched.load_state_dict(payload["schedulers"]["autoencoder"])
        step, seconds0 = int(payload["step"]), float(payload["extra"]["seconds"])
        best, best_step = float(payload["extra"]["best"]), int(payload["extra"]["best_step"])
        _set_rng_state(payload["rng"])
    if process.rank > 0:
        seed_everything(profile.seed + 7919 * process.rank + step)
    heldout = heldout_batch(profile, data_dir, profile.loader.select_split) if process.main else None
    shown = heldout_batch(profile, data_dir, profile.loader.select_split, profile.loader.sample_tiles) if process.main else None
    ddp_model = _wrap(model, process, device)
    log = None
    if process.main:
        _write_config(out, profile)
        log = _LossLog(out / "losses.csv", ["step", "seconds", "lr", "l2", "heldout_l2"], resume_step=step if resume else None)

    def payload_now() -> dict[str, Any]:
        return {
            "format": CHECKPOINT_FORMAT, "kind": AUTOENCODER, "step": step, "config": profile_to_dict(profile),
            "models": {"autoencoder": model.state_dict()},
            "optimizers": {"autoencoder": opt.state_dict()}, "schedulers": {"autoencoder": sched.state_dict()},
            "rng": _rng_state(), "world_size": process.world,
            "extra": {"best": best, "best_step": best_step, "seconds": seconds0 + time.perf_counter() - started},
        }

    def evaluate() -> None:
        nonlocal best, best_step
        loss = heldout_l2(model, heldout["condition"], device=device, autocast=autocast, fmt=fmt)
        log.write({"step": step, "seconds": seconds0 + time.perf_counter() - started, "heldout_l2": loss})
        if loss < best:
            best, best_step = loss, step
            save_checkpoint(out / "best.pt", {
                "format": CHECKPOINT_FORMAT, "kind": AUTOENCODER, "step": step, "config": profile_to_dict(profile),
                "models": {"autoencoder": model.state_dict()}, "extra": {"heldout_l2": loss},
            })

    stop = _StopFlag()
    loader = _loader(profile, phase, data_dir, process, step, phase.steps)
    bar = tqdm(total=phase.steps, initial=step, desc="autoencoder", unit="step", disable=not (progress and process.main))
    model.train()
    try:
        with stop.installed():
            for batch in loader:
                cond = batch["condition"].to(device, non_blocking=True).contiguous(memory_format=fmt)
                with autocast():
                    recon, _ = ddp_model(cond)
                loss = F.mse_loss(recon.float(), cond)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                lr = opt.param_groups[0]["lr"]
                sched.step()
                step += 1
                values = _mean_over_ranks({"l2": float(loss.detach())}, process, device)
                bar.update(1)
                bar.set_postfix(l2=f"{values['l2']:.4f}")
                if process.main:
                    if step % phase.log_every == 0:
                        log.write({"step": step, "seconds": seconds0 + time.perf_counter() - started, "lr": lr, **values})
                    if step % phase.eval_every == 0 or step == phase.steps:
                        evaluate()
                    if phase.sample_every and (step % phase.sample_every == 0 or step == phase.steps):
                        _autoencoder_grid(model, shown, profile, out / "samples" / f"step_{step:06d}.png", device, fmt)
                    if step % phase.checkpoint_every == 0 or step == phase.steps:
                        save_checkpoint(last, payload_now())
                if _any_rank(stop.raised is not None, process, device):
                    if process.main:
                        save_checkpoint(last, payload_now())
                    raise KeyboardInterrupt
        if process.main and step == phase.steps and not (out / "best.pt").exists():
            evaluate()  # zero-step runs and resumed-at-the-end runs still leave a best.pt
            save_checkpoint(last, payload_now())
    finally:
        bar.close()
        if log is not None:
            log.close()
    _sync_report({"autoencoder": model}, process, out)
    return TrainResult(AUTOENCODER, out, last, out / "best.pt", out / "losses.csv", step, time.perf_counter() - started)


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


def _autoencoder_grid(model: Autoencoder, shown: Mapping[str, Any], profile: Profile, path: Path, device, fmt) -> None:
    import matplotlib.pyplot as plt

    from streetlib.plot import save_figure

    was_training = model.training
    model.eval()
    with torch.no_grad():
        recon, _ = model(shown["condition"].to(device).contiguous(memory_format=fmt))
    model.train(was_training)
    from streetlib.plot import plot_reconstructions

    fig = plot_reconstructions(
        condition_views(shown["condition"], profile), condition_views(recon.float().cpu(), profile), shown["ids"]
    )
    fig.suptitle(f"autoencoder, step {path.stem.split('_')[-1].lstrip('0') or 0}: held-out tiles", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=80)
    plt.close(fig)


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


# --------------------------------------------------------------------------- cGAN


def load_encoder(checkpoint: str | Path, *, device: torch.device | str = "cpu") -> tuple[Encoder, Profile]:
    """The frozen encoder of an autoencoder (``best.pt``/``last.pt``) or cGAN checkpoint, in eval mode."""
    payload = load_checkpoint(checkpoint)
    profile = checkpoint_profile(payload, checkpoint)
    autoencoder = define_autoencoder(profile.encoding.channels, profile.autoencoder, profile.tile_size_px)
    if payload["kind"] == AUTOENCODER:
        load_weights(autoencoder, payload["models"]["autoencoder"], path=checkpoint, name="autoencoder")
    else:
        load_weights(autoencoder.encoder, payload["models"]["encoder"], path=checkpoint, name="encoder")
    encoder = freeze(autoencoder.encoder)
    return encoder.to(device), profile


def freeze(module: nn.Module) -> nn.Module:
    """No gradients and eval mode (BatchNorm statistics fixed): the paper freezes A for cGAN training."""
    module.requires_grad_(False)
    module.eval()
    return module


def train_cgan(
    config: Profile | str | Path | Mapping[str, Any],
    *,
    data: str | Path | None = None,
    run: str | Path | None = None,
    device: str | None = None,
    resume: bool = False,
    steps: int | None = None,
    autoencoder: str | Path | None = None,
    progress: bool = True,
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

    Returns
    -------
    TrainResult; ``last`` is the self-contained checkpoint :func:`streetlib.synthesize.synthesize` reads.
    """
    profile, data_dir, run_dir = _resolve(_as_profile(config), data, run, device, steps, CGAN)
    process = _init_process(profile.device)
    try:
        with _cpu_threads(profile, process):
            return _train_cgan(profile, profile.train_cgan, data_dir, run_dir, process, resume, progress, autoencoder)
    finally:
        if process.started_group:
            dist.destroy_process_group()


def _train_cgan(profile, phase, data_dir, run_dir, process, resume, progress, autoencoder) -> TrainResult:
    started = time.perf_counter()
    out = run_dir / CGAN
    device = resolve_device(profile.device, local_rank=process.local_rank)
    autocast, fmt = _precision(profile, device)
    last = out / "last.pt"
    seed_everything(profile.seed)
    generator = define_generator(profile.autoencoder.feature_channels, profile.generator, profile.tile_size_px)
    discriminator = define_discriminator(profile.autoencoder.feature_channels, profile.discriminator, profile.tile_size_px)
    payload = load_checkpoint(last, kind=CGAN) if resume else None
    if payload is not None:
        _check_same_architecture(profile, payload, last)
        encoder = define_autoencoder(profile.encoding.channels, profile.autoencoder, profile.tile_size_px).encoder
        load_weights(encoder, payload["models"]["encoder"], path=last, name="encoder")
        freeze(encoder)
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
    encoder.to(device=device, memory_format=fmt)
    generator.to(device=device, memory_format=fmt)
    discriminator.to(device=device, memory_format=fmt)
    opt_g, sched_g = _optimizer(generator, phase)
    opt_d, sched_d = _optimizer(discriminator, phase)
    average = generator_average(generator, phase.ema_decay)
    step, seconds0, best_score = 0, 0.0, math.inf
    if payload is not None:
        load_weights(generator, payload["models"]["generator"], path=last, name="generator")
        if average is not None and "generator_ema" in payload["models"]:
            load_weights(average.module, payload["models"]["generator_ema"], path=last, name="generator_ema")
            average.n_averaged.fill_(int(payload["extra"]["ema_updates"]))
        load_weights(discriminator, payload["models"]["discriminator"], path=last, name="discriminator")
        opt_g.load_state_dict(payload["optimizers"]["generator"])
        opt_d.load_state_dict(payload["optimizers"]["discriminator"])
        sched_g.load_state_dict(payload["schedulers"]["generator"])
        sched_d.load_state_dict(payload["schedulers"]["discriminator"])
        step, seconds0 = int(payload["step"]), float(payload["extra"]["seconds"])
        best_score = float(payload["extra"].get("best_score", math.inf))
        _set_rng_state(payload["rng"])
    if process.rank > 0:
        seed_everything(profile.seed + 7919 * process.rank + step)
    shown = heldout_batch(profile, data_dir, profile.loader.select_split, profile.loader.sample_tiles) if process.main else None
    g, d = _wrap(generator, process, device), _wrap(discriminator, process, device)
    log = None
    if process.main:
        _write_config(out, profile)
        columns = ["step", "seconds", "lr", "loss_d", "loss_g", "d_real", "d_fake", "l1"]
        log = _LossLog(out / "losses.csv", columns, resume_step=step if resume else None)
    validation = _Validation(profile, data_dir, out, resume_step=step if resume else None) \
        if process.main and phase.validate_every else None

    def payload_now() -> dict[str, Any]:
        models = {"encoder": encoder.state_dict(), "generator": generator.state_dict(),
                  "discriminator": discriminator.state_dict()}
        extra = {"seconds": seconds0 + time.perf_counter() - started, "best_score": best_score}
        if average is not None:
            models["generator_ema"] = average.module.state_dict()
            extra["ema_updates"] = int(average.n_averaged)
        return {
            "format": CHECKPOINT_FORMAT, "kind": CGAN, "step": step, "config": profile_to_dict(profile),
            "models": models,
            "optimizers": {"generator": opt_g.state_dict(), "discriminator": opt_d.state_dict()},
            "schedulers": {"generator": sched_g.state_dict(), "discriminator": sched_d.state_dict()},
            "rng": _rng_state(), "world_size": process.world, "extra": extra,
        }

    stop = _StopFlag()
    loader = _loader(profile, phase, data_dir, process, step, phase.steps)
    bar = tqdm(total=phase.steps, initial=step, desc="cgan", unit="step", disable=not (progress and process.main))
    generator.train()
    discriminator.train()
    try:
        with stop.installed():
            for batch in loader:
                cond = batch["condition"].to(device, non_blocking=True).contiguous(memory_format=fmt)
                real = batch["target"].to(device, non_blocking=True).contiguous(memory_format=fmt)
                result = cgan_step(encoder, g, d, opt_g, opt_d, cond, real, autocast=autocast,
                                   l1_weight=phase.l1_weight,
                                   input_noise=profile.discriminator.input_noise)
                lr = opt_g.param_groups[0]["lr"]
                sched_g.step()
                sched_d.step()
                if average is not None:
                    average.update_parameters(generator)
                step += 1
                values = _mean_over_ranks({k: float(v) for k, v in result.items()}, process, device)
                bar.update(1)
                bar.set_postfix(d=f"{values['loss_d']:.3f}", g=f"{values['loss_g']:.3f}")
                if process.main:
                    if step % phase.log_every == 0:
                        log.write({"step": step, "seconds": seconds0 + time.perf_counter() - started, "lr": lr, **values})
                    if phase.sample_every and (step % phase.sample_every == 0 or step == phase.steps):
                        shown_g = generator if average is None else average.module
                        _cgan_grid(encoder, shown_g, shown, profile, out / "samples" / f"step_{step:06d}.png", device, fmt)
                    if validation is not None and (step % phase.validate_every == 0 or step == phase.steps):
                        shown_g = generator if average is None else average.module
                        scores = validation.run(encoder, shown_g, device, step, seconds0 + time.perf_counter() - started)
                        if scores["score"] < best_score:
                            best_score = scores["score"]
                            save_checkpoint(out / "best.pt", {**payload_now(), "optimizers": {}, "schedulers": {},
                                                              "extra": {**payload_now()["extra"], "validation": scores}})
                    if step % phase.checkpoint_every == 0 or step == phase.steps:
                        save_checkpoint(last, payload_now())
                if _any_rank(stop.raised is not None, process, device):
                    if process.main:
                        save_checkpoint(last, payload_now())
                    raise KeyboardInterrupt
        if process.main and not last.exists():
            save_checkpoint(last, payload_now())
    finally:
        bar.close()
        if log is not None:
            log.close()
        if validation is not None:
            validation.close()
    _sync_report({"generator": generator, "discriminator": discriminator}, process, out)
    return TrainResult(CGAN, out, last, None, out / "losses.csv", step, time.perf_counter() - started)


class _Validation:
    """``validate_every``: G's layouts on held-out tiles scored (:func:`streetlib.quality.validation_score`),
    one row of ``validation.csv`` per evaluation."""

    COLUMNS = ["step", "seconds", "score", "ks", "largest_piece_median", "dead_end_ratio", "water_share_of_streets",
               "street_share_parkland", "street_share_residential",
               *(f"{kind}_{m}" for kind in ("w1", "synthesized_mean") for m in PAPER_METRICS)]

    def __init__(self, profile: Profile, data: Path, out: Path, *, resume_step: int | None):
        from streetlib.dataset import read_tile, tile_ids
        from streetlib.quality import raster_scores

        manifest = load_manifest(data)
        ids = tile_ids(manifest, profile.loader.select_split)
        if not ids:
            raise StreetlibError(f"validate_every: dataset {data} has no tiles in split {profile.loader.select_split!r}")
        picks = np.unique(np.linspace(0, len(ids) - 1, min(profile.loader.validation_tiles, len(ids))).round().astype(int))
        self.tiles = [read_tile(data, ids[int(i)], manifest) for i in picks]
        self.real_rows = [raster_scores(t.streets, t, seed=profile.seed + i) for i, t in enumerate(self.tiles)]
        self.profile = profile
        self.log = _LossLog(out / "validation.csv", self.COLUMNS, resume_step=resume_step)

    def run(self, encoder: nn.Module, generator: Generator, device: torch.device, step: int, seconds: float) -> dict[str, Any]:
        from streetlib.quality import validation_score
        from streetlib.synthesize import Synthesizer

        synth = Synthesizer(encoder, generator, self.profile, device, Path("training"))
        scores = validation_score(synth, self.tiles, seed=self.profile.seed, real_rows=self.real_rows)
        self.log.write({"step": step, "seconds": seconds, **{k: scores.get(k) for k in self.COLUMNS[2:]}})
        # plain floats: the best checkpoint holds them and loads with weights_only=True
        return {k: float(v) for k, v in scores.items() if not k.endswith("_rows")}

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
    input_noise: float = 0.0,
) -> dict[str, torch.Tensor]:
    """One training step of the cGAN: one D step, then one G step (the paper's alternation).

    Parameters
    ----------
    encoder : the frozen encoder of A (eval mode, no gradients)
    g, d : generator and discriminator (plain or DistributedDataParallel-wrapped), train mode
    cond : (B, C_in, S, S) encoded conditions; real : (B, 1, S, S) street targets in [-1, 1]
    autocast : context factory (bf16 autocast on CUDA, else a no-op)
    l1_weight : weight of the optional L1(G(F), y) term in L_G (0 = the paper)
    input_noise : std of Gaussian noise added to every image D sees, real and fake
        (instance noise; 0 = the paper). Real streets are exactly -1/+1, which tanh only
        reaches in saturation: without noise D can tell fakes by their exactness and push
        G into saturated tanh units whose gradients vanish.

    Returns
    -------
    detached scalar tensors ``loss_d``, ``loss_g``, ``d_real``, ``d_fake`` (mean patch
    scores in the D step) and ``l1`` (mean |G(F) - y|, logged even when not trained on).
    """
    with torch.no_grad(), autocast():
        features = encoder(cond)
    with autocast():
        fake = g(features)
    # D step on one batch [real; fake]. The G step scores the fakes inside the same kind of
    # batch, so D's BatchNorm normalises them alike in both steps (scoring fakes alone would
    # give G a different D from the one just trained).
    pair = torch.cat([features, features])

    def noisy(y: torch.Tensor) -> torch.Tensor:
        return y + input_noise * torch.randn_like(y) if input_noise > 0 else y

    with autocast():
        scores = d(noisy(torch.cat([real, fake.detach()])), pair)
    d_real, d_fake = scores.float().chunk(2)
    loss_d = lsgan_discriminator_loss(d_real, d_fake)
    opt_d.zero_grad(set_to_none=True)
    loss_d.backward()
    opt_d.step()
    # G step through the unwrapped D: D's gradients here are not all-reduced (opt_d zeroes them)
    with autocast():
        d_fake_g = _unwrap(d)(noisy(torch.cat([real, fake])), pair).float().chunk(2)[1]
    loss_g = lsgan_generator_loss(d_fake_g)
    with torch.set_grad_enabled(l1_weight > 0):
        l1 = torch.mean(torch.abs(fake.float() - real))
    if l1_weight > 0:
        loss_g = loss_g + l1_weight * l1
    opt_g.zero_grad(set_to_none=True)
    loss_g.backward()
    opt_g.step()
    return {"loss_d": loss_d.detach(), "loss_g": loss_g.detach(), "d_real": d_real.detach().mean(),
            "d_fake": d_fake.detach().mean(), "l1": l1.detach()}


def _cgan_grid(encoder, generator: Generator, shown, profile: Profile, path: Path, device, fmt) -> None:
    import matplotlib.pyplot as plt

    from streetlib.encoding import target_to_streets
    from streetlib.plot import save_figure, streets_over_land_use

    cond = shown["condition"].to(device).contiguous(memory_format=fmt)
    rng = torch.Generator(device=device).manual_seed(profile.seed)
    with torch.no_grad():
        features = encoder(cond)
        with generator.sampling(0.0, "none"):
            plain = target_to_streets(generator(features).float())
        with generator.sampling(profile.generator.train_dropout, "all", rng):
            dropped = target_to_streets(generator(features).float())
    real = target_to_streets(shown["target"])
    landuse = shown["landuse"].numpy()
    columns = [
        ("real over land use", lambda i: streets_over_land_use(real[i], landuse[i])),
        ("real", lambda i: real[i]),
        ("G(F_s), no dropout", lambda i: plain[i]),
        (f"G(F_s), dropout {profile.generator.train_dropout:g}", lambda i: dropped[i]),
        ("G over land use", lambda i: streets_over_land_use(plain[i], landuse[i])),
    ]
    n = len(shown["ids"])
    fig, axes = plt.subplots(n, len(columns), figsize=(2.2 * len(columns), 2.3 * n), squeeze=False)
    for i in range(n):
        for j, (title, draw) in enumerate(columns):
            ax = axes[i, j]
            image = draw(i)
            ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="nearest") if image.ndim == 2 else ax.imshow(image, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(title, fontsize=8)
        axes[i, 0].set_ylabel(shown["ids"][i], fontsize=6)
    fig.suptitle(f"cGAN, step {int(path.stem.split('_')[-1])}: held-out tiles", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=80)
    plt.close(fig)
