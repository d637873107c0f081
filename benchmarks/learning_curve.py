"""The learning curve of a cGAN run: its validation score and the five metrics against the step.

Reads ``RUN/cgan/validation.csv`` (written during training by ``train_cgan.validate_every``:
G's layouts on held-out tiles of the validation areas, scored by
``streetlib.quality.validation_score``) and ``RUN/cgan/losses.csv``; draws a figure (PNG +
PDF) and prints a markdown table (every ``--every``-th row, and the best).

Usage::

    .venv/bin/python benchmarks/learning_curve.py --run runs/world --out docs/world_learning_curve.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

METRICS = ("connectivity_index", "intersection_count", "total_street_length_m", "transportation_convenience",
           "metric_reach_m")
LABELS = {"connectivity_index": "t_ci", "intersection_count": "t_id", "total_street_length_m": "g_sl",
          "transportation_convenience": "g_tc", "metric_reach_m": "g_mr"}


def plot_learning_curve(validation, losses, *, title: str = ""):
    """Score and per-metric W1/σ against the step (left), losses smoothed (right)."""
    import matplotlib.pyplot as plt

    fig, (left, middle, right) = plt.subplots(1, 3, figsize=(14, 3.8))
    left.plot(validation["step"], validation["score"], "k-o", ms=3, label="score (mean W1/σ)")
    left.plot(validation["step"], validation["ks"], "-s", color="tab:gray", ms=3, label="mean KS")
    best = validation.loc[validation["score"].idxmin()]
    left.axvline(best["step"], color="tab:red", lw=0.8, ls="--", label=f"best: step {int(best['step'])}")
    left.set_xlabel("step")
    left.set_title("validation score (lower is closer)", fontsize=9)
    left.legend(fontsize=7)
    for metric in METRICS:
        middle.plot(validation["step"], validation[f"w1_{metric}"], "-o", ms=2, label=LABELS[metric])
    middle.set_xlabel("step")
    middle.set_title("W1/σ per metric", fontsize=9)
    middle.legend(fontsize=7, ncol=2)
    window = max(1, len(losses) // 100)
    for column in ("loss_d", "loss_g"):
        right.plot(losses["step"], losses[column].rolling(window, min_periods=1).mean(), label=column)
    right.plot(validation["step"], validation["largest_piece_median"], "k--", lw=1, label="largest piece (median share)")
    right.set_xlabel("step")
    right.set_title("losses (smoothed) and connectedness", fontsize=9)
    right.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, help="run directory (RUN/cgan/validation.csv)")
    parser.add_argument("--out", help="figure path (PNG + PDF)")
    parser.add_argument("--every", type=int, default=2, help="table rows: every N-th evaluation")
    args = parser.parse_args(argv)

    from streetlib.plot import save_figure
    from streetlib.train import read_losses

    validation = read_losses(Path(args.run) / "cgan" / "validation.csv")
    losses = read_losses(Path(args.run) / "cgan")
    if args.out:
        save_figure(plot_learning_curve(validation, losses, title=f"{args.run}: validation areas"), args.out)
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
