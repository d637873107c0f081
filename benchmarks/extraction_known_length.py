"""Length of single streets of known length after the round trip: where pixel paths inflate it.

Each street is one line, burned the project's way (:func:`streetlib.rasterize.rasterize_streets`,
3 px at 5 m/px) alone on a 1 km tile, and extracted again; the score is the extracted length over
the true one, minus 1. Streets: straight, 700 m, at a random angle; and arcs of 600 m (at most 0.9 of
a circle) with a random radius. No junction, no neighbour, no border: what is measured is only how
the method draws a path through pixels. Methods: the default, the default without smoothing and/or
simplification, and the skimage + sknw baseline as it is and with its paths smoothed and simplified
as the default's (``extraction_roundtrip.baseline_graph``).

    .venv/bin/python benchmarks/extraction_known_length.py [--streets 60] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import shapely
from rasterio.transform import from_origin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from extraction_roundtrip import baseline_graph, baseline_raw  # noqa: E402

from streetlib.extract import extract_graph  # noqa: E402
from streetlib.rasterize import rasterize_streets  # noqa: E402

TRANSFORM = from_origin(0, 1000, 5, 5)  # a 1 km tile at 5 m/px
SIZE_PX = 200
VARIANTS = {
    "streetlib (default)": {},
    "default, no smoothing": {"smooth_iterations": 0},
    "default, simplified at 1 m": {"simplify_m": 1.0},
    "default, no simplification": {"simplify_m": 0.0},
    "default, neither": {"smooth_iterations": 0, "simplify_m": 0.0},
}
BASELINES = ("skimage + sknw (baseline)", "skimage + sknw, smoothed + simplified like the default")


def streets(n: int, seed: int) -> dict[str, list[shapely.LineString]]:
    """``n`` straight streets and ``n`` arcs, metres, near the centre of the 1 km tile."""
    rng = np.random.default_rng(seed)
    straight, arcs = [], []
    for _ in range(n):
        angle = rng.uniform(0, np.pi)
        centre = 500 + rng.uniform(-50, 50, 2)
        half = 350 * np.array([np.cos(angle), np.sin(angle)])
        straight.append(shapely.LineString([centre - half, centre + half]))
        radius = rng.uniform(60, 300)
        start = rng.uniform(0, 2 * np.pi)
        t = np.linspace(start, start + min(600 / radius, 0.9 * 2 * np.pi), 200)
        arcs.append(shapely.LineString(np.stack([500 + radius * np.cos(t), 500 + radius * np.sin(t)], 1)))
    return {"straight, 700 m": straight, "arcs, radius 60-300 m": arcs}


def total_length(G) -> float:
    return sum(float(d["length"]) for *_, d in G.edges(data=True))


def errors(line: shapely.LineString) -> dict[str, float]:
    image = rasterize_streets([line], TRANSFORM, (SIZE_PX, SIZE_PX))
    out = {name: total_length(extract_graph(image, transform=TRANSFORM, **params)) for name, params in VARIANTS.items()}
    raw = baseline_raw(image)
    out[BASELINES[0]] = total_length(baseline_graph(raw, TRANSFORM, None))
    out[BASELINES[1]] = total_length(baseline_graph(raw, TRANSFORM, None, like_default=True))
    return {name: length / line.length - 1 for name, length in out.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--streets", type=int, default=60, help="streets of each kind")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    kinds = streets(args.streets, args.seed)
    results = {kind: [errors(line) for line in lines] for kind, lines in kinds.items()}
    print(f"{args.streets} streets of each kind; length error, mean (sd) over streets\n")
    print("| method | " + " | ".join(kinds) + " |")
    print("| --- |" + " ---: |" * len(kinds))
    for name in [*VARIANTS, *BASELINES]:
        cells = [np.array([r[name] for r in rows]) for rows in results.values()]
        print(f"| {name} | " + " | ".join(f"{100 * c.mean():+.1f} % ({100 * c.std():.1f})" for c in cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
