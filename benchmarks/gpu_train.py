"""Train a cGAN profile on a packed dataset for a fixed wall time: the device runs of the layouts issue.

A lent accelerator machine has PyTorch, numpy and scipy but not GDAL, geopandas or shapely, and
nothing can be downloaded there. This script needs only streetlib's training code (which reads a
packed dataset, :func:`streetlib.tileset.pack_dataset`, without rasterio), torch, numpy, PyYAML and
tqdm (``benchmarks/gpu_train.sh`` installs the last two from wheels carried beside the pack where
the machine lacks them). On CUDA it trains in bf16 with channels_last (the profile's
``precision``); validation and sample grids need the extraction's libraries, so they are off here:
snapshots every ``--snapshot-every`` steps are scored afterwards on a CPU machine
(``benchmarks/validate_checkpoints.py``). At the wall-time limit the loop checkpoints the current
step and stops, and ``RUN/cgan/last.pt`` loads with the CPU tools (``--resume`` continues it).

Writes ``RUN/cgan/gpu_run.json``: device, steps trained, seconds, steps per second.

Usage::

    .venv/bin/streetlib data pack data/world_model --out build/world_model.npz
    python benchmarks/gpu_train.py --pack build/world_model.npz --profile benchmarks/profiles/layout_msd_z.yaml \\
        --init-from training/world_resume.pt --run runs/gpu --minutes 8 --device cuda

or from step 0 with ``--autoencoder training/scratch_structure_resume.pt`` in place of ``--init-from``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pack", required=True, help="packed dataset (streetlib data pack DATASET --out FILE.npz)")
    parser.add_argument("--profile", required=True, help="cGAN profile YAML")
    parser.add_argument("--run", required=True, help="run directory")
    parser.add_argument("--init-from", help="cGAN checkpoint to start from (streetlib train cgan --init-from)")
    parser.add_argument("--autoencoder", help="or from step 0 on this checkpoint's encoder (an autoencoder's, or a "
                        "cGAN state's: streetlib train cgan --autoencoder)")
    parser.add_argument("--resume", action="store_true", help="continue RUN/cgan/last.pt instead")
    parser.add_argument("--minutes", type=float, default=None, help="stop (with a checkpoint) after this wall time")
    parser.add_argument("--steps", type=int, default=None, help="total steps (default: the profile's)")
    parser.add_argument("--batch-size", type=int, default=None, help="default: the profile's")
    parser.add_argument("--snapshot-every", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=None, help="DataLoader workers (default: 4 on CUDA, else 0)")
    parser.add_argument("--device", default="cuda", choices=["cuda", "cpu"])
    args = parser.parse_args(argv)

    import torch

    from streetlib.atomic import write_json_atomic
    from streetlib.errors import StreetlibError
    from streetlib.profile import load_profile
    from streetlib.train import train_cgan

    if args.device == "cuda" and not torch.cuda.is_available():
        print("gpu_train: error: no CUDA device here; use --device cpu", file=sys.stderr)
        return 2
    profile = load_profile(args.profile)
    phase = dataclasses.replace(profile.train_cgan, validate_every=0, sample_every=0,
                                snapshot_every=args.snapshot_every,
                                batch_size=args.batch_size or profile.train_cgan.batch_size)
    workers = args.workers if args.workers is not None else (4 if args.device == "cuda" else 0)
    profile = profile.replace(train_cgan=phase, threads=0 if args.device == "cuda" else profile.threads,
                              loader=dataclasses.replace(profile.loader, workers=workers))
    if args.minutes:  # the loop checkpoints the step it is in and stops on SIGTERM
        timer = threading.Timer(args.minutes * 60, os.kill, (os.getpid(), signal.SIGTERM))
        timer.daemon = True
        timer.start()
    started = time.perf_counter()
    first_step = _start_step(args)
    try:
        result = train_cgan(profile, data=args.pack, run=args.run, device=args.device, resume=args.resume,
                            steps=args.steps, init_from=args.init_from, autoencoder=args.autoencoder, progress=False)
        step = result.step
    except KeyboardInterrupt:  # the wall-time limit: last.pt holds the step it stopped at
        from streetlib.train import load_checkpoint

        step = int(load_checkpoint(Path(args.run) / "cgan" / "last.pt")["step"])
    except StreetlibError as error:
        print(f"gpu_train: error: {error}", file=sys.stderr)
        return 2
    seconds = time.perf_counter() - started
    name = torch.cuda.get_device_name(0) if args.device == "cuda" else "cpu"
    summary = {"device": name, "profile": args.profile, "batch_size": phase.batch_size, "first_step": first_step,
               "last_step": step, "steps": step - first_step, "seconds": round(seconds, 1),
               "steps_per_s": round((step - first_step) / seconds, 3) if seconds > 0 else None}
    write_json_atomic(Path(args.run) / "cgan" / "gpu_run.json", summary)
    print(json.dumps(summary))
    return 0


def _start_step(args) -> int:
    from streetlib.train import load_checkpoint

    if args.resume:
        return int(load_checkpoint(Path(args.run) / "cgan" / "last.pt")["step"])
    return int(load_checkpoint(args.init_from)["step"]) if args.init_from else 0


if __name__ == "__main__":
    sys.exit(main())
