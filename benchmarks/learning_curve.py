"""The learning curve of a cGAN run: its validation score and the five metrics against the step.

Reads ``RUN/cgan/validation.csv`` (written during training by ``train_cgan.validate_every``:
G's layouts on held-out tiles of the validation areas, scored by
``streetlib.quality.validation_score``) and ``RUN/cgan/losses.csv``; draws a figure (PNG +
PDF) and prints a markdown table (every ``--every``-th row, and the best).

Usage::

    .venv/bin/python benchmarks/learning_curve.py --run runs/world --out docs/world_learning_curve.png

With ``--compare RUN ...`` (runs that started from one state, ``--run`` giving that state's own
curve), a second figure draws each run's score and junctions per tile against the step
(``--compare-out``). A ``--compare`` entry may also be a ``validation.csv`` itself (a committed
curve such as ``training/world_validation.csv``, the shipped lineage's), drawn under its file
name or under ``--compare-names``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from streetlib.metrics import PAPER_METRICS as METRICS  # noqa: E402
from streetlib.metrics import PAPER_SYMBOLS as LABELS  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, help="run directory (RUN/cgan/validation.csv)")
    parser.add_argument("--out", help="figure path (PNG + PDF)")
    parser.add_argument("--every", type=int, default=2, help="table rows: every N-th evaluation")
    parser.add_argument("--chosen", type=int, help="the step of the checkpoint that shipped, marked in the figure")
    parser.add_argument("--title", help="figure title (default: RUN: validation areas)")
    parser.add_argument("--compare", nargs="+", default=[], help="runs that continued from --run's --chosen step")
    parser.add_argument("--compare-out", help="figure of the compared runs (PNG + PDF)")
    parser.add_argument("--compare-names", nargs="+", help="legend names of the --compare entries (default: run names)")
    parser.add_argument("--compare-title", help="title of the comparison (default: continued from RUN)")
    parser.add_argument("--real-junctions", type=float, help="the real junctions per tile, drawn in the comparison")
    args = parser.parse_args(argv)
    if bool(args.compare) != bool(args.compare_out):
        parser.error("--compare and --compare-out go together: the runs to compare and the figure to draw them in")
    if args.compare_names and len(args.compare_names) != len(args.compare):
        parser.error(f"--compare-names needs one name per --compare entry ({len(args.compare)})")

    from streetlib.plot import plot_learning_curve, save_figure
    from streetlib.train import read_losses

    validation = read_losses(Path(args.run) / "cgan" / "validation.csv")
    if args.out:  # the losses only for the run's own figure: a comparison needs its validation curve alone
        losses = read_losses(Path(args.run) / "cgan")
        save_figure(plot_learning_curve(validation, losses, chosen_step=args.chosen,
                                        title=args.title or f"{args.run}: validation areas"), args.out)
    if args.compare:
        from streetlib.plot import plot_validation_curves

        start = None
        if args.chosen is not None and (validation["step"] == args.chosen).any():
            row = validation[validation["step"] == args.chosen].iloc[0]
            start = (args.chosen, float(row["score"]), float(row["synthesized_mean_intersection_count"]))
        names = args.compare_names or [Path(run).stem if run.endswith(".csv") else Path(run).name for run in args.compare]
        curves = {name: read_losses(Path(run) if run.endswith(".csv") else Path(run) / "cgan" / "validation.csv")
                  for name, run in zip(names, args.compare, strict=True)}
        save_figure(plot_validation_curves(curves, start=start, real_junctions=args.real_junctions,
                                           title=args.compare_title or f"continued from {args.run}"), args.compare_out)
    best = int(validation["score"].idxmin())
    picks = sorted(set(range(0, len(validation), args.every)) | {best, len(validation) - 1})
    print("| step | hours | score | KS | " + " | ".join(f"W1/σ {LABELS[m]}" for m in METRICS)
          + " | largest piece | dead ends / real | streets on water | street share of parkland | of residential |")
    print("| ---: | ---: | ---: | ---: | " + " | ".join("---:" for _ in METRICS) + " | ---: | ---: | ---: | ---: | ---: |")
    for i in picks:
        r = validation.iloc[i]
        mark = " **best**" if i == best else ""
        print(f"| {int(r['step'])}{mark} | {r['seconds'] / 3600:.2f} | {r['score']:.3f} | {r['ks']:.3f} | "
              + " | ".join(f"{r[f'w1_{m}']:.3f}" for m in METRICS)
              + f" | {r['largest_piece_median']:.2f} | {r['dead_end_ratio']:.2f} | {r['water_share_of_streets']:.4f} | "
                f"{r['street_share_parkland']:.3f} | {r['street_share_residential']:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
