"""``streetlib scene LAYOUT --conditions DIR --out city.glb [--html city.html]``: a layout as a 3D city (glTF 2.0).

Streets as ribbons by road class draped on the terrain, blocks split into lots with
buildings by land use and population density, water and parks, in local metres with the
origin and CRS in the scene's extras (:mod:`streetlib.scene`). ``--html`` also writes a
self-contained page that shows it in a browser, offline.
"""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("scene", help="a street layout as a 3D city scene (glTF binary, HTML viewer)")
    parser.add_argument("layout", help="street graph file (.gpkg, .shp, .geojson, .graphml), e.g. designs/design_00.gpkg")
    parser.add_argument("--conditions", required=True,
                        help="directory with landuse.tif, population.tif, elevation.tif (streetlib design writes one)")
    parser.add_argument("--out", required=True, help="scene file, .glb")
    parser.add_argument("--html", help="also write a self-contained viewer page here")
    parser.add_argument("--no-buildings", action="store_true", help="streets, ground, water and parks only")
    parser.add_argument("--seed", type=int, default=0, help="seeds the storey jitter of the buildings")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from streetlib.design import load_conditions
    from streetlib.errors import StreetlibError
    from streetlib.graph import load_graph
    from streetlib.scene import build_scene, write_scene, write_viewer

    if Path(args.out).suffix.lower() != ".glb":
        raise StreetlibError(f"--out must be a .glb file (binary glTF), got {args.out}")
    scene = build_scene(load_graph(args.layout), load_conditions(args.conditions), seed=args.seed,
                        buildings=not args.no_buildings)
    out = write_scene(scene, args.out)
    info = scene.metadata
    print(f"{args.layout} -> {out} ({out.stat().st_size / 2**20:.1f} MB): {info['blocks']} blocks, "
          f"{info['buildings']} buildings, {info['street_area_m2'] / 1e4:.1f} ha of street, {info['crs']}")
    if args.html:
        print(f"viewer -> {write_viewer(out, args.html)}")
    return 0
