"""Building a dataset on disk: aligned, georeferenced tiles plus a manifest (reading one, and the
torch ``Dataset`` over it: :mod:`streetlib.tileset`).

Layout of a dataset directory::

    manifest.json                 written last, atomically: its presence means "complete"
    tiles/<tile id>/streets.tif   uint8, 255 street / 0 background
    tiles/<tile id>/landuse.tif   uint8 codes of streetlib.legend
    tiles/<tile id>/population.tif float32 persons per km²
    tiles/<tile id>/elevation.tif float32 metres

Every GeoTIFF carries its tile's CRS and affine transform, so a tile opens in
QGIS where it belongs. The manifest records, per tile, its id, area, CRS,
transform, bounds, split and flags, and per dataset the recipe, the sources
with their SHA-256 (and URL, for downloaded ones) and how population and
elevation were obtained.

Tiles are independent jobs: :func:`build_dataset` runs them serially, on a
local process pool (all cores by default) or on a Dask cluster
(``scheduler=``), through :func:`streetlib.parallel.map_ordered`. Workers
return the encoded GeoTIFF bytes and this process writes them, in tile order,
so every mode writes byte-identical files and the same manifest.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import geopandas as gpd
import numpy as np
import shapely
from rasterio.features import rasterize as burn
from rasterio.io import MemoryFile
from rasterio.transform import Affine
from tqdm.auto import tqdm

from streetlib import __version__, legend, parallel
from streetlib.atomic import locked, write_bytes_atomic, write_json_atomic
from streetlib.errors import StreetlibError
from streetlib.rasterize import (
    land_use_from_buildings,
    population_proxy,
    rasterize_density,
    rasterize_land_use,
    rasterize_streets,
)
from streetlib.recipe import Area, Recipe, RemoteFile
from streetlib.sources import landuse as landuse_source
from streetlib.sources import osm as osm_source
from streetlib.sources.census import read_mesh_blocks
from streetlib.sources.download import FetchOptions, fetch_area, file_sha256
from streetlib.sources.elevation import DemWindow, elevation_from_windows, elevation_on_grid, read_dem_windows
from streetlib.sources.osm import read_streets
from streetlib.sources.population import read_census, read_population_points, read_residential_buildings
from streetlib.tiles import Tile, local_crs, make_tiles, project_bounds
from streetlib.tileset import BANDS, FORMAT, MANIFEST, TileArrays, load_manifest

POPULATION_PROXY = "proxy:residential_floor_area"


@dataclasses.dataclass
class AreaSources:
    """Everything read for one area, projected to its tile CRS."""

    name: str
    crs: str
    bounds: tuple[float, float, float, float]
    streets: gpd.GeoDataFrame
    land_use: gpd.GeoDataFrame
    coastline: list[shapely.LineString]
    census: gpd.GeoDataFrame | None
    buildings: gpd.GeoDataFrame | None
    dem_paths: tuple[str, ...]
    flags: dict[str, str]
    dem: tuple[DemWindow, ...] = ()  # the DEM files' windows over the area, read once
    land_use_from: str = "osm"  # "census": land use is the Mesh Block category (see rasterize_tile)
    # where the OSM source has data, in ``crs`` (None: everywhere); outside it the land is "other"
    # and no sea is drawn, since a coastline that ends at an extract's edge cannot tell sea from land there
    coverage: shapely.Polygon | None = None


# --------------------------------------------------------------------------- build


def build_dataset(
    recipe: Recipe,
    out_dir: str | Path,
    *,
    progress: bool = True,
    workers: int | None = None,
    scheduler: str | None = None,
    cache_dir: str | Path | None = None,
    data_root: str | Path | None = None,
    offline: bool | None = None,
) -> dict[str, Any]:
    """Build the dataset of ``recipe`` into ``out_dir``.

    The manifest is removed first and written last (temporary name, then
    rename), so an interrupted build never looks complete; tile files are
    written the same way.

    Parameters
    ----------
    recipe : from :func:`streetlib.recipe.load_recipe`
    out_dir : the dataset directory
    progress : tqdm bars (downloads, tiles)
    workers : local processes for the tiles; ``None``: all cores (fewer for
        small areas, see :func:`streetlib.parallel.resolve_workers`); 1: serial
    scheduler : address of a Dask distributed scheduler to run the tiles on
        instead (``tcp://host:8786``); needs the ``dask`` extra
    cache_dir : where remote sources are downloaded (default
        :func:`streetlib.sources.download.default_cache_dir`)
    data_root : a local folder holding remote sources at their ``path``
        (default ``$STREETLIB_DATA_ROOT``); read instead of downloading
    offline : never download; a missing remote source is an error naming its
        URL and where to put it (default ``$STREETLIB_OFFLINE``)

    Returns
    -------
    dict, the manifest (also at ``out_dir/manifest.json``). Serial, pool and
    Dask builds write identical files and manifests.
    """
    out = Path(out_dir)
    # a second build into the same folder would delete the first one's tiles under it
    with locked(out, what="data build"):
        return _build_dataset(recipe, out, progress=progress, workers=workers, scheduler=scheduler,
                              cache_dir=cache_dir, data_root=data_root, offline=offline)


def _build_dataset(recipe: Recipe, out: Path, *, progress, workers, scheduler, cache_dir, data_root, offline
                   ) -> dict[str, Any]:
    (out / MANIFEST).unlink(missing_ok=True)
    if (out / "tiles").exists():
        shutil.rmtree(out / "tiles")
    fetch_options = FetchOptions(cache_dir=cache_dir, data_root=data_root, offline=offline, progress=progress)
    records: list[dict[str, Any]] = []
    areas: list[dict[str, Any]] = []
    sources: list[dict[str, str]] = []
    for area in recipe.areas:
        area, urls = fetch_area(area, fetch_options, recipe_path=recipe.source_path)
        context = read_area(recipe, area)
        # a national extract read for one city is not needed for the next
        osm_source.clear_cache()
        areas.append({"name": area.name, "crs": context.crs, "bounds": list(context.bounds), "flags": context.flags})
        sources.extend(_source_hashes(area, urls))
        tiles = make_tiles(
            area.name,
            context.bounds,
            context.crs,
            tile_size_px=recipe.tile_size_px,
            resolution_m=recipe.resolution_m,
            stride_px=recipe.stride,
        )
        records.extend(
            record
            for record in _build_tiles(recipe, context, tiles, out, workers, scheduler, progress)
            if record is not None
        )
    if not records:
        raise StreetlibError(
            f"recipe {recipe.source_path or recipe.name} produced no tiles: the areas are smaller than one tile "
            f"({recipe.tile_extent_m:.0f} m) or every tile fell below min_street_fraction/min_population_density"
        )
    splits = spatial_split(
        [r["bounds"] for r in records],
        [r["area"] for r in records],
        test_fraction=recipe.split.test_fraction,
        block_size_m=recipe.split.block_size_m or 4 * recipe.tile_extent_m,
        method=recipe.split.method,
        seed=recipe.split.seed,
        test_areas=recipe.split.test_areas,
        validation_areas=recipe.split.validation_areas,
    )
    for record, split in zip(records, splits):
        record["split"] = split
    summary = summarize(records)
    if recipe.target_tiles is not None:
        summary["target_tiles"] = recipe.target_tiles
    manifest = {
        "format": FORMAT,
        "streetlib_version": __version__,
        "recipe": _recipe_dict(recipe),
        "tile_size_px": recipe.tile_size_px,
        "resolution_m": recipe.resolution_m,
        "areas": areas,
        "sources": sources,
        "tiles": records,
        "summary": summary,
    }
    write_json_atomic(out / MANIFEST, manifest)
    return manifest


def _build_tiles(
    recipe: Recipe,
    context: AreaSources,
    tiles: list[Tile],
    out: Path,
    workers: int | None,
    scheduler: str | None,
    progress: bool,
) -> Iterable[dict[str, Any] | None]:
    """Records of one area's tiles in tile order, serially or on workers."""
    n_workers = parallel.resolve_workers(workers, len(tiles))
    desc = f"tiles {context.name}"
    if scheduler is None and n_workers == 1:
        for tile in tqdm(tiles, desc=desc, unit="tile", disable=not progress):
            yield build_tile(recipe, context, tile, out)
        return
    rendered = parallel.map_ordered(
        render_tile, tiles, shared=(recipe, context), workers=n_workers, scheduler=scheduler,
        progress=progress, desc=desc,
    )
    for result in rendered:
        yield None if result is None else write_rendered_tile(out, *result)


def read_area(recipe: Recipe, area: Area, *, fetch_options: FetchOptions | None = None) -> AreaSources:
    """Read and project every source of one recipe area.

    Remote sources (:class:`streetlib.recipe.RemoteFile`) are fetched first
    (see :func:`streetlib.sources.download.fetch`) with ``fetch_options``.
    """
    if area.osm is None and area.bbox is None and area.place is None:
        raise StreetlibError(f"area {area.name}: needs 'osm', 'place' or 'bbox'")
    if _has_remote(area):
        area, _ = fetch_area(area, fetch_options, recipe_path=recipe.source_path)
    osm = dict(path=area.osm, place=area.place, bbox=area.bbox)
    streets = read_streets(**osm, highway_types=recipe.highway_types)
    if streets.empty:
        raise StreetlibError(
            f"area {area.name}: no streets of types {', '.join(recipe.highway_types)} in {area.osm or area.place or area.bbox}"
        )
    bbox = area.bbox or tuple(float(v) for v in streets.total_bounds)
    crs = local_crs(bbox, recipe.crs)
    bounds = project_bounds(bbox, crs)
    coastline = list(landuse_source.read_coastline(**osm).to_crs(crs).geometry)
    flags: dict[str, str] = {}
    census = buildings = None
    population = area.population
    if population is not None:
        if population.points is not None:
            points = population.points
            census = read_population_points(
                population.path, population.persons_column, x_column=points.x_column, y_column=points.y_column,
                crs=points.crs, cell_area_km2=points.cell_area_km2,
            )
        elif population.counts is not None or population.category_column is not None:
            census = read_mesh_blocks(
                population.path, persons_column=population.persons_column, counts=population.counts,
                code_column=population.code_column, counts_code_column=population.counts_code_column,
                category_column=population.category_column, layer=population.layer, bbox=bbox,
            )
        else:
            census = read_census(population.path, population.persons_column, layer=population.layer)
        census = census.to_crs(crs)
        flags["population"] = "census"
    else:
        flags["population"] = POPULATION_PROXY
    if census is None or (area.land_use != "census" and recipe.built_up_reach_m > 0):
        buildings = read_residential_buildings(**osm).to_crs(crs)
    if area.land_use == "census":
        assert census is not None and "code" in census.columns  # Recipe validation guarantees it
        land_use = census[["code", "geometry"]]
        flags["land_use"] = "census"
    else:
        land_use = landuse_source.read_land_use(**osm).to_crs(crs)
    dem: tuple[DemWindow, ...] = ()
    if area.elevation is not None:
        dem_paths = area.elevation.paths
        # a margin so that bilinear resampling at the area's edge has source pixels
        margin = 4 * recipe.resolution_m
        dem = read_dem_windows(
            dem_paths, (bounds[0] - margin, bounds[1] - margin, bounds[2] + margin, bounds[3] + margin), crs
        )
        flags["elevation"] = "dem"
    else:
        dem_paths = ()
        flags["elevation"] = "missing"
        warnings.warn(
            f"area {area.name}: no DEM in the recipe; elevation is a constant 0 band (flagged 'missing' in the manifest)",
            stacklevel=2,
        )
    return AreaSources(
        name=area.name,
        crs=crs,
        bounds=bounds,
        streets=streets.to_crs(crs),
        land_use=land_use,
        coastline=coastline,
        census=census,
        buildings=buildings,
        dem_paths=dem_paths,
        flags=flags,
        dem=dem,
        land_use_from=area.land_use,
    )


def _has_remote(area: Area) -> bool:
    population = area.population
    candidates = [area.osm, *(area.elevation.paths if area.elevation else ())]
    if population is not None:
        candidates += [population.path, population.counts]
    return any(isinstance(c, RemoteFile) for c in candidates)


def rasterize_tile(recipe: Recipe, context: AreaSources, tile: Tile) -> dict[str, np.ndarray]:
    """The four aligned bands of one tile, per the raster conventions of docs/design.md."""
    box = shapely.box(*tile.bounds)
    grow = box.buffer(recipe.street_width_px * recipe.resolution_m, join_style="mitre")
    streets = _clip(context.streets, grow)
    land_use_polygons = _clip(context.land_use, box)
    covered = box if context.coverage is None else box.intersection(context.coverage)
    sea = landuse_source.sea_polygons(context.coastline, covered) if not covered.is_empty else []
    bands = {
        "streets": rasterize_streets(streets.geometry, tile.transform, tile.shape, width_px=recipe.street_width_px),
    }
    if context.land_use_from == "census":
        bands["landuse"] = census_land_use(land_use_polygons, tile.transform, tile.shape, sea=sea)
    else:
        bands["landuse"] = rasterize_land_use(land_use_polygons, tile.transform, tile.shape, sea=sea)
        if context.buildings is not None:
            bands["landuse"] = land_use_from_buildings(
                bands["landuse"], _clip(context.buildings, box.buffer(recipe.built_up_reach_m + recipe.resolution_m)),
                tile.transform, reach_m=recipe.built_up_reach_m,
            )
    if context.census is not None:
        bands["population"] = rasterize_density(_clip(context.census, box), tile.transform, tile.shape)
    else:
        bands["population"] = population_proxy(
            _clip(context.buildings, box.buffer(500)),
            bands["landuse"],
            tile.transform,
            floor_area_per_person_m2=recipe.floor_area_per_person_m2,
        )
    if context.dem or context.dem_paths:
        if context.dem:
            elevation = elevation_from_windows(context.dem, tile.transform, tile.shape, tile.crs)
        else:  # an AreaSources made by hand, without the windows
            elevation = elevation_on_grid(context.dem_paths, tile.transform, tile.shape, tile.crs)
        gaps = np.isnan(elevation)
        if gaps.all():
            elevation[:] = 0.0
        elif gaps.any():
            elevation[gaps] = float(np.nanmean(elevation))
        bands["elevation"] = elevation
    else:
        bands["elevation"] = np.zeros(tile.shape, dtype=np.float32)
    return bands


def census_land_use(
    blocks: gpd.GeoDataFrame, transform: Affine, shape: tuple[int, int], *, sea=()
) -> np.ndarray:
    """Land use from census polygons (column ``code``), with sea only where no polygon lies.

    Mesh Blocks tile all of Australia, water included (category "Water"), so
    their category is the land use wherever they reach; OSM's coastline only
    marks as water the open sea beyond the outermost Mesh Blocks. OSM's own
    land-use and water polygons are not used: the legend stays exactly the
    ABS's, as in the paper.

    Returns
    -------
    ndarray of uint8 codes of :mod:`streetlib.legend`.
    """
    out = rasterize_land_use(blocks, transform, shape)
    sea = [g for g in sea if not g.is_empty]
    if sea:
        footprints = [g for g in blocks.geometry if not g.is_empty]
        covered = (
            burn(((g, 1) for g in footprints), out_shape=shape, transform=transform, fill=0, dtype="uint8")
            if footprints else np.zeros(shape, dtype=np.uint8)
        )
        water = burn(((g, 1) for g in sea), out_shape=shape, transform=transform, fill=0, dtype="uint8")
        out[(water == 1) & (covered == 0)] = legend.WATER
    return out


def render_tile(
    recipe: Recipe, context: AreaSources, tile: Tile
) -> tuple[dict[str, Any], dict[str, bytes]] | None:
    """Rasterize one tile: its manifest record and its bands as GeoTIFF bytes; ``None`` when filters skip it.

    Runs in a worker process in a parallel build; :func:`write_rendered_tile` writes the result.
    """
    bands = rasterize_tile(recipe, context, tile)
    street_fraction = float((bands["streets"] > 0).mean())
    mean_density = float(bands["population"].mean())
    water = float((bands["landuse"] == legend.WATER).mean())
    open_land = water + float((bands["landuse"] == legend.PARKLAND).mean())
    shows_open_land = 0 < recipe.open_land_share <= open_land and water < 0.95
    if (street_fraction < recipe.min_street_fraction and not shows_open_land) or mean_density < recipe.min_population_density:
        return None
    flags = [f"{key}:{value}" for key, value in context.flags.items() if value != "census" and value != "dem"]
    if (context.dem or context.dem_paths) and np.ptp(bands["elevation"]) == 0:
        flags.append("elevation:no_coverage")
    files, blobs = {}, {}
    for band, array in bands.items():
        relative = f"tiles/{tile.id}/{band}.tif"
        blobs[relative] = encode_geotiff(array.astype(BANDS[band]), tile.transform, tile.crs)
        files[band] = relative
    record = {
        "id": tile.id,
        "area": tile.area,
        "crs": tile.crs,
        "transform": list(tile.transform)[:6],
        "bounds": list(tile.bounds),
        "size_px": tile.size_px,
        "street_fraction": round(street_fraction, 6),
        "mean_population_density": round(mean_density, 3),
        "landuse_mapped_fraction": round(float((bands["landuse"] != legend.OTHER).mean()), 6),
        "flags": flags,
        "files": files,
    }
    return record, blobs


def write_rendered_tile(out: Path, record: dict[str, Any], blobs: dict[str, bytes]) -> dict[str, Any]:
    """Write a rendered tile's GeoTIFFs under ``out`` (each atomically); returns its record."""
    for relative, data in blobs.items():
        write_bytes_atomic(out / relative, data)
    return record


def build_tile(recipe: Recipe, context: AreaSources, tile: Tile, out: Path) -> dict[str, Any] | None:
    """Rasterize one tile and write its GeoTIFFs; ``None`` when filters skip it."""
    rendered = render_tile(recipe, context, tile)
    return None if rendered is None else write_rendered_tile(out, *rendered)


def _clip(frame: gpd.GeoDataFrame | None, box: shapely.Geometry) -> gpd.GeoDataFrame:
    if frame is None or frame.empty:
        return frame
    return frame.iloc[frame.sindex.query(box, predicate="intersects")]


# --------------------------------------------------------------------------- split


def spatial_split(
    bounds: Sequence[Sequence[float]],
    areas: Sequence[str],
    *,
    test_fraction: float = 0.3,
    block_size_m: float,
    method: str = "blocks",
    seed: int = 0,
    test_areas: Sequence[str] = (),
    validation_areas: Sequence[str] = (),
) -> list[str]:
    """Assign tiles to ``train``, ``test``, ``val`` or ``buffer``, blocked in space.

    ``method="blocks"``: tiles are grouped by the square block (side
    ``block_size_m``) of their area that holds their centre; blocks, shuffled
    with ``seed``, go to test until ``test_fraction`` of the tiles is reached.
    Good for large regions: the test set samples the whole region.

    ``method="strips"``: in each area, the tiles at one end of its longer axis
    (which end is drawn with ``seed``) go to test, ``test_fraction`` of the
    area's tile positions. For areas only a few tiles across, where blocks
    would leave almost nothing after the buffer rule, one straight border
    loses the fewest tiles.

    ``method="areas"``: every tile of the areas in ``test_areas`` is test, of
    the areas in ``validation_areas`` val, the rest train (held-out cities;
    ``test_fraction`` and ``seed`` unused).

    Either way a train tile that overlaps a test tile becomes ``buffer`` (used
    by neither), so no pixel of ground is seen by both splits; tiles that
    merely share an edge share no pixel.

    Parameters
    ----------
    bounds : per tile (minx, miny, maxx, maxy), metres in the tile's CRS
    areas : per tile, its area name (tiles of different areas never overlap)

    Returns
    -------
    list of str, one split per tile, in input order.
    """
    boxes = np.asarray(bounds, dtype=float).reshape(-1, 4)
    rng = np.random.default_rng(seed)
    if method == "blocks":
        test = _block_test_set(boxes, areas, test_fraction, block_size_m, rng)
    elif method == "strips":
        test = _strip_test_set(boxes, areas, test_fraction, rng)
    elif method == "areas":
        held_out = set(test_areas)
        test = {i for i, area in enumerate(areas) if area in held_out}
    else:
        raise StreetlibError(f"split method must be 'blocks', 'strips' or 'areas', got {method!r}")
    validation = set(validation_areas) if method == "areas" else set()
    splits = ["test" if i in test else "val" if areas[i] in validation else "train" for i in range(len(boxes))]
    for i in range(len(boxes)):
        if splits[i] == "train" and any(
            areas[i] == areas[j] and _boxes_overlap(boxes[i], boxes[j]) for j in test
        ):
            splits[i] = "buffer"
    return splits


def _block_test_set(boxes, areas, test_fraction, block_size_m, rng) -> set[int]:
    centres = (boxes[:, :2] + boxes[:, 2:]) / 2
    keys = [(area, int(cx // block_size_m), int(cy // block_size_m)) for area, (cx, cy) in zip(areas, centres)]
    blocks = sorted(set(keys))
    chosen: set = set()
    n_test = 0
    for index in rng.permutation(len(blocks)):
        if n_test >= test_fraction * len(keys):
            break
        chosen.add(blocks[index])
        n_test += keys.count(blocks[index])
    return {i for i, key in enumerate(keys) if key in chosen}


def _strip_test_set(boxes, areas, test_fraction, rng) -> set[int]:
    test: set[int] = set()
    for area in sorted(set(areas)):
        members = np.array([i for i, a in enumerate(areas) if a == area])
        extent = boxes[members, 2:].max(axis=0) - boxes[members, :2].min(axis=0)
        axis = int(np.argmax(extent))  # 0: x (west-east), 1: y (south-north)
        positions = np.unique(boxes[members, axis])
        if rng.random() < 0.5:
            positions = positions[::-1]
        n_test = max(1, int(round(test_fraction * len(positions))))
        chosen = set(positions[len(positions) - n_test :].tolist())
        test.update(int(i) for i in members if boxes[i, axis] in chosen)
    return test


def _boxes_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """True when two boxes share interior (tiles that only touch share no pixel)."""
    return bool(a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3])


# --------------------------------------------------------------------------- read


def summarize(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    splits = [r.get("split") for r in records]
    return {
        "tiles": len(records),
        "train": splits.count("train"),
        "test": splits.count("test"),
        **({"val": splits.count("val")} if "val" in splits else {}),
        "buffer": splits.count("buffer"),
        "street_fraction": round(float(np.mean([r["street_fraction"] for r in records])), 4) if records else 0.0,
        "flags": sorted({flag for r in records for flag in r["flags"]}),
    }


# --------------------------------------------------------------------------- torch


def encode_geotiff(array: np.ndarray, transform: Affine, crs: str) -> bytes:
    """A single-band GeoTIFF (deflate-compressed) as bytes."""
    profile = dict(
        driver="GTiff",
        height=array.shape[0],
        width=array.shape[1],
        count=1,
        dtype=array.dtype.name,
        crs=crs,
        transform=transform,
        compress="deflate",
    )
    with MemoryFile() as memory:
        with memory.open(**profile) as dst:
            dst.write(array, 1)
        return memory.read()


def write_geotiff(path: Path, array: np.ndarray, transform: Affine, crs: str) -> None:
    """Write a single-band GeoTIFF atomically (deflate-compressed)."""
    write_bytes_atomic(path, encode_geotiff(array, transform, crs))


def sha256_file(path: str | Path, chunk_bytes: int = 1 << 20) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(chunk_bytes), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _source_hashes(area, urls: dict[str, str] | None = None) -> list[dict[str, str]]:
    paths: list[tuple[str, str]] = []
    if area.osm:
        paths.append(("osm", area.osm))
    if area.population:
        paths.append(("population", area.population.path))
        if area.population.counts:
            paths.append(("counts", area.population.counts))
    if area.elevation:
        paths.extend(("elevation", p) for p in area.elevation.paths)
    entries = []
    for kind, path in paths:
        entry = {"area": area.name, "kind": kind, "path": path, "sha256": file_sha256(path)}
        if urls and path in urls:
            entry["url"] = urls[path]
        entries.append(entry)
    return entries


def _recipe_dict(recipe: Recipe) -> dict[str, Any]:
    return json.loads(json.dumps(dataclasses.asdict(recipe)))


def save_tiles(
    out_dir: str | Path, tiles: Sequence[TileArrays], splits: Sequence[str], *, name: str = "custom"
) -> dict[str, Any]:
    """Write arrays as a dataset (GeoTIFFs + manifest), e.g. hand-made conditions or test fixtures.

    Every tile must be square and share one size and resolution. The manifest
    is written last, atomically, as in :func:`build_dataset`.

    Returns
    -------
    dict, the manifest.
    """
    out = Path(out_dir)
    (out / MANIFEST).unlink(missing_ok=True)
    if not tiles:
        raise StreetlibError("save_tiles needs at least one tile")
    size_px = tiles[0].streets.shape[0]
    records = []
    for tile, split in zip(tiles, splits, strict=True):
        files = {}
        for band in BANDS:
            array = np.asarray(getattr(tile, band))
            if array.shape != (size_px, size_px):
                raise StreetlibError(f"tile {tile.id}: band {band} has shape {array.shape}, expected {(size_px, size_px)}")
            relative = f"tiles/{tile.id}/{band}.tif"
            write_geotiff(out / relative, array.astype(BANDS[band]), tile.transform, tile.crs)
            files[band] = relative
        west, north, res = tile.transform.c, tile.transform.f, tile.transform.a
        records.append({
            "id": tile.id, "area": name, "crs": tile.crs, "transform": list(tile.transform)[:6],
            "bounds": [west, north - size_px * res, west + size_px * res, north], "size_px": size_px,
            "street_fraction": round(float((tile.streets > 0).mean()), 6),
            "mean_population_density": round(float(np.mean(tile.population)), 3),
            "flags": [], "files": files, "split": split,
        })
    manifest = {
        "format": FORMAT, "streetlib_version": __version__, "recipe": None,
        "tile_size_px": size_px, "resolution_m": float(tiles[0].transform.a),
        "areas": [{"name": name, "crs": tiles[0].crs, "bounds": None, "flags": {}}],
        "sources": [], "tiles": records, "summary": summarize(records),
    }
    write_json_atomic(out / MANIFEST, manifest)
    return manifest


def tile_street_graphs(data_dir: str | Path, tile_ids: Sequence[str], manifest: dict[str, Any] | None = None) -> dict[str, Any]:
    """The true street graph of each tile: the recipe's OSM centre lines clipped to the tile.

    Reads each area's local OSM file once (areas given by ``place``/``bbox`` only
    are skipped: that needs the network). Returns {tile id: networkx graph}.
    """
    import shapely

    from streetlib.graph import graph_from_lines
    from streetlib.sources.osm import read_streets

    manifest = manifest or load_manifest(data_dir)
    recipe = manifest["recipe"]
    records = {t["id"]: t for t in manifest["tiles"]}
    areas = {a["name"]: a for a in recipe["areas"]}
    lines_of: dict[str, Any] = {}
    graphs = {}
    for tile_id in tile_ids:
        record = records[tile_id]
        area = areas.get(record["area"], {})
        if not area.get("osm"):
            continue
        if record["area"] not in lines_of:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                streets = read_streets(path=area["osm"], highway_types=recipe["highway_types"])
            lines = streets.to_crs(record["crs"]).geometry.values
            lines_of[record["area"]] = (lines, shapely.STRtree(lines))
        lines, tree = lines_of[record["area"]]
        box = tuple(record["bounds"])
        inside = shapely.clip_by_rect(lines[tree.query(shapely.box(*box))], *box)
        graphs[tile_id] = graph_from_lines(inside, crs=record["crs"], clip_box=box)
    return graphs
