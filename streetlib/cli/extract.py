"""``streetlib extract IMAGE --out FILE``: a street raster's street graph.

IMAGE is a PNG (or any image OpenCV reads; grey levels, 5 m per pixel unless
``--resolution``, no CRS) or a GeoTIFF, which brings its own transform and
CRS (it must be projected, in metres). Streets are light on dark; a drawing with dark
streets on a light background needs ``--invert``, and an image more than half "street"
is refused with a line that says so (it would give the background's graph). FILE's extension picks the format
(:mod:`streetlib.graph`: .gpkg, .shp, .geojson, .graphml). Prints the node,
intersection and dead-end counts and the total street length.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from streetlib.errors import StreetlibError

GEOTIFF_SUFFIXES = (".tif", ".tiff")
#: an image with more street pixels than this is taken for dark streets drawn on a light background
MOSTLY_STREET_SHARE = 0.5


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "extract",
        help="extract the street graph of a street raster (PNG or GeoTIFF)",
        description="Extract the street graph of a street raster and save it (GeoPackage, Shapefile, GeoJSON, GraphML).",
    )
    parser.add_argument("image", metavar="IMAGE", help="street raster: PNG (5 m/px) or GeoTIFF (its own georeference)")
    parser.add_argument("--out", required=True, metavar="FILE", help="output graph: .gpkg, .shp, .geojson or .graphml")
    parser.add_argument("--resolution", type=float, default=None, metavar="M",
                        help="metres per pixel of a PNG (default 5); a GeoTIFF uses its own")
    parser.add_argument("--method", choices=("streetlib", "paper"), default="streetlib",
                        help="streetlib (default, with repairs) or paper (the paper's steps exactly)")
    parser.add_argument("--threshold", type=float, default=127, help="street where the value is above this (default 127)")
    parser.add_argument("--invert", action="store_true",
                        help="the streets are dark on a light background (a drawing): invert the image first")
    parser.set_defaults(func=run)


def read_street_raster(path: str | Path) -> tuple[np.ndarray, object, object]:
    """(image, transform or None, crs or None) of a PNG or a GeoTIFF."""
    path = Path(path)
    if not path.is_file():
        raise StreetlibError(f"image not found: {path}")
    if path.suffix.lower() in GEOTIFF_SUFFIXES:
        import rasterio
        from rasterio.errors import NotGeoreferencedWarning

        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", NotGeoreferencedWarning)
                with rasterio.open(path) as src:
                    image, transform, crs = src.read(1), src.transform, src.crs
        except rasterio.errors.RasterioIOError as error:
            raise StreetlibError(f"cannot read GeoTIFF {path}: {error}") from None
        if crs is None:
            return image, None, None
        if not crs.is_projected:
            raise StreetlibError(
                f"{path} is in a geographic CRS ({crs.to_string()}); lengths need metres: "
                "reproject it first (e.g. gdalwarp -t_srs EPSG:326xx)"
            )
        return image, transform, crs.to_string()
    import cv2

    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise StreetlibError(f"cannot read image {path}: not a PNG or another format OpenCV reads")
    return image, None, None


def run(args: argparse.Namespace) -> int:
    from streetlib.extract import extract_graph
    from streetlib.graph import save_graph

    image, transform, crs = read_street_raster(args.image)
    if args.invert:
        image = image.max() - image + image.min()
    share = float(np.mean(image > args.threshold))
    if share > MOSTLY_STREET_SHARE:
        hint = ("--invert made the background street: drop it" if args.invert else
                "streets must be light on a dark background; for dark streets on a light one add --invert")
        raise StreetlibError(f"{args.image}: {share:.0%} of the pixels are street (above {args.threshold:g}); {hint}")
    params = {"threshold": args.threshold}
    if transform is None:
        params["resolution_m"] = 5.0 if args.resolution is None else args.resolution
    elif args.resolution is not None:
        raise StreetlibError(f"{args.image} is georeferenced: drop --resolution (its transform gives the pixel size)")
    G = extract_graph(image, transform=transform, crs=crs, method=args.method, **params)
    written = save_graph(G, args.out)
    degrees = [d for _, d in G.degree()]
    length_km = sum(float(d["length"]) for *_, d in G.edges(data=True)) / 1000
    print(
        f"{args.image}: {G.number_of_nodes()} nodes, {sum(d >= 3 for d in degrees)} intersections, "
        f"{sum(d == 1 for d in degrees)} dead ends, {length_km:.2f} km of streets -> "
        + ", ".join(str(p) for p in written)
    )
    return 0
