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

import geopandas as gpd
import networkx as nx
import numpy as np
import pandas as pd
import pyproj
import rasterio
import shapely
from rasterio.transform import Affine, from_origin

from streetlib.atomic import atomic_path
from streetlib.errors import StreetlibError

CONDITION_BANDS = {"landuse": "uint8", "population": "float32", "elevation": "float32"}
#: side of the tiles a region is computed in (px); it bounds memory and does not change the raster
DEFAULT_CORE_PX = 512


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
    # the real street centre lines with their OSM ``highway`` class, in ``crs``, when read from a recipe
    street_lines: gpd.GeoDataFrame | None = dataclasses.field(default=None, compare=False, repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        return self.landuse.shape

    @property
    def resolution_m(self) -> float:
        return abs(self.transform.a)

    @property
    def area_km2(self) -> float:
        return self.shape[0] * self.shape[1] * self.resolution_m**2 / 1e6


def parse_bbox(text: str | Sequence[float]) -> tuple[float, float, float, float]:
    """``"west,south,east,north"`` in degrees (or the four numbers) -> a tuple; a one-line
    :class:`StreetlibError` otherwise.

    >>> parse_bbox("26.93, 60.52, 26.97, 60.54")
    (26.93, 60.52, 26.97, 60.54)
    """
    try:
        values = tuple(float(v) for v in (text.split(",") if isinstance(text, str) else text))
    except (TypeError, ValueError):
        values = ()
    if len(values) != 4:
        raise StreetlibError(f"bbox must be four numbers west,south,east,north in degrees, got {text!r}")
    west, south, east, north = values
    if -180 <= east < 0 < west <= 180 and east + 360 - west <= 180 and -90 <= south < north <= 90:
        # one UTM grid cannot hold both sides of the 180th meridian
        raise StreetlibError(f"bbox {text!r} crosses the antimeridian (west {west} > east {east}); "
                             f"design each side on its own: {west},{south},180,{north} and -180,{south},{east},{north}")
    if not (-180 <= west < east <= 180 and -90 <= south < north <= 90):
        raise StreetlibError(f"bbox must be west,south,east,north with west < east and south < north, got {text!r}")
    return values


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
    from streetlib.tiles import Tile, local_crs, project_bounds

    west, south, east, north = parse_bbox(bbox)
    choices = {a.name: a for a in recipe.areas}
    if area is not None and area not in choices:
        raise StreetlibError(f"recipe has no area {area!r}; areas: {', '.join(choices)}")
    source = choices[area] if area else recipe.areas[0]
    res = recipe.resolution_m
    # the grid's size before any source is read: a region too small or too large is refused at once
    minx, miny, maxx, maxy = project_bounds((west, south, east, north), local_crs((west, south, east, north), recipe.crs))
    rows, cols = int((maxy - miny) // res), int((maxx - minx) // res)
    if min(rows, cols) < 8:
        raise StreetlibError(f"bbox {tuple(bbox)} is only {cols} x {rows} px at {res} m; give a larger region")
    check_region_size(rows, cols, res)
    coverage = _coverage_of(source, (west, south, east, north))
    context = read_area(recipe, dataclasses.replace(source, bbox=(west, south, east, north)))
    if coverage is not None:
        to_grid = pyproj.Transformer.from_crs("EPSG:4326", context.crs, always_xy=True)
        outline = shapely.segmentize(shapely.box(*coverage), 0.01)  # its edges curve in the grid's CRS
        context = dataclasses.replace(context, coverage=shapely.transform(
            outline, lambda xy: np.column_stack(to_grid.transform(xy[:, 0], xy[:, 1]))))
    # a square tile covering the region, cropped back: rasterize_tile works on square tiles
    side = max(rows, cols)
    tile = Tile(id="region", area=source.name, crs=context.crs, transform=from_origin(minx, maxy, res, res),
                size_px=side, col=0, row=0)
    bands = {name: band[:rows, :cols] for name, band in rasterize_tile(recipe, context, tile).items()}
    flags = tuple(f"{k}:{v}" for k, v in context.flags.items() if v not in ("census", "dem"))
    lines = context.streets.clip((minx, maxy - rows * res, minx + cols * res, maxy)).explode(index_parts=False)
    return RegionConditions(
        landuse=bands["landuse"], population=bands["population"], elevation=bands["elevation"],
        transform=tile.transform, crs=context.crs, streets=bands["streets"], flags=flags,
        street_lines=lines[lines.geom_type == "LineString"].reset_index(drop=True),
    )


def online_region(*, bbox: Sequence[float] | None = None, place: str | None = None):
    """A recipe that reads a region from OpenStreetMap online, and its bbox, for a bbox or a place name.

    Land use, buildings (the population proxy), coastline and the real streets come from
    Overpass for the bbox (a place is geocoded by Nominatim to its bounding box first); no DEM,
    so the elevation is flagged missing. The grid and the rasters follow the shipped model's
    training recipe (5 m/px, 3 px streets, land use implied by buildings within 25 m: the
    :class:`streetlib.recipe.Recipe` defaults). Offline (``$STREETLIB_OFFLINE=1``) it refuses in
    one line.

    Returns
    -------
    (recipe, bbox): pass both to :func:`region_conditions`.
    """
    import os

    from streetlib.recipe import Area, Recipe
    from streetlib.sources.download import OFFLINE_ENV
    from streetlib.sources.osm import geocode_bbox

    if (bbox is None) == (place is None):
        raise StreetlibError("give a bbox (west,south,east,north) or a place name, not both")
    if os.environ.get(OFFLINE_ENV, "") not in ("", "0"):
        raise StreetlibError("a region without a recipe is read from OpenStreetMap online, and this run is offline "
                             f"(${OFFLINE_ENV}); use --recipe with local files, e.g. data_recipes/sample.yaml")
    bbox = tuple(float(v) for v in bbox) if bbox is not None else geocode_bbox(place)
    recipe = Recipe(name="online", description=f"OpenStreetMap online for {place or bbox}",
                    areas=(Area(name="online", bbox=bbox),))
    return recipe, bbox


#: memory a region needs while it is designed, per pixel: conditions, the encoded bands, G's region-sized
#: low-resolution maps, the raster and its extraction (840 MB measured for 1996 x 1986 px, benchmarks/RESULTS.md
#: "Designing a region", rounded up)
DESIGN_BYTES_PER_PX = 256


def available_memory_bytes() -> int | None:
    """Memory this machine has free now (Linux ``MemAvailable``), or ``None`` where it cannot tell."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    return None


def check_region_size(rows: int, cols: int, resolution_m: float) -> None:
    """Refuse, before any work, a region that would not fit in the free memory, with the size it would need."""
    need, free = rows * cols * DESIGN_BYTES_PER_PX, available_memory_bytes()
    if free is not None and need > free:
        raise StreetlibError(
            f"a region of {cols} x {rows} px ({cols * resolution_m / 1000:.1f} x {rows * resolution_m / 1000:.1f} km) "
            f"needs about {need / 2**30:.1f} GiB to design and {free / 2**30:.1f} GiB is free; design it in smaller "
            "bboxes, or on a machine with more memory")


def _coverage_of(area, bbox: tuple[float, float, float, float]) -> tuple[float, float, float, float] | None:
    """The part of the world a region's local OSM extract covers; refuses a bbox outside it, warns of one
    that reaches beyond it (the land there is marked "other", which the model reads as unknown)."""
    import warnings

    from streetlib.sources.osm import extract_bounds

    if not isinstance(area.osm, str):
        return None  # Overpass, or a download not fetched yet: the data covers what was asked for
    coverage = extract_bounds(area.osm)
    if coverage is None:
        return None
    region, covered = shapely.box(*bbox), shapely.box(*coverage)
    share = region.intersection(covered).area / region.area
    where = ",".join(f"{v:.4f}" for v in coverage)
    if share == 0:
        raise StreetlibError(f"bbox {tuple(bbox)} lies outside the data of area {area.name}: its OSM extract "
                             f"{area.osm} covers {where} (west,south,east,north); choose a bbox inside it")
    if share < 0.99:
        warnings.warn(f"bbox reaches beyond the data of area {area.name}: its OSM extract covers {where}, "
                      f"{share:.0%} of the bbox; outside it the land is marked unknown and no sea is drawn",
                      stacklevel=3)
    return coverage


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
        try:
            with rasterio.open(path) as src:
                if src.crs is None:
                    raise StreetlibError(f"{path} has no CRS; conditions must be georeferenced in a metric CRS")
                if not src.crs.is_projected:
                    raise StreetlibError(f"{path} is in a geographic CRS ({src.crs.to_string()}); conditions need metres: "
                                         "reproject them first (e.g. gdalwarp -t_srs EPSG:326xx)")
                this = (src.transform, src.crs.to_string(), src.shape)
                if grid is not None and this != grid:
                    raise StreetlibError(f"{path} is not on the same grid as {directory / 'landuse.tif'}")
                grid = this
                bands[band] = src.read(1)
        except rasterio.errors.RasterioIOError as error:
            raise StreetlibError(f"cannot read {path}: {error}") from None
        if band in ("population", "elevation") and not np.isfinite(bands[band]).all():
            bad = int((~np.isfinite(bands[band])).sum())
            raise StreetlibError(f"{path}: {bad} pixels are NaN or infinite (nodata?); fill them before designing "
                                 f"({'0 persons/km²' if band == 'population' else 'with nearby heights'})")
    if (bands["population"] < 0).any():
        raise StreetlibError(f"{directory / 'population.tif'}: negative persons/km²; population density must be >= 0")
    from streetlib.legend import LAND_USE

    unknown = sorted(set(np.unique(bands["landuse"]).tolist()) - set(LAND_USE))
    if unknown:
        raise StreetlibError(f"{directory / 'landuse.tif'}: codes {unknown[:5]} are not land-use codes of streetlib.legend "
                             f"({', '.join(f'{c} {n}' for c, n in LAND_USE.items())})")
    transform, crs, _ = grid
    check_region_size(*grid[2], abs(transform.a))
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


def check_street_share(synth, street_share: float | None) -> None:
    """Refuse a street share the model cannot take, before anything is computed or written.

    ``street_share`` is the share of the region's pixels that should be street, 0..1, for a model
    trained with ``generator.street_share_input`` (docs/model.md); a region spreads it as its
    conditions spread street (:func:`streetlib.regions.allocate_street_share`). ``None`` leaves the
    amount to the conditions. The median real tile holds 0.094 in the suburb of Holly Springs and
    0.192 in Geneva.
    """
    if street_share is None:
        return
    if not getattr(synth.encoder, "street_share_input", False):
        raise StreetlibError("this model was not trained with a street share input (generator.street_share_input): "
                             "leave --street-share out, or give --checkpoint a model trained with one")
    if not 0.0 <= float(street_share) <= 1.0:
        raise StreetlibError(f"street share must be the share of the region's pixels that are street, 0..1; "
                             f"got {street_share}")


def synthesize_region(
    synth,
    conditions: RegionConditions,
    *,
    n: int = 1,
    dropout: float | None = None,
    where: str | Sequence[str] = "all",
    seed: int = 0,
    core_px: int = DEFAULT_CORE_PX,
    progress: bool = True,
    street_share: float | None = None,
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
    street_share : see :func:`check_street_share`

    Returns
    -------
    uint8 array (n, H, W), 0..255, > 127 street, on the conditions' grid.
    """
    out = np.zeros((n, *conditions.shape), dtype=np.uint8)
    for k, raster in enumerate(_region_rasters(synth, conditions, n=n, dropout=dropout, where=where, seed=seed,
                                               core_px=core_px, progress=progress, street_share=street_share)):
        out[k] = raster
    return out


def _region_rasters(synth, conditions: RegionConditions, *, n, dropout, where, seed, core_px, progress, street_share):
    """:func:`synthesize_region`'s rasters one by one, the conditions encoded once for all of them."""
    check_street_share(synth, street_share)
    from streetlib.nn.autoencoder import SCALE
    from streetlib.regions import allocate_street_share, generate_region

    step = synth.step_px
    rate = synth.dropout_rate(dropout)
    core_px = core_px // step * step
    if core_px < step:
        raise StreetlibError(f"core_px must be at least the model's step of {step} px, got {core_px}")
    rows, cols = conditions.shape
    encoded = encode_region(synth, conditions)
    options = dict(tile_px=synth.profile.tile_size_px, step_px=step, feature_scale=SCALE, rate=rate, where=where,
                   core_px=core_px, progress=progress)
    if street_share is not None:  # where the conditions put street, scaled to the share asked (regions.md)
        untold = generate_region(synth.encoder, synth.generator, encoded, seed=seed, **options)
        street_share = allocate_street_share(untold, street_share, cell_px=SCALE,
                                             window_cells=synth.profile.tile_size_px // SCALE, valid=(rows, cols))
    for k in range(n):
        raster = generate_region(synth.encoder, synth.generator, encoded, seed=seed + k, street_share=street_share,
                                 **options)
        yield raster[:rows, :cols]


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


@dataclasses.dataclass(frozen=True)
class Layout:
    """One designed layout of a region: its raster, its street graph and its statistics."""

    name: str  # design_XX
    raster: np.ndarray  # uint8 (H, W), 0..255, > 127 street, on the conditions' grid
    graph: nx.Graph  # in ``conditions.crs``; edges with ``length`` (m), ``geometry``, ``road_class`` (a guess)
    summary: dict[str, float]  # :func:`layout_summary` plus the largest-component shares before/after repair
    conditions: RegionConditions
    seed: int

    def explore(self, **kwargs):
        """A map of this layout over the region's land use and real streets (:func:`streetlib.explorer.layout_map`)."""
        from streetlib.explorer import layout_map

        return layout_map(self.conditions, [self], **kwargs)


def iter_layouts(
    synth,
    conditions: RegionConditions,
    *,
    n: int = 4,
    dropout: float | None = None,
    where: str | Sequence[str] = "all",
    seed: int = 0,
    repair: bool = True,
    progress: bool = True,
    street_share: float | None = None,
):
    """Design ``n`` layouts one after the other (layout ``k`` uses seed ``seed + k``): yields :class:`Layout`.

    Each is ready as soon as it is yielded, so an interactive caller can show the first while
    the next is computed; :func:`design_region` writes them all. ``street_share``: see
    :func:`check_street_share`.
    """
    rasters = _region_rasters(synth, conditions, n=n, dropout=dropout, where=where, seed=seed, core_px=DEFAULT_CORE_PX,
                              progress=progress, street_share=street_share)
    for k, raster in enumerate(rasters):
        G, info = layout_graph(raster, conditions, repair=repair)
        yield Layout(name=f"design_{k:02d}", raster=raster, graph=G, summary={**info, **layout_summary(G, raster, conditions)},
                     conditions=conditions, seed=seed + k)


def real_summary(conditions: RegionConditions) -> dict[str, float] | None:
    """:func:`layout_summary` of the region's real streets, extracted like a design; ``None`` without them."""
    from streetlib.extract import extract_graph

    if conditions.streets is None or not conditions.streets.any():
        return None
    real = extract_graph(conditions.streets, transform=conditions.transform, crs=conditions.crs)
    return layout_summary(real, conditions.streets, conditions)


def write_layout(layout: Layout, out_dir: str | Path, *, scene: bool = False) -> list[Path]:
    """Write one layout as ``streetlib design`` does: ``NAME.tif``, ``.gpkg``, ``.shp``, ``.geojson``, ``.png``/``.pdf``
    (and ``NAME.glb`` + ``NAME.html`` with ``scene``); every file atomically. Returns the paths written."""
    import matplotlib.pyplot as plt

    from streetlib.dataset import write_geotiff
    from streetlib.graph import save_graph
    from streetlib.plot import plot_design, save_figure

    out, stem, conditions = Path(out_dir), layout.name, layout.conditions
    out.mkdir(parents=True, exist_ok=True)
    write_geotiff(out / f"{stem}.tif", layout.raster, conditions.transform, conditions.crs)
    written = [out / f"{stem}.tif"]
    for suffix in (".gpkg", ".shp", ".geojson"):
        written += save_graph(layout.graph, out / f"{stem}{suffix}")
    figure = plot_design(layout.raster, layout.graph, conditions.landuse, conditions.transform, title=stem)
    written += save_figure(figure, out / f"{stem}.png")
    plt.close(figure)
    if scene and layout.graph.number_of_edges():
        from streetlib.scene import build_scene, write_scene, write_viewer

        glb = write_scene(build_scene(layout.graph, conditions, seed=layout.seed), out / f"{stem}.glb")
        written += [glb, write_viewer(glb, out / f"{stem}.html")]
    return written


def write_metrics(out_dir: str | Path, layouts: Sequence[Layout], real: dict[str, float] | None) -> pd.DataFrame:
    """``metrics.csv``: one row per layout, plus ``real`` first when known; written atomically, returned."""
    rows = ([{"layout": "real", **real}] if real is not None else []) + [{"layout": x.name, **x.summary} for x in layouts]
    table = pd.DataFrame(rows).set_index("layout")
    with atomic_path(Path(out_dir) / "metrics.csv") as tmp:
        table.to_csv(tmp)
    return table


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
    street_share: float | None = None,
) -> pd.DataFrame:
    """Design ``n`` layouts for a region and write them (see the module docstring).

    Writes into ``out_dir``: ``design_XX.gpkg`` (layers ``edges``, ``nodes``),
    ``design_XX.shp`` (+ ``design_XX_nodes.shp``), ``design_XX.geojson`` (+
    ``_nodes``), ``design_XX.tif`` (the raster, georeferenced),
    ``design_XX.png``/``.pdf`` (preview), ``conditions/`` and ``metrics.csv``
    (one row per design, plus ``real`` when the region's real streets are known); with
    ``scene``, ``design_XX.glb`` (a 3D city, :mod:`streetlib.scene`) and ``design_XX.html``
    (its viewer) too. ``street_share``: how much street to draw, for a model that takes it
    (:func:`check_street_share`).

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
    check_street_share(synth, street_share)  # before anything is written
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    save_conditions(out / "conditions", conditions)
    layouts = []
    for layout in iter_layouts(synth, conditions, n=n, dropout=dropout, where=where, seed=seed, repair=repair,
                               progress=progress, street_share=street_share):
        write_layout(layout, out, scene=scene)
        layouts.append(layout)
    return write_metrics(out, layouts, real_summary(conditions))
