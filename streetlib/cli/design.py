"""``streetlib design``: a region in, connected georeferenced street layouts out."""

from __future__ import annotations

import argparse
import math


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "design",
        help="design street layouts for a region (any size) and export them",
        description="Conditions -> K synthesized layouts -> extracted, repaired graphs -> "
        "GeoPackage + Shapefile + GeoJSON + preview per layout, and metrics.csv.",
    )
    model = parser.add_mutually_exclusive_group()
    model.add_argument("--checkpoint", help="cGAN checkpoint (runs/NAME/cgan/last.pt; default: the shipped model)")
    model.add_argument("--model", help="a shipped model by name (default: world)")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--recipe", help="recipe YAML giving the sources (with --bbox)")
    source.add_argument("--conditions", help="directory with landuse.tif, population.tif, elevation.tif")
    source.add_argument("--place", help="a place name (geocoded by Nominatim); its conditions come from Overpass, online")
    parser.add_argument("--bbox", help="west,south,east,north in degrees (with --recipe; alone: from Overpass, online)")
    parser.add_argument("--area", help="which recipe area's sources to use (default: the first)")
    parser.add_argument("-n", type=int, default=4, help="number of layouts (default 4)")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--dropout", type=float, default=None,
                        help="test-time dropout rate (default: the rate G was trained with; the paper samples at 0.95)")
    parser.add_argument("--where", default="all", help="dropout blocks: all, structure, texture or names like res0,up1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--street-share", type=float, default=None,
                        help="share of the region's pixels that should be street, 0..1, for a model trained with "
                             "generator.street_share_input such as the shipped one (the median real tile: 0.094 in a "
                             "US suburb, 0.19 in Geneva; default: as much as the conditions say)")
    parser.add_argument("--no-repair", action="store_true", help="keep the extracted graph as is (paper fidelity)")
    parser.add_argument("--scene", action="store_true",
                        help="also write each layout as a 3D city: design_XX.glb and a viewer page design_XX.html")
    parser.add_argument("--device", default="cpu", help="auto, cpu or cuda")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.set_defaults(func=run)


def _amount_note(synth, conditions, street_share: float | None) -> str:
    """What the layouts are told about the amount of street, and the real amount where it is known."""
    from streetlib.quality import STREET_THRESHOLD

    if not getattr(synth.encoder, "street_share_input", False):
        return ""
    real = ("" if conditions.streets is None
            else f"; its real streets cover {float((conditions.streets > STREET_THRESHOLD).mean()):.3f}")
    if street_share is None:
        return f"; street amount from the conditions (--street-share S asks a share of the pixels{real})"
    return f"; street share {street_share:g} asked{real}"


def _bbox(text: str | None) -> tuple[float, float, float, float]:
    from streetlib.design import parse_bbox
    from streetlib.errors import StreetlibError

    if text is None:
        raise StreetlibError("--recipe needs --bbox west,south,east,north (degrees)")
    return parse_bbox(text)


def run(args: argparse.Namespace) -> int:
    from streetlib.design import design_region, load_conditions, online_region, region_conditions
    from streetlib.errors import StreetlibError
    from streetlib.recipe import load_recipe
    from streetlib.synthesize import load_synthesizer

    if args.recipe:
        conditions = region_conditions(load_recipe(args.recipe), _bbox(args.bbox), area=args.area)
    elif args.conditions:
        conditions = load_conditions(args.conditions)
    elif args.place or args.bbox:
        recipe, bbox = online_region(bbox=_bbox(args.bbox) if args.bbox else None, place=args.place)
        conditions = region_conditions(recipe, bbox)
    else:
        raise StreetlibError("give the region: --recipe R --bbox W,S,E,N (local files), --conditions DIR, "
                             "or --bbox W,S,E,N or --place NAME alone (OpenStreetMap online)")
    synth = load_synthesizer(args.checkpoint or args.model, device=args.device)
    where = args.where if args.where in ("all", "structure", "texture") else args.where.split(",")
    rows, cols = conditions.shape
    print(f"region {cols} x {rows} px ({conditions.area_km2:.2f} km², {conditions.crs}); designing {args.n} layouts"
          + _amount_note(synth, conditions, args.street_share))
    table = design_region(
        synth, conditions, args.out, n=args.n, dropout=args.dropout, where=where, seed=args.seed,
        repair=not args.no_repair, progress=not args.quiet, scene=args.scene, street_share=args.street_share,
    )
    columns = {
        "vertex_count": ("vertices", "{:.0f}"),
        "total_street_length_m": ("length km", "{:.1f}"),
        "intersection_count": ("intersections", "{:.0f}"),
        "dead_end_share": ("dead ends", "{:.0%}"),
        "largest_component_length_share": ("largest comp.", "{:.0%}"),
        "water_street_share": ("on water", "{:.1%}"),
        "street_density_residential_km_per_km2": ("dens. resid.", "{:.1f}"),
        "street_density_parkland_km_per_km2": ("dens. park", "{:.1f}"),
        "population_street_spearman": ("rho(pop)", "{:+.2f}"),
    }
    present = [c for c in columns if c in table.columns]
    print("layout      " + "  ".join(f"{columns[c][0]:>13}" for c in present))
    for name, row in table.iterrows():
        cells = []
        for c in present:
            value = row[c]
            if c == "total_street_length_m":
                value = value / 1000
            cells.append(f"{'-' if value is None or (isinstance(value, float) and math.isnan(value)) else columns[c][1].format(value):>13}")
        print(f"{name:<11} " + "  ".join(cells))
    formats = "gpkg|shp|geojson|tif|png" + ("|glb|html" if args.scene else "")
    print(f"wrote {args.out}/design_XX.({formats}) and metrics.csv")
    return 0
