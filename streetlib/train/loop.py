"""The one training loop both phases run, and what it shares: results, loss logs, stop flag, schedules.

:func:`run_loop` iterates over a phase's batches: one optimisation step
(the phase's ``step_fn``), a row of ``losses.csv`` every ``log_every`` steps,
the phase's periodic hooks (held-out evaluation, sample grids, validation) in
order, ``last.pt`` every ``checkpoint_every`` steps and at the end, and on
SIGINT/SIGTERM a checkpoint after the current step, then ``KeyboardInterrupt``.
Resuming continues from ``last.pt`` with the same batches (they are a pure
function of seed and step, :mod:`streetlib.train.data`), so on one process N
steps + resume + M steps gives the same weights as N + M steps straight.
"""

from __future__ import annotations

import csv
import dataclasses
import random
import signal
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from torch import nn
from tqdm.auto import tqdm

from streetlib.atomic import atomic_path, write_text_atomic
from streetlib.errors import StreetlibError
from streetlib.profile import Phase, Profile, load_profile, profile_from_dict, profile_to_dict
from streetlib.train.checkpoint import save_checkpoint
from streetlib.train.distributed import Process, any_rank, mean_over_ranks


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


class LossLog:
    """Append rows to losses.csv; on resume, rows after the checkpoint's step are dropped."""

    def __init__(self, path: Path, columns: list[str], *, resume_step: int | None):
        self.path, self.columns = path, columns
        kept: list[dict[str, str]] = []
        if resume_step is not None and path.is_file():
            with open(path, newline="") as handle:
                kept = [row for row in csv.DictReader(handle) if int(row["step"]) <= resume_step]
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
            writer = csv.DictWriter(handle, columns)
            writer.writeheader()
            writer.writerows({k: row.get(k, "") for k in columns} for row in kept)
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


def resumable(last: Path, resume: bool) -> bool:
    """Whether to resume from ``last``: a run killed before its first checkpoint has none, and
    ``--resume`` then starts it from step 0 (with a warning) rather than refusing, so that the same
    command finishes the run whenever it was stopped."""
    if resume and not last.is_file():
        warnings.warn(f"--resume: {last} does not exist yet (stopped before its first checkpoint?); "
                      "starting from step 0", stacklevel=3)
        return False
    return resume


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


class StopFlag:
    """SIGINT/SIGTERM set a flag; the loop checkpoints after the current step and stops."""

    def __init__(self) -> None:
        self.raised: int | None = None

    @contextmanager
    def installed(self) -> Iterator[StopFlag]:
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


def as_profile(config: Profile | str | Path | Mapping[str, Any]) -> Profile:
    if isinstance(config, Profile):
        return config
    if isinstance(config, Mapping):
        return profile_from_dict(dict(config), where="config")
    return load_profile(config)


def resolve_run(profile: Profile, data: str | Path | None, run: str | Path | None, device: str | None, steps: int | None, phase: str) -> tuple[Profile, Path, Path]:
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


def precision(profile: Profile, device: torch.device):
    """(autocast context factory, memory format): bf16 + channels_last only on CUDA."""
    cuda = device.type == "cuda"
    bf16 = cuda and profile.precision.bf16
    fmt = torch.channels_last if cuda and profile.precision.channels_last else torch.contiguous_format

    def autocast():
        return torch.autocast("cuda", dtype=torch.bfloat16) if bf16 else nullcontext()

    return autocast, fmt


def make_optimizer(module: nn.Module, phase: Phase):
    opt = torch.optim.Adam(module.parameters(), lr=phase.optim.lr, betas=tuple(phase.optim.betas))
    if phase.optim.schedule == "linear":
        sched = torch.optim.lr_scheduler.LambdaLR(opt, LinearDecay(phase.optim.decay_from, phase.steps))
    else:
        sched = torch.optim.lr_scheduler.StepLR(opt, step_size=phase.optim.lr_step, gamma=phase.optim.lr_gamma)
    return opt, sched


def fast_forward(scheduler: torch.optim.lr_scheduler.LRScheduler, step: int) -> None:
    """Put a freshly made scheduler (and its optimizer's learning rates) where ``step`` steps would.

    Steps it ``step`` times from the profile's rates: some schedules (StepLR) update the rate from
    the last one, not in closed form, and a loaded optimizer state brings the rates it was saved with.
    """
    for group, lr in zip(scheduler.optimizer.param_groups, scheduler.base_lrs):
        group["lr"] = lr
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "scheduler.step() before optimizer.step()": nothing is being skipped here
        for _ in range(step - scheduler.last_epoch):
            scheduler.step()


@dataclasses.dataclass(frozen=True)
class LinearDecay:
    """Learning-rate factor of pix2pix's schedule: 1 up to step ``start``, then linearly to 0 at ``stop``."""

    start: int
    stop: int

    def __call__(self, step: int) -> float:
        if step < self.start:
            return 1.0
        return max(0.0, (self.stop - step) / max(1, self.stop - self.start))


def write_config(directory: Path, profile: Profile) -> None:
    write_text_atomic(directory / "config.yaml", yaml.safe_dump(profile_to_dict(profile), sort_keys=False))


@dataclasses.dataclass
class LoopState:
    """Where a phase is: steps completed, and its wall time (summed over resumes)."""

    step: int
    seconds0: float = 0.0
    started: float = dataclasses.field(default_factory=time.perf_counter)

    def seconds(self) -> float:
        return self.seconds0 + time.perf_counter() - self.started


def run_loop(
    *,
    desc: str,
    batches: Iterable[Mapping[str, Any]],
    state: LoopState,
    phase: Phase,
    step_fn: Callable[[Mapping[str, Any]], tuple[dict[str, float], float]],
    payload: Callable[[], dict[str, Any]],
    last: Path,
    log: LossLog | None,
    process: Process,
    device: torch.device,
    hooks: Sequence[tuple[int, Callable[[], None]]] = (),
    postfix: Callable[[Mapping[str, float]], Mapping[str, str]] = lambda values: {},
    progress: bool = True,
) -> None:
    """Train one phase from ``state.step`` to ``phase.steps``.

    Parameters
    ----------
    batches : the phase's batches for the remaining steps
    step_fn : one optimisation step on a batch -> (losses as floats, the learning rate it used)
    payload : the checkpoint as it stands now (:mod:`streetlib.train.checkpoint`)
    hooks : (every, fn) pairs, run in order on rank 0 after the loss row, when the step is a
        multiple of ``every`` or the last one; ``every`` 0 never runs
    postfix : losses -> what the progress bar shows
    """
    stop = StopFlag()
    bar = tqdm(total=phase.steps, initial=state.step, desc=desc, unit="step", disable=not (progress and process.main))
    try:
        with stop.installed():
            for batch in batches:
                values, lr = step_fn(batch)
                state.step += 1
                values = mean_over_ranks(values, process, device)
                bar.update(1)
                bar.set_postfix(postfix(values))
                if process.main:
                    if state.step % phase.log_every == 0:
                        log.write({"step": state.step, "seconds": state.seconds(), "lr": lr, **values})
                    for every, hook in hooks:
                        if every and (state.step % every == 0 or state.step == phase.steps):
                            hook()
                    if state.step % phase.checkpoint_every == 0 or state.step == phase.steps:
                        save_checkpoint(last, payload())
                if any_rank(stop.raised is not None, process, device):
                    if process.main:
                        save_checkpoint(last, payload())
                    raise KeyboardInterrupt
    finally:
        bar.close()
