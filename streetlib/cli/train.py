"""``streetlib train autoencoder|cgan --profile P [--data DIR] [--run RUNDIR] [--device auto|cpu|cuda] [--resume] [--steps N]``.

Runs under ``torchrun --nproc_per_node N -m streetlib.cli train ...`` too
(DistributedDataParallel, one process per device or CPU share).
"""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("train", help="train the autoencoder, then the cGAN")
    parser.add_argument("phase", choices=["autoencoder", "cgan"], help="which network to train")
    parser.add_argument("--profile", required=True, help="training profile YAML, e.g. configs/sample.yaml")
    parser.add_argument("--data", help="dataset directory (default: the profile's 'data')")
    parser.add_argument("--run", help="run directory (default: the profile's 'run', else runs/<name>)")
    parser.add_argument("--device", choices=["auto", "cpu", "cuda"], help="default: the profile's (auto)")
    parser.add_argument("--resume", action="store_true", help="continue from <run>/<phase>/last.pt (from step 0, with a warning, if there is none yet)")
    parser.add_argument("--steps", type=int, help="total steps of the phase (default: the profile's)")
    parser.add_argument("--autoencoder", help="cgan only: autoencoder checkpoint (default <run>/autoencoder/best.pt)")
    parser.add_argument("--init-from", help="cgan only: start from this cGAN checkpoint's networks where the profile's "
                        "have the same parts (new parts start fresh), at its step")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from streetlib.profile import load_profile
    from streetlib.train import train_autoencoder, train_cgan

    profile = load_profile(args.profile)
    common = dict(data=args.data, run=args.run, device=args.device, resume=args.resume, steps=args.steps,
                  progress=not args.quiet)
    if args.phase == "autoencoder":
        result = train_autoencoder(profile, **common)
    else:
        result = train_cgan(profile, autoencoder=args.autoencoder, init_from=args.init_from, **common)
    import os

    if int(os.environ.get("RANK", "0")) == 0:
        best = f", best {result.best}" if result.best else ""
        print(f"{result.phase}: {result.step} steps in {result.seconds:.0f} s -> {result.last}{best}")
    return 0
