"""Design street networks for a region of any size: conditions in, georeferenced graphs out.

``design_region`` is what ``streetlib design`` runs:

1. **Conditions** for the region: from a recipe and a bbox (the data layer
   rasterizes land use, population and elevation on one grid in the local
   metric CRS; the real streets come along for comparison), or from a
   conditions directory (``landuse.tif``, ``population.tif``,
   ``elevation.tif`` on one grid, e.g. written by :func:`save_conditions`).
2. **Synthesis, tile by tile** (:mod:`streetlib.regions`): the encoder and
   G's upsampling head run on overlapping tiles, G's low-resolution trunk in
   one pass; instance norm takes the statistics of the tile-sized window
   around each pixel and dropout masks are drawn by region position, so the
   raster is the same whatever the tiling: no seams for a street to stop
   dead at. Memory is one tile plus region-sized maps at low resolution, so
   a 10 x 10 km region runs on a laptop CPU.
3. **Extraction** of the stitched raster as one graph, then **connectivity
   repair** (:mod:`streetlib.repair`), which the paper's method lacks.
4. **Outputs** per layout: GeoPackage, Shapefile and GeoJSON (edges with
   ``length`` and a ``road_class`` guess, nodes with ``degree``), a PNG/PDF
   preview over land-use colours, and a metrics table against the real
   streets of the region when they exist.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

import networkx as nx
import numpy as np
import pandas as pd
import rasterio
from rasterio.transform import Affine, from_origin

from streetlib.atomic import atomic_path
from streetlib.errors import StreetlibError

CONDITION_BANDS = {"landuse": "uint8", "population": "float32", "elevation": "float32"}


# --------------------------------------------------------------------------- conditions


@dataclasses.dataclass(frozen=True)
class RegionConditions:
    """Condition rasters of a region on one grid, plus its real streets when known."""

    landuse: np.ndarray  # uint8 (H, W) codes of streetlib.legend
    population: np.ndarray  # float32 (H, W) persons/km²
    elevation: np.ndarray  # float32 (H, W) metres
    transform: Affine
    crs: str
    streets: np.ndarray | None = None  # uint8 (H, W) 255 street: the real layout, if any
    flags: tuple[str, ...] = ()

    @property
    def shape(self) -> tuple[int, int]:
        return self.landuse.shape

    @property
    def resolution_m(self) -> float:
        return abs(self.transform.a)

    @property
    def area_km2(self) -> float:
        return self.shape[0] * self.shape[1] * self.resolution_m**2 / 1e6


def region_conditions(recipe, bbox: Sequence[float], *, area: str | None = None) -> RegionConditions:
    """Rasterize a recipe's sources over a bbox.

    Parameters
    ----------
    recipe : :class:`streetlib.recipe.Recipe` giving sources, CRS, resolution, street width
    bbox : (west, south, east, north) in degrees (EPSG:4326)
    area : which recipe area's sources to use (default: the first)

    Returns
    -------
    RegionConditions on the largest whole-pixel grid inside the bbox, in the
    recipe's CRS (the local UTM zone by default).
    """
    from streetlib.dataset import rasterize_tile, read_area
    from streetlib.tiles import Tile

    west, south, east, north = (float(v) for v in bbox)
    if not (-180 <= west < east <= 180 and -90 <= south < north <= 90):
        raise StreetlibError(f"bbox must be west,south,east,north in degrees, got {tuple(bbox)}")
    choices = {a.name: a for a in recipe.areas}
    if area is not None and area not in choices:
        raise StreetlibError(f"recipe has no area {area!r}; areas: {', '.join(choices)}")
    source = choices[area] if area else recipe.areas[0]
    context = read_area(recipe, dataclasses.replace(source, bbox=(west, south, east, north)))
    minx, miny, maxx, maxy = context.bounds
    res = recipe.resolution_m
    rows, cols = int((maxy - miny) // res), int((maxx - minx) // res)
    if min(rows, cols) < 8:
        raise StreetlibError(f"bbox {tuple(bbox)} is only {cols} x {rows} px at {res} m; give a larger region")
    # a square tile covering the region, cropped back: rasterize_tile works on square tiles
    side = max(rows, cols)
    tile = Tile(id="region", area=source.name, crs=context.crs, transform=from_origin(minx, maxy, res, res),
                size_px=side, col=0, row=0)
    bands = {name: band[:rows, :cols] for name, band in rasterize_tile(recipe, context, tile).items()}
    flags = tuple(f"{k}:{v}" for k, v in context.flags.items() if v not in ("census", "dem"))
    return RegionConditions(
        landuse=bands["landuse"], population=bands["population"], elevation=bands["elevation"],
        transform=tile.transform, crs=context.crs, streets=bands["streets"], flags=flags,
    )


def save_conditions(directory: str | Path, conditions: RegionConditions) -> list[Path]:
    """Write ``landuse.tif``, ``population.tif``, ``elevation.tif`` (and ``streets.tif`` if known)."""
    from streetlib.dataset import write_geotiff

    directory = Path(directory)
    written = []
    bands = dict(CONDITION_BANDS, **({"streets": "uint8"} if conditions.streets is not None else {}))
    for band, dtype in bands.items():
        path = directory / f"{band}.tif"
        write_geotiff(path, np.asarray(getattr(conditions, band)).astype(dtype), conditions.transform, conditions.crs)
        written.append(path)
    return written


def load_conditions(directory: str | Path) -> RegionConditions:
    """Read a conditions directory (see :func:`save_conditions`); the bands must share one grid."""
    directory = Path(directory)
    bands: dict[str, np.ndarray] = {}
    grid = None
    for band in (*CONDITION_BANDS, "streets"):
        path = directory / f"{band}.tif"
        if not path.is_file():
            if band == "streets":
                continue
            raise StreetlibError(f"conditions directory {directory} has no {band}.tif (needs {', '.join(CONDITION_BANDS)}.tif)")
        with rasterio.open(path) as src:
            if src.crs is None:
                raise StreetlibError(f"{path} has no CRS; conditions must be georeferenced in a metric CRS")
            this = (src.transform, src.crs.to_string(), src.shape)
            if grid is not None and this != grid:
                raise StreetlibError(f"{path} is not on the same grid as {directory / 'landuse.tif'}")
            grid = this
            bands[band] = src.read(1)
    transform, crs, _ = grid
    return RegionConditions(
        landuse=bands["landuse"].astype(np.uint8), population=bands["population"].astype(np.float32),
        elevation=bands["elevation"].astype(np.float32), transform=transform, crs=crs, streets=bands.get("streets"),
    )


# --------------------------------------------------------------------------- synthesis


def encode_region(synth, conditions: RegionConditions):
    """The region's conditions encoded for ``synth``: float32 tensor (C, H', W') on its device.

    Padded at the bottom and right to whole model steps and at least one tile
    (G's reflect padding needs a few elements at its coarsest layer); reflect
    padding keeps the conditions plausible at the rim. Crop outputs back to
    ``conditions.shape``.
    """
    step, tile = synth.step_px, synth.profile.tile_size_px
    rows, cols = conditions.shape
    height, width = max(tile, math.ceil(rows / step) * step), max(tile, math.ceil(cols / step) * step)
    pad = ((0, height - rows), (0, width - cols))
    mode = "reflect" if rows > height - rows and cols > width - cols else "edge"
    bands = {b: np.pad(getattr(conditions, b), pad, mode=mode) for b in CONDITION_BANDS}
    return synth.encode({**bands, "resolution_m": conditions.resolution_m}).to(synth.device)


def synthesize_region(
    synth,
    conditions: RegionConditions,
    *,
    n: int = 1,
    dropout: float | None = None,
    where: str | Sequence[str] = "all",
    seed: int = 0,
    core_px: int = 512,
    progress: bool = True,
) -> np.ndarray:
    """Street rasters for a region of any size, generated tile by tile (:mod:`streetlib.regions`).

    Parameters
    ----------
    synth : a loaded :class:`streetlib.synthesize.Synthesizer`
    conditions : the region's condition rasters
    n : number of layouts
    dropout, where : test-time dropout (see :func:`streetlib.synthesize.synthesize`; the default
        ``None`` is the rate G was trained with)
    seed : layout ``k`` uses seed ``seed + k``
    core_px : side of the tiles the region is computed in, rounded down to the model's step;
        it bounds memory and does not change the result

    Returns
    -------
    uint8 array (n, H, W), 0..255, > 127 street, on the conditions' grid.
    """
    from streetlib.nn.autoencoder import SCALE
    from streetlib.regions import generate_region

    step = synth.step_px
    rate = synth.dropout_rate(dropout)
    core_px = core_px // step * step
    if core_px < step:
        raise StreetlibError(f"core_px must be at least the model's step of {step} px, got {core_px}")
    rows, cols = conditions.shape
    encoded = encode_region(synth, conditions)
    out = np.zeros((n, rows, cols), dtype=np.uint8)
    for k in range(n):
        raster = generate_region(
            synth.encoder, synth.generator, encoded, tile_px=synth.profile.tile_size_px, step_px=step,
            feature_scale=SCALE, rate=rate, where=where, seed=seed + k, core_px=core_px, progress=progress,
        )
        out[k] = raster[:rows, :cols]
    return out


# --------------------------------------------------------------------------- graphs


ROAD_CLASSES = (("primary", 0.05), ("secondary", 0.15), ("tertiary", 0.30))


def guess_road_classes(G: nx.Graph, *, seed: int = 0, sources: int = 200) -> dict[tuple, str]:
    """A road class per edge from how much through traffic the layout routes over it.

    A designed raster says nothing about road classes, so the guess ranks
    edges by length-weighted edge betweenness (shortest paths from up to
    ``sources`` seeded random vertices): the top 5 % of street length is
    ``primary``, the next 10 % ``secondary``, the next 15 % ``tertiary``, the
    rest ``residential``. It is a guess, labelled as such in the outputs.
    """
    if G.number_of_edges() == 0:
        return {}
    k = min(sources, G.number_of_nodes())
    centrality = nx.edge_betweenness_centrality(G, k=k, weight="length", seed=seed)
    ranked = sorted(G.edges, key=lambda e: centrality.get(e, centrality.get((e[1], e[0]), 0.0)), reverse=True)
    total = sum(G.edges[e]["length"] for e in ranked) or 1.0
    classes, running = {}, 0.0
    for edge in ranked:
        share = running / total
        classes[edge] = next((name for name, upto in ROAD_CLASSES if share < upto), "residential")
        running += G.edges[edge]["length"]
    return classes


def layout_graph(
    raster: np.ndarray, conditions: RegionConditions, *, repair: bool = True, method: str = "streetlib"
) -> tuple[nx.Graph, dict[str, float]]:
    """Extract (and optionally repair) the graph of one designed raster.

    Returns
    -------
    (graph, info): the graph in the conditions' CRS, edges with ``length``,
    ``geometry``, ``road_class`` (a guess); info holds the largest-component
    share of street length before and after repair.
    """
    from streetlib.extract import extract_graph
    from streetlib.metrics import largest_component_length_share
    from streetlib.repair import repair_connectivity, water_geometry

    G = extract_graph(raster, transform=conditions.transform, crs=conditions.crs, method=method)
    G = nx.Graph(G) if G.is_multigraph() else G
    info = {"lcc_share_extracted": float(largest_component_length_share(G)) if G.number_of_edges() else float("nan")}
    if repair and G.number_of_edges():
        G = repair_connectivity(G, water=water_geometry(conditions.landuse, conditions.transform))
    info["lcc_share"] = float(largest_component_length_share(G)) if G.number_of_edges() else float("nan")
    for edge, name in guess_road_classes(G).items():
        G.edges[edge]["road_class"] = name
    for node in G.nodes:
        G.nodes[node]["degree"] = G.degree(node)
    G.graph["crs"] = conditions.crs
    return G, info


def layout_summary(G: nx.Graph, raster: np.ndarray, conditions: RegionConditions) -> dict[str, float]:
    """The paper's metrics, extras and condition adherence of one layout, as one row."""
    import warnings

    from streetlib.adherence import condition_adherence
    from streetlib.metrics import MetricWarning, layout_extras, layout_metrics

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MetricWarning)
        row: dict[str, float] = dict(layout_metrics(G, area_km2=conditions.area_km2))
        row.update(layout_extras(G))
        row.update(
            condition_adherence(
                raster, landuse=conditions.landuse, population=conditions.population,
                elevation=None if "elevation:missing" in conditions.flags else conditions.elevation,
                resolution_m=conditions.resolution_m,
            )
        )
    return row


