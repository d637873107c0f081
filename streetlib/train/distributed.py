"""Scale-out under ``torchrun``: process group, CPU threads, DDP wrapping, values averaged over ranks.

Run any training command under ``torchrun --nproc_per_node N``: each process
takes ``batch_size`` tiles per step from its shard of a per-epoch permutation
(:class:`streetlib.train.data.StepBatches`), models are wrapped in
DistributedDataParallel and rank 0 writes all files. On one process every
function here is a no-op.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import torch
import torch.distributed as dist
from torch import nn

from streetlib.atomic import locked, write_json_atomic
from streetlib.profile import Profile


@dataclasses.dataclass(frozen=True)
class Process:
    rank: int = 0
    world: int = 1
    local_rank: int = 0
    started_group: bool = False

    @property
    def main(self) -> bool:
        return self.rank == 0


def init_process(device_name: str) -> Process:
    """Join the process group when started by torchrun (WORLD_SIZE > 1 in the environment)."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return Process()
    rank, local_rank = int(os.environ["RANK"]), int(os.environ.get("LOCAL_RANK", "0"))
    if dist.is_initialized():
        return Process(rank, world, local_rank, started_group=False)
    use_cuda = device_name != "cpu" and torch.cuda.is_available()
    if use_cuda:
        torch.cuda.set_device(local_rank)
    dist.init_process_group("nccl" if use_cuda else "gloo")
    return Process(rank, world, local_rank, started_group=True)


@contextmanager
def process_group(device_name: str) -> Iterator[Process]:
    """:func:`init_process` for the length of a training call; the group it started is left after it.

    On a normal end every rank first waits for the others at a barrier: a rank that tore its gloo
    group down while the other still had work in flight was seen to abort ("terminate called
    without an active exception", now and then in ``tests/test_ddp.py`` under load). After an error
    there is no barrier, so a failing rank cannot hang the others.
    """
    process = init_process(device_name)
    try:
        yield process
        if process.started_group:
            dist.barrier()
    finally:
        if process.started_group:
            dist.destroy_process_group()


@contextmanager
def cpu_threads(profile: Profile, process: Process) -> Iterator[None]:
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


@contextmanager
def run_lock(out: Path, process: Process) -> Iterator[None]:
    """The main process holds the lock of a phase's run directory (:func:`streetlib.atomic.locked`) for one
    training call: a second training into it fails at once with a line instead of interleaving checkpoints.
    The other ranks write nothing there."""
    if not process.main:
        yield
        return
    with locked(out, what="training"):
        yield


def any_rank(flag: bool, process: Process, device: torch.device) -> bool:
    if process.world == 1:
        return flag
    value = torch.tensor([1.0 if flag else 0.0], device=device)
    dist.all_reduce(value)
    return bool(value.item() > 0)


def mean_over_ranks(values: dict[str, float], process: Process, device: torch.device) -> dict[str, float]:
    if process.world == 1:
        return values
    t = torch.tensor(list(values.values()), device=device, dtype=torch.float64)
    dist.all_reduce(t)
    return dict(zip(values, (t / process.world).tolist()))


def wrap(module: nn.Module, process: Process, device: torch.device) -> nn.Module:
    if process.world == 1:
        return module
    from torch.nn.parallel import DistributedDataParallel

    return DistributedDataParallel(module, device_ids=[device.index] if device.type == "cuda" else None)


def unwrap(module: nn.Module) -> nn.Module:
    return getattr(module, "module", module)


def fingerprint(module: nn.Module) -> list[float]:
    """Per-parameter sums (float64): equal lists mean equal weights to rounding."""
    return [float(p.detach().double().sum()) for p in unwrap(module).parameters()]


def sync_report(modules: Mapping[str, nn.Module], process: Process, directory: Path) -> None:
    """Gather each rank's parameter fingerprints; rank 0 writes ddp_sync.json."""
    if process.world == 1:
        return

    mine = {name: fingerprint(m) for name, m in modules.items()}
    gathered: list[Any] = [None] * process.world
    dist.all_gather_object(gathered, mine)
    if process.main:
        in_sync = all(g == gathered[0] for g in gathered)
        write_json_atomic(directory / "ddp_sync.json", {"world_size": process.world, "in_sync": in_sync, "ranks": gathered})
