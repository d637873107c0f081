"""What each term of L_G charges for layouts of training tiles: the real one, moved, thinned, empty, G's.

For a training snapshot (it must keep D), tiles of ``--split`` in batches of 8 are scored as
training scores G's tiles: D in train mode on the batch [real; candidate] with the input blur the
run trained with, and each term of L_G against the paired real tile: the adversarial term (mean over
D's scales), feature matching per position and on each block's per-channel tile means
(``feature_matching_loss(pool=True)``), 1 - clDice and the street-share term over the run's cells;
then the paired terms weighted as the run weighs them. The candidates: the real layout; moved by
32 px (``torch.roll``, both axes); another tile's real layout; the real with its right half or with
a random half of its 32 px cells erased; an empty tile; G's layout (its last weights, dropout 0.2).
A loss that charges a moved real layout more than an empty tile pays a G that is unsure where a
street goes to leave it out. Answers "What L_G charges for a misplaced street" in
benchmarks/RESULTS.md.

Usage::

    .venv/bin/python benchmarks/misplaced_streets.py --data data/world_model --tiles 400 \\
        runs/NAME/cgan/snapshots/step_010000.pt
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

CELL_PX = 32


def candidates(real, generated, rng):
    """Name -> (B, 1, H, W) layout in [-1, 1] for a batch of real targets and G's layouts."""
    import torch

    B, _, H, W = real.shape
    right_erased = real.clone()
    right_erased[..., W // 2:] = -1.0
    cells = torch.rand(B, 1, H // CELL_PX, W // CELL_PX, generator=rng) < 0.5
    cells_erased = real.masked_fill(cells.repeat_interleave(CELL_PX, 2).repeat_interleave(CELL_PX, 3), -1.0)
    return {
        "real": real,
        f"real moved by {CELL_PX} px": torch.roll(real, (CELL_PX, CELL_PX), (2, 3)),
        "another tile's real": torch.roll(real, 1, 0),
        "real, right half erased": right_erased,
        f"real, half its {CELL_PX} px cells erased": cells_erased,
        "empty": -torch.ones_like(real),
        "G (dropout 0.2)": generated,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="train")
    parser.add_argument("--tiles", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args(argv)

    import numpy as np
    import torch
    from critic_choice import load_critic
    from tqdm import tqdm

    from streetlib.encoding import streets_to_target
    from streetlib.synthesize import load_synthesizer
    from streetlib.tileset import load_manifest, read_tile, spread, tile_ids
    from streetlib.train.losses import (
        cldice_loss,
        density_loss,
        feature_matching_loss,
        gaussian_blur,
        lsgan_generator_loss,
    )

    torch.set_num_threads(args.threads)
    manifest = load_manifest(args.data)
    tiles = [read_tile(args.data, i, manifest) for i in spread(tile_ids(manifest, args.split), args.tiles)]
    synth = load_synthesizer(args.checkpoint, average=False)  # the G that D was last trained against
    d, blur_px, step = load_critic(args.checkpoint)
    d.train()  # BatchNorm on the batch [real; candidate], as in training
    phase = synth.profile.train_cgan
    rng = torch.Generator().manual_seed(args.seed)
    sums: dict[str, list[np.ndarray]] = {}
    with torch.no_grad():
        for start in tqdm(range(0, len(tiles), 8), desc="batches", unit="batch"):
            batch = tiles[start:start + 8]
            features = synth.encoder(torch.stack([synth.encode(t) for t in batch]))
            with synth.generator.sampling(0.2, "all", torch.Generator().manual_seed(args.seed + start)):
                generated = synth.generator(features).float().clamp(-1.0, 1.0)
            real = torch.stack([streets_to_target(t.streets) for t in batch]).float().reshape(generated.shape)
            pair = torch.cat([features, features])
            for name, layout in candidates(real, generated, rng).items():
                judged = d(gaussian_blur(torch.cat([real, layout]), blur_px), pair, everything=True)
                kept = [activations for _, activations in judged]
                row = [
                    torch.stack([lsgan_generator_loss(scores.float().chunk(2)[1]) for scores, _ in judged]).mean(),
                    feature_matching_loss(kept),
                    feature_matching_loss(kept, pool=True),
                    cldice_loss((layout + 1) / 2, (real > 0).float()),
                    density_loss(layout, real, phase.density_cell_px),
                    ((layout + 1) / 2).mean() / ((real + 1) / 2).mean(),
                ]
                sums.setdefault(name, []).append(np.array([float(v) for v in row]))

    fm, cl = phase.feature_matching_weight, phase.cldice_weight
    print(f"{args.checkpoint} (step {step}), {len(tiles)} tiles of {args.split}; the run's weights: feature matching "
          f"{fm:g}{' (pooled)' if phase.feature_matching_pool else ''}, clDice {cl:g}, street share {phase.density_weight:g} "
          f"per {phase.density_cell_px} px cell\n")
    print(f"| layout | adversarial | feature matching per position | per tile mean | 1 - clDice | street share term "
          f"| street / real | adversarial + {fm:g} x per position + {cl:g} x clDice | with tile means instead |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, rows in sums.items():
        adversarial, per_position, pooled, topology, share_term, share = np.mean(rows, axis=0)
        print(f"| {name} | {adversarial:.3f} | {per_position:.4f} | {pooled:.4f} | {topology:.3f} | {share_term:.4f} "
              f"| {share:.2f} | {adversarial + fm * per_position + cl * topology:.3f} "
              f"| {adversarial + fm * pooled + cl * topology:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
