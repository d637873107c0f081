"""``streetlib stats FILE... [--csv OUT]``: the layout statistics of saved street graphs.

Prints one column per file (one row per metric): the paper's five metrics
(:func:`streetlib.metrics.layout_metrics`) and, unless ``--paper-only``, the
extras (:func:`streetlib.metrics.layout_extras`). For more than
:data:`MAX_COLUMNS` files it prints count, mean, std, min and max per metric
instead; ``--csv OUT`` always writes one row per file.
A statistic that is undefined for a graph is NaN and its warning is printed
to stderr as ``FILE: message``.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import warnings
from pathlib import Path

import networkx as nx

from streetlib.atomic import atomic_path
from streetlib.errors import StreetlibError

#: up to this many files the table shows one column per file; beyond, a summary
MAX_COLUMNS = 8


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "stats",
        help="statistics of saved street graphs (the paper's five metrics and extras)",
        description="Print the layout statistics of saved street graphs (GraphML, GeoPackage, ...).",
    )
    parser.add_argument("files", nargs="+", metavar="FILE", help="saved graph (.graphml, .gpkg, ...)")
    parser.add_argument("--csv", metavar="OUT", help="also write the table as CSV")
    parser.add_argument("--seed", type=int, default=0, help="seed of the convenience pairs (default 0)")
    parser.add_argument(
        "--area-km2", type=float, default=None,
        help="patch area for intersection density (default: the graph's area_km2, else its bounding box)",
    )
    parser.add_argument("--paper-only", action="store_true", help="only the paper's metrics, no extras")
    parser.set_defaults(func=run)


def load_street_graph(path: str | Path) -> nx.Graph:
    """Read a saved street graph; :func:`streetlib.graph.load_graph` when it is available."""
    path = Path(path)
    if not path.is_file():
        raise StreetlibError(f"{path}: no such file")
    try:
        from streetlib.graph import load_graph
    except ImportError:
        load_graph = _load_graph_minimal
    try:
        return load_graph(path)
    except StreetlibError:
        raise
    except Exception as error:  # any reader failure is a bad file to the user
        raise StreetlibError(f"{path}: cannot read a street graph ({type(error).__name__}: {error})") from error


def _load_graph_minimal(path: Path) -> nx.Graph:
    """GraphML (networkx/osmnx) or an osmnx-style GeoPackage (layers ``nodes`` and ``edges``)."""
    suffix = path.suffix.lower()
    if suffix == ".graphml":
        # attribute values may stay strings: the metrics parse numbers and WKT themselves
        return nx.read_graphml(path)
    if suffix == ".gpkg":
        import geopandas as gpd

        nodes = gpd.read_file(path, layer="nodes")
        edges = gpd.read_file(path, layer="edges")
        G = nx.MultiGraph(crs=edges.crs)
        ids = nodes["osmid"] if "osmid" in nodes.columns else nodes.index
        for node, point in zip(ids, nodes.geometry, strict=True):
            G.add_node(node, x=point.x, y=point.y)
        has_length = "length" in edges.columns
        for row in edges.itertuples(index=False):
            attrs = {"geometry": row.geometry}
            if has_length:
                attrs["length"] = row.length
            G.add_edge(row.u, row.v, **attrs)
        return G
    raise StreetlibError(f"{path}: unsupported graph format {suffix!r} (use .graphml or .gpkg)")


def run(args: argparse.Namespace) -> int:
    import pandas as pd

    from streetlib.metrics import MetricWarning, layout_metrics

    rows = []
    for name in args.files:
        G = load_street_graph(name)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", MetricWarning)
            rows.append(
                {"file": name, **layout_metrics(G, seed=args.seed, area_km2=args.area_km2, extras=not args.paper_only)}
            )
        for warning in caught:
            if issubclass(warning.category, MetricWarning):
                print(f"{name}: {warning.message}", file=sys.stderr)
    table = pd.DataFrame(rows).set_index("file")
    if len(table) <= MAX_COLUMNS:
        # metrics as rows, one column per file: readable for a handful of graphs
        shown = table.T
    else:
        shown = table.describe().T[["count", "mean", "std", "min", "max"]]
        print(f"summary over {len(table)} graphs (per-file values: --csv)")
    shown.index.name = "metric"
    width = shutil.get_terminal_size().columns
    print(shown.to_string(float_format=lambda v: f"{v:.6g}", line_width=width))
    if args.csv:
        out = Path(args.csv)
        with atomic_path(out) as tmp:
            table.to_csv(tmp)
        print(f"wrote {out}")
    return 0
