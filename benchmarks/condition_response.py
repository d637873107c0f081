"""Do conditions reach the streets? Street pixels a model draws on tiles whose conditions are uniform.

Each case is one tile of the model's size whose land use, population density
and terrain are the same everywhere: land of no mapped use ("other", what an
extract without land-use polygons gives everywhere); water; parkland, industrial and commercial
land with nobody living there; residential land at 200 and at 8,000 persons/km²;
and residential land at 3,000 persons/km², flat and on a 25 % slope (a tilted
plane, 14 degrees). ``--samples`` layouts per case (dropout at the rate G was
trained with, seeds 0..n-1); the table gives the mean share of street pixels
(> 127) and its standard deviation over the samples.

Targets of the shipped model (docs/model.md): water at most 2 % street pixels,
parkland at most half of dense residential, dense residential at least 1.2x sparse.

Usage::

    .venv/bin/python benchmarks/condition_response.py --checkpoint world
    .venv/bin/python benchmarks/condition_response.py --checkpoint runs/sample/cgan/last.pt --json out.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: case -> (land-use code, persons/km², slope rise/run)
CASES = {
    "other (unmapped) land, nobody living": (0, 0.0, 0.0),
    "other (unmapped) land, 3000 /km²": (0, 3000.0, 0.0),
    "water": (8, 0.0, 0.0),
    "parkland, nobody living": (4, 0.0, 0.0),
    "industrial": (3, 0.0, 0.0),
    "commercial": (2, 0.0, 0.0),
    "residential, 200 /km²": (1, 200.0, 0.0),
    "residential, 8000 /km²": (1, 8000.0, 0.0),
    "residential 3000 /km², flat": (1, 3000.0, 0.0),
    "residential 3000 /km², 25 % slope": (1, 3000.0, 0.25),
}


def uniform_tile(size_px: int, code: int, density: float, slope: float, resolution_m: float = 5.0) -> dict:
    """Raw condition bands of one tile whose conditions are the same everywhere (a tilted plane for slope)."""
    x_m = np.arange(size_px, dtype=np.float32)[None, :] * resolution_m
    return {
        "landuse": np.full((size_px, size_px), code, np.uint8),
        "population": np.full((size_px, size_px), density, np.float32),
        "elevation": np.repeat(slope * x_m, size_px, axis=0).astype(np.float32),
        "resolution_m": resolution_m,
    }


def condition_response(synth, *, samples: int = 16, seed: int = 0) -> dict[str, dict[str, float]]:
    """Per case: mean and standard deviation over the samples of the street pixel share."""
    size = synth.profile.tile_size_px
    out = {}
    for name, (code, density, slope) in CASES.items():
        rasters = synth.sample(uniform_tile(size, code, density, slope), n=samples, dropout=None, seed=seed)
        shares = (rasters > 127).mean(axis=(1, 2))
        out[name] = {"street_share": float(shares.mean()), "std": float(shares.std())}
    return out


def targets(table: dict[str, dict[str, float]]) -> dict[str, tuple[float, bool]]:
    """The shipped model's three condition-response targets: (value, met)."""
    water = table["water"]["street_share"]
    park = table["parkland, nobody living"]["street_share"]
    dense = table["residential, 8000 /km²"]["street_share"]
    sparse = table["residential, 200 /km²"]["street_share"]
    return {
        "water street share <= 2 %": (water, water <= 0.02),
        "parkland / dense residential <= 0.5": (park / dense if dense else float("nan"), dense > 0 and park <= 0.5 * dense),
        "dense / sparse residential >= 1.2": (dense / sparse if sparse else float("nan"), dense >= 1.2 * sparse),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", required=True, action="append",
                        help="a shipped model name (world) or a cGAN checkpoint; repeat to compare")
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--json", help="write the tables here")
    args = parser.parse_args(argv)

    import torch

    from streetlib.synthesize import load_synthesizer

    torch.set_num_threads(args.threads)
    tables = {}
    for checkpoint in args.checkpoint:
        synth = load_synthesizer(checkpoint)
        tables[checkpoint] = condition_response(synth, samples=args.samples, seed=args.seed)
    names = list(tables)
    print(f"street pixel share on uniform tiles, mean ± std over {args.samples} samples (dropout: the training rate)\n")
    print("| case | " + " | ".join(names) + " |")
    print("| --- | " + " | ".join("---:" for _ in names) + " |")
    for case in CASES:
        cells = [f"{100 * tables[n][case]['street_share']:.1f} % ± {100 * tables[n][case]['std']:.1f}" for n in names]
        print(f"| {case} | " + " | ".join(cells) + " |")
    for name in names:
        met = targets(tables[name])
        print(f"\n{name}: " + "; ".join(f"{k}: {v:.3g} ({'met' if ok else 'missed'})" for k, (v, ok) in met.items()))
    if args.json:
        Path(args.json).write_text(json.dumps(
            {n: {"cases": t, "targets": {k: list(v) for k, v in targets(t).items()}} for n, t in tables.items()},
            indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
