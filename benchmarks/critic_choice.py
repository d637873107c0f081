"""Layouts chosen by the model's own discriminator: k samples of a tile, the one D finds most real.

For each training checkpoint (it must keep its discriminator), every tile of ``--split`` gets k
layouts from one ``generate`` call seeded by the tile (``--seed`` + tile index); D, in eval mode
and with the input blur it was trained with, scores each (mean over D's scales of its mean patch
score) and the highest is kept (rejection sampling by the critic, after Azadi et al. 2019,
"Discriminator Rejection Sampling"). Printed per checkpoint, scored as
``benchmarks/validate_checkpoints.py`` scores (``streetlib.quality.validation_score``): plain
sampling, the first of the k (a plain sample of the same draw), and the critic's choice, with
junctions per tile and the share of tiles whose layout has no junction (connectivity index at most
1.05). The rule it answers is "The critic's choice" in benchmarks/RESULTS.md.

Usage::

    .venv/bin/python benchmarks/critic_choice.py --data data/world_model --tiles 698 --seed 1 \\
        runs/NAME/cgan/snapshots/step_019000.pt
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))


class Chosen:
    """A synthesizer whose ``sample`` keeps, of ``k`` layouts, the one D scores highest
    (``pick="first"``: the first of the k, a plain sample of the same draw)."""

    def __init__(self, synth, discriminator, blur_px: float, k: int, pick: str = "critic"):
        self.synth, self.discriminator, self.blur_px, self.k, self.pick = synth, discriminator, blur_px, k, pick

    def sample(self, tile, *, n: int = 1, dropout=None, seed: int = 0):
        import torch

        from streetlib.encoding import target_to_streets
        from streetlib.train.losses import gaussian_blur

        raw = self.synth.generate(tile, n=self.k, dropout=dropout, seed=seed)  # (k, H, W) in [-1, 1]
        if self.pick == "first":
            return target_to_streets(raw[:1].unsqueeze(1))
        with torch.no_grad():
            features = self.synth.encoder(self.synth.encode(tile).unsqueeze(0)).expand(self.k, -1, -1, -1)
            judged = self.discriminator(gaussian_blur(raw.unsqueeze(1), self.blur_px), features, everything=True)
            realness = torch.stack([scores.float().mean(dim=(1, 2, 3)) for scores, _ in judged]).mean(0)
        return target_to_streets(raw[int(realness.argmax())].unsqueeze(0).unsqueeze(1))


def load_critic(path: str):
    """The discriminator a training checkpoint saved, in eval mode, its input blur (px) and the step."""
    from streetlib.errors import StreetlibError
    from streetlib.nn import define_discriminator
    from streetlib.train.checkpoint import CGAN, checkpoint_profile, freeze, load_checkpoint, load_weights

    payload = load_checkpoint(path, kind=CGAN)
    if "discriminator" not in payload["models"]:
        raise StreetlibError(f"{path} keeps no discriminator (a shipped file?): pass a training checkpoint or snapshot")
    profile = checkpoint_profile(payload, path)
    d = define_discriminator(profile.generator_input_channels, profile.discriminator, profile.tile_size_px)
    load_weights(d, payload["models"]["discriminator"], path=path, name="discriminator")
    return freeze(d), profile.discriminator.input_blur_px, int(payload["step"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoints", nargs="+")
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--tiles", type=int, default=698)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--k", type=int, default=4, help="layouts drawn per tile for the critic to choose from")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args(argv)

    import numpy as np
    import torch
    from validate_checkpoints import label, scored_tiles

    from streetlib.quality import junction_free_share, validation_score
    from streetlib.synthesize import load_synthesizer

    torch.set_num_threads(args.threads)
    tiles, real, _ = scored_tiles(args.data, args.split, args.tiles, args.seed)

    print(f"{len(tiles)} tiles of {args.split} in {args.data}, k = {args.k}; real: "
          f"{np.mean([r['intersection_count'] for r in real]):.1f} junctions per tile, "
          f"{junction_free_share(real):.3f} of tiles without a junction\n")
    print("| checkpoint | step | sampling | score | junctions per tile | tiles without a junction | largest piece |"
          " dead ends / real |")
    print("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: |")
    for path in args.checkpoints:
        synth = load_synthesizer(path)
        critic, blur_px, step = load_critic(path)
        for name, sampler in (("plain", synth), (f"first of {args.k}", Chosen(synth, critic, blur_px, args.k, "first")),
                              (f"critic's choice of {args.k}", Chosen(synth, critic, blur_px, args.k))):
            s = validation_score(sampler, tiles, seed=args.seed, real_rows=real)
            print(f"| {label(path)} | {step} | {name} | {s['score']:.3f} | "
                  f"{s['synthesized_mean_intersection_count']:.1f} | {s['junction_free_share']:.3f} | "
                  f"{s['largest_piece_median']:.2f} | {s['dead_end_ratio']:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
