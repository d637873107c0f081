"""``streetlib export CHECKPOINT --out streetlib/models/NAME.pt [--recipe RECIPE]``: a trained cGAN as a shipped model.

``streetlib export SNAPSHOT SNAPSHOT ... --average --out NAME.pt`` ships the equal-weight mean of G
over snapshots of one run (:func:`streetlib.train.average_snapshots`).

``--resume-state`` writes instead the small state a later session continues the run from.

Keeps the encoder and G (its moving average when the checkpoint has one) in fp16,
with the profile, the recipe's SHA-256, steps, wall time and validation scores
(:func:`streetlib.train.export_model`). Load it with ``load_synthesizer(NAME)`` or
``--model NAME``.
"""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("export", help="a trained cGAN checkpoint as a small shipped model (fp16)")
    parser.add_argument("checkpoint", nargs="+", help="cGAN checkpoint, e.g. runs/world/cgan/best.pt; with --average, "
                        "several snapshots of one run")
    parser.add_argument("--out", required=True, help="model file, e.g. streetlib/models/world.pt")
    parser.add_argument("--recipe", help="the data recipe it was trained on (recorded with its SHA-256)")
    parser.add_argument("--machine", help="where it was trained, for the record (e.g. '2-core x86_64 VM, CPU')")
    parser.add_argument("--average", action="store_true",
                        help="ship the equal-weight mean of G (moving averages where saved) over the snapshots given")
    parser.add_argument("--resume-state", action="store_true",
                        help="write instead what a later session needs to continue the run (every network in fp16, "
                             "no optimizer state unless --optimizer): copy it to RUN/cgan/last.pt and train --resume")
    parser.add_argument("--optimizer", action="store_true", help="with --resume-state: keep Adam's moments (fp16)")
    parser.add_argument("--test-tiles", metavar="DATA", help="also bundle 16 tiles of this dataset's test split "
                        "beside the model (NAME_test_tiles.npz), for the notebooks and the card")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from streetlib.errors import StreetlibError
    from streetlib.models import MAX_BYTES
    from streetlib.train import export_model, export_resume_state

    if len(args.checkpoint) > 1 and not args.average:
        raise StreetlibError(f"{len(args.checkpoint)} checkpoints given: pass one, or add --average to ship the mean "
                             "of their G's")
    if args.average and args.resume_state:
        raise StreetlibError("--average writes a model to sample from, not a state to resume: drop one of the two")
    if args.resume_state:
        out = export_resume_state(args.checkpoint[0], args.out, optimizer=args.optimizer)
        print(f"resume state of {args.checkpoint[0]} -> {out}: {out.stat().st_size / 2**20:.1f} MB")
        return 0
    source = args.checkpoint if args.average else args.checkpoint[0]
    out = export_model(source, args.out, recipe=args.recipe, notes={"machine": args.machine} if args.machine else None)
    size = Path(out).stat().st_size
    warn = f" (over the {MAX_BYTES // 2**20} MB limit for a shipped file)" if size > MAX_BYTES else ""
    what = f"the mean of {len(source)} snapshots" if args.average else source
    print(f"exported {what} -> {out}: {size / 2**20:.1f} MB{warn}")
    if args.test_tiles:
        from streetlib.models import write_test_tiles

        tiles = write_test_tiles(args.test_tiles, Path(out).with_name(f"{Path(out).stem}_test_tiles.npz"))
        print(f"test tiles of {args.test_tiles} -> {tiles} ({tiles.stat().st_size / 2**20:.1f} MB)")
    return 0