def design_region(
    synth,
    conditions: RegionConditions,
    out_dir: str | Path,
    *,
    n: int = 4,
    dropout: float | None = None,
    where: str | Sequence[str] = "all",
    seed: int = 0,
    repair: bool = True,
    progress: bool = True,
    scene: bool = False,
) -> pd.DataFrame:
    """Design ``n`` layouts for a region and write them (see the module docstring).

    Writes into ``out_dir``: ``design_XX.gpkg`` (layers ``edges``, ``nodes``),
    ``design_XX.shp`` (+ ``design_XX_nodes.shp``), ``design_XX.geojson`` (+
    ``_nodes``), ``design_XX.tif`` (the raster, georeferenced),
    ``design_XX.png``/``.pdf`` (preview), ``conditions/`` and ``metrics.csv``
    (one row per design, plus ``real`` when the region's real streets are known); with
    ``scene``, ``design_XX.glb`` (a 3D city, :mod:`streetlib.scene`) and ``design_XX.html``
    (its viewer) too.

    Returns
    -------
    DataFrame, the metrics table.

    Examples
    --------
    Two layouts for 1.28 km x 1.28 km of flat residential land at 3,000 persons/km², with the
    shipped model:

    >>> import tempfile
    >>> import numpy as np
    >>> from rasterio.transform import from_origin
    >>> from streetlib.design import RegionConditions, design_region
    >>> from streetlib.synthesize import load_synthesizer
    >>> region = RegionConditions(
    ...     landuse=np.ones((256, 256), np.uint8), population=np.full((256, 256), 3000, np.float32),
    ...     elevation=np.zeros((256, 256), np.float32), transform=from_origin(500000, 6700000, 5, 5),
    ...     crs="EPSG:32635")
    >>> out = tempfile.mkdtemp()
    >>> table = design_region(load_synthesizer(), region, out, n=2, progress=False)
    >>> list(table.index)
    ['design_00', 'design_01']
    >>> {"design_00.gpkg", "design_00.shp", "design_00.geojson", "design_00.tif"} <= {p.name for p in Path(out).iterdir()}
    True
    """
    from streetlib.dataset import write_geotiff
    from streetlib.extract import extract_graph
    from streetlib.graph import save_graph
    from streetlib.plot import plot_design, save_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    save_conditions(out / "conditions", conditions)
    rasters = synthesize_region(synth, conditions, n=n, dropout=dropout, where=where, seed=seed, progress=progress)
    rows = []
    if conditions.streets is not None and conditions.streets.any():
        real = extract_graph(conditions.streets, transform=conditions.transform, crs=conditions.crs)
        rows.append({"layout": "real", **layout_summary(real, conditions.streets, conditions)})
    for k, raster in enumerate(rasters):
        stem = f"design_{k:02d}"
        G, info = layout_graph(raster, conditions, repair=repair)
        write_geotiff(out / f"{stem}.tif", raster, conditions.transform, conditions.crs)
        for suffix in (".gpkg", ".shp", ".geojson"):
            save_graph(G, out / f"{stem}{suffix}")
        save_figure(plot_design(raster, G, conditions.landuse, conditions.transform, title=stem), out / f"{stem}.png")
        if scene and G.number_of_edges():
            from streetlib.scene import build_scene, write_scene, write_viewer

            write_viewer(write_scene(build_scene(G, conditions, seed=seed + k), out / f"{stem}.glb"), out / f"{stem}.html")
        rows.append({"layout": stem, **info, **layout_summary(G, raster, conditions)})
    table = pd.DataFrame(rows).set_index("layout")
    with atomic_path(out / "metrics.csv") as tmp:
        table.to_csv(tmp)
    return table
