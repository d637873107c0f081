"""A region's layout as a 3D city: seconds and file sizes (``streetlib.scene``).

The region's conditions come from a recipe and a bbox (``streetlib.design.region_conditions``);
the layout is either its real streets (extracted from their raster, the way ``streetlib design``
reads a synthesized one, with road classes guessed the same way) or ``--model``'s design of it.
Reports the time of each stage (conditions, layout, scene, glb, viewer page), the counts
(blocks, buildings, triangles) and the sizes of the ``.glb`` and the ``.html``.

Usage (a 10 x 10 km region of Las Palmas, from ../shared/data)::

    STREETLIB_DATA_ROOT=../shared/data .venv/bin/python benchmarks/scene_build.py --recipe benchmarks/recipes/las_palmas.yaml \\
        --bbox=-15.50,28.04,-15.398,28.13 --out runs/scene_bench
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--recipe", required=True)
    parser.add_argument("--bbox", required=True, help="west,south,east,north (degrees)")
    parser.add_argument("--area", default=None)
    parser.add_argument("--model", default=None, help="design the layout with this model (default: the real streets)")
    parser.add_argument("--out", required=True, help="directory for city.glb and city.html")
    args = parser.parse_args(argv)

    from streetlib.design import guess_road_classes, layout_graph, region_conditions, synthesize_region
    from streetlib.extract import extract_graph
    from streetlib.recipe import load_recipe
    from streetlib.scene import build_scene, write_scene, write_viewer

    out = Path(args.out)
    times = {}
    t = time.perf_counter()
    conditions = region_conditions(load_recipe(args.recipe), tuple(float(v) for v in args.bbox.split(",")), area=args.area)
    times["conditions"] = time.perf_counter() - t
    t = time.perf_counter()
    if args.model:
        from streetlib.synthesize import load_synthesizer

        raster = synthesize_region(load_synthesizer(args.model), conditions, n=1, progress=False)[0]
        G, _ = layout_graph(raster, conditions, repair=True)
        source = f"designed by {args.model}"
    else:
        G = extract_graph(conditions.streets, transform=conditions.transform, crs=conditions.crs)
        for edge, name in guess_road_classes(G).items():
            G.edges[edge]["road_class"] = name
        source = "real streets"
    times["layout"] = time.perf_counter() - t
    t = time.perf_counter()
    scene = build_scene(G, conditions)
    times["scene"] = time.perf_counter() - t
    t = time.perf_counter()
    glb = write_scene(scene, out / "city.glb")
    times["glb"] = time.perf_counter() - t
    t = time.perf_counter()
    html = write_viewer(glb, out / "city.html")
    times["html"] = time.perf_counter() - t
    rows, cols = conditions.shape
    triangles = sum(len(g.faces) for g in scene.geometry.values())
    print(f"region {cols} x {rows} px ({conditions.area_km2:.1f} km², {conditions.crs}), layout: {source}, "
          f"{G.number_of_edges()} edges")
    print("| conditions s | layout s | scene s | glb s | html s | blocks | buildings | triangles | glb MB | html MB |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    meta = scene.metadata
    print(f"| {times['conditions']:.1f} | {times['layout']:.1f} | {times['scene']:.1f} | {times['glb']:.1f} | "
          f"{times['html']:.1f} | {meta['blocks']} | {meta['buildings']} | {triangles} | "
          f"{glb.stat().st_size / 2**20:.1f} | {html.stat().st_size / 2**20:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
