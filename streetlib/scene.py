"""From a street layout to a 3D city scene: glTF 2.0 for Blender, Unity, Unreal, three.js, QGIS 3D.

The paper hands its layouts to a commercial program to build its virtual
environments; this module builds one with open tools (shapely, trimesh, its
glTF exporter and mapbox-earcut for triangulation). :func:`build_scene` takes
a street graph (:mod:`streetlib.graph` conventions) and the region's
conditions (:class:`streetlib.design.RegionConditions`) and makes:

- **street surfaces**: each edge buffered by half the width of its road class
  (:data:`ROAD_WIDTHS_M`); the buffers of all edges are merged, so junctions
  close without gaps or overlapping slivers, and where two classes meet the
  wider one keeps the junction. Draped on the elevation band;
- **ground**: the elevation band as a terrain grid, coloured by land use;
- **water and parks**: flat coloured surfaces from the land-use band;
- **blocks, lots and buildings**: the polygons the streets (and the region's
  border) enclose (shapely ``polygonize``), less the street surfaces, split
  into lots on a grid along each block's longer side; on each lot a box whose
  footprint and height follow the lot's land use and population density
  (:data:`BUILDING_RULES`: none on parkland, water and farmland; taller where
  denser).

Coordinates are local metres in glTF's axes (x east, y up, z south) from an
origin that the scene's ``extras`` record with the CRS, so the scene can be
put back on the map: a vertex (x, y, z) is at easting ``origin[0] + x``,
northing ``origin[1] - z``, height ``origin[2] + y`` in that CRS.
:func:`write_viewer` wraps a scene in one self-contained HTML page (three.js,
orbit controls) that opens offline in a browser.
"""

from __future__ import annotations

import base64
import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import shapely

from streetlib import legend
from streetlib.atomic import atomic_path, write_text_atomic
from streetlib.errors import StreetlibError

#: street surface width per road class, metres (two lanes and footways for residential streets,
#: four lanes for primary roads); edges without a class are residential, repair links 6 m
ROAD_WIDTHS_M: dict[str, float] = {"primary": 16.0, "secondary": 12.0, "tertiary": 10.0, "residential": 7.0}
REPAIR_WIDTH_M = 6.0
#: storey height, metres
FLOOR_HEIGHT_M = 3.2


@dataclasses.dataclass(frozen=True)
class BuildingRule:
    """How a land use is built up: lots of ``lot_m`` a side, buildings ``setback_m`` inside them,
    ``floors_min`` storeys plus one per ``persons_per_floor`` persons/km², at most ``floors_max``."""

    lot_m: float
    setback_m: float
    floors_min: int
    floors_max: int
    persons_per_floor: float = math.inf


#: land-use code -> how it is built up; ``None``: no buildings (parkland, water, farmland)
BUILDING_RULES: dict[int, BuildingRule | None] = {
    legend.OTHER: BuildingRule(30.0, 6.0, 1, 2, 4000.0),
    legend.RESIDENTIAL: BuildingRule(20.0, 3.0, 1, 12, 1500.0),
    legend.COMMERCIAL: BuildingRule(30.0, 2.0, 3, 25, 1000.0),
    legend.INDUSTRIAL: BuildingRule(50.0, 6.0, 2, 3),
    legend.PARKLAND: None,
    legend.EDUCATION: BuildingRule(40.0, 8.0, 3, 4),
    legend.MEDICAL: BuildingRule(40.0, 6.0, 4, 8),
    legend.TRANSPORT: BuildingRule(50.0, 10.0, 1, 2),
    legend.WATER: None,
    legend.PRIMARY_PRODUCTION: None,
}

#: RGBA colours of the scene's materials
STREET_COLOUR = (70, 70, 75, 255)
BUILDING_COLOURS: dict[int, tuple[int, int, int, int]] = {
    legend.OTHER: (200, 195, 185, 255), legend.RESIDENTIAL: (235, 225, 205, 255),
    legend.COMMERCIAL: (205, 95, 85, 255), legend.INDUSTRIAL: (160, 130, 100, 255),
    legend.EDUCATION: (235, 205, 90, 255), legend.MEDICAL: (235, 160, 190, 255),
    legend.TRANSPORT: (235, 150, 70, 255),
}
WATER_COLOUR = (60, 120, 200, 255)
PARK_COLOUR = (90, 170, 80, 255)
#: heights above the ground, metres, that keep surfaces from flickering into each other
STREET_LIFT_M, WATER_LIFT_M, PARK_LIFT_M = 0.3, 0.2, 0.1


def edge_widths(G: nx.Graph) -> list[float]:
    """Surface width of each edge of ``G`` (in ``G.edges`` order), metres, from ``road_class`` and ``repair``."""
    widths = []
    for _, _, data in G.edges(data=True):
        if data.get("repair"):
            widths.append(REPAIR_WIDTH_M)
        else:
            widths.append(ROAD_WIDTHS_M.get(str(data.get("road_class", "residential")), ROAD_WIDTHS_M["residential"]))
    return widths


def _edge_lines(G: nx.Graph) -> list[shapely.LineString]:
    lines = []
    for u, v, data in G.edges(data=True):
        geometry = data.get("geometry")
        if geometry is None:
            geometry = shapely.LineString([(G.nodes[u]["x"], G.nodes[u]["y"]), (G.nodes[v]["x"], G.nodes[v]["y"])])
        lines.append(geometry)
    return lines


def street_surfaces(G: nx.Graph) -> dict[str, shapely.Geometry]:
    """The street surface of each road class, disjoint, whose union covers every edge's buffer.

    Each edge is buffered by half its width (:func:`edge_widths`, flat ends at dead ends, round
    joins); the classes are merged widest first and each class keeps only what no wider class
    covers, so a junction belongs to its widest street and nothing overlaps.

    Returns
    -------
    dict: road class (and ``repair``) -> Polygon or MultiPolygon in the graph's CRS, widest first.
    """
    lines = _edge_lines(G)
    classes = ["repair" if d.get("repair") else str(d.get("road_class", "residential")) for *_, d in G.edges(data=True)]
    widths = edge_widths(G)
    by_class: dict[str, list[shapely.Geometry]] = {}
    width_of: dict[str, float] = {}
    for line, name, width in zip(lines, classes, widths):
        by_class.setdefault(name, []).append(shapely.buffer(line, width / 2, cap_style="flat", join_style="round"))
        width_of[name] = width
    surfaces, covered = {}, None
    for name in sorted(by_class, key=lambda n: -width_of[n]):
        merged = shapely.union_all(by_class[name])
        # flat caps leave a notch where a street meets a junction at an angle: round discs at the
        # nodes close it, and the union absorbs them
        own = merged if covered is None else shapely.difference(merged, covered)
        covered = merged if covered is None else shapely.union(covered, merged)
        if not own.is_empty:
            surfaces[name] = own
    return surfaces


def _junction_discs(G: nx.Graph) -> shapely.Geometry:
    """Discs at every vertex of degree >= 2, of the widest street meeting there: junctions without notches."""
    widths = dict(zip(G.edges, edge_widths(G)))
    discs = []
    for node in G.nodes:
        if G.degree(node) < 2:
            continue
        width = max(widths.get((u, v), widths.get((v, u), 0.0)) for u, v in G.edges(node))
        discs.append(shapely.Point(G.nodes[node]["x"], G.nodes[node]["y"]).buffer(width / 2, quad_segs=8))
    return shapely.union_all(discs) if discs else shapely.Polygon()


def city_blocks(G: nx.Graph, streets: shapely.Geometry, bounds: tuple[float, float, float, float] | None = None,
                *, min_area_m2: float = 200.0) -> list[shapely.Polygon]:
    """The land the streets enclose, less the street surfaces.

    Parameters
    ----------
    G : the layout (its edges are noded where they cross)
    streets : the union of the street surfaces
    bounds : (minx, miny, maxx, maxy) of the region in the CRS; its border closes the blocks at
        the edge (``None``: only blocks the streets close on all sides)
    min_area_m2 : smaller pieces are left out (slivers between parallel ribbons)
    """
    lines = _edge_lines(G)
    if bounds is not None:
        lines.append(shapely.box(*bounds).exterior)
    if not lines:
        return []
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.union_all(lines))))
    blocks = []
    for face in faces:
        land = shapely.difference(face, streets) if not streets.is_empty else face
        blocks.extend(p for p in shapely.get_parts(land) if p.area >= min_area_m2)
    return blocks


def _lots(block: shapely.Polygon, lot_m: float) -> np.ndarray:
    """Lots of about ``lot_m`` a side covering ``block``, on a grid along its longer side (array of polygons)."""
    envelope = shapely.oriented_envelope(block)
    corners = np.asarray(envelope.exterior.coords)[:4] if envelope.geom_type == "Polygon" else None
    if corners is None:
        return np.array([block], dtype=object)
    edges = np.diff(np.vstack([corners, corners[:1]]), axis=0)
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    major = int(np.argmax(lengths[:2]))
    u = edges[major] / lengths[major]
    v = np.array([-u[1], u[0]])
    origin = corners[0]
    along, across = lengths[major], lengths[1 - major]
    nu, nv = max(1, round(along / lot_m)), max(1, round(across / lot_m))
    su, sv = along / nu, across / nv
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    i, j = i.ravel(), j.ravel()
    # the envelope's corners run round it, so corner 0 plus multiples of u and v covers it
    if np.dot(edges[major - 1] if major else -edges[3], v) < 0:
        v = -v
    quad = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    offsets = (i[:, None, None] + quad[None, :, 0:1]) * su * u + (j[:, None, None] + quad[None, :, 1:2]) * sv * v
    cells = shapely.polygons(origin + offsets)
    return shapely.intersection(cells, block)


def building_footprints(
    blocks: list[shapely.Polygon], conditions: Any, *, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Buildings on the lots of each block, by :data:`BUILDING_RULES`.

    A block is cut into lots of the size its prevailing land use (at its representative
    point) asks for; each lot is then built up by the land use and population density at
    its own centre: nothing on parkland, water and farmland, or on "other" land where nobody
    lives; elsewhere a rectangle ``setback_m`` inside the lot (its oriented envelope, kept
    when the lot fills at least 70 % of it) of whole storeys, with a seeded jitter of up to
    one storey.

    Returns
    -------
    (corners float64 (N, 4, 2) in the CRS, heights_m float64 (N,), land-use codes uint8 (N,)).
    """
    rng = np.random.default_rng(seed)
    landuse = np.asarray(conditions.landuse)
    population = np.asarray(conditions.population)
    rows, cols = landuse.shape
    inverse = ~conditions.transform

    def pixels(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, r = inverse * (x, y)
        return np.clip(np.asarray(r).astype(int), 0, rows - 1), np.clip(np.asarray(c).astype(int), 0, cols - 1)

    corners, heights, codes = [], [], []
    for block in blocks:
        point = block.representative_point()
        r, c = pixels(np.array([point.x]), np.array([point.y]))
        prevailing = BUILDING_RULES.get(int(landuse[r[0], c[0]]))
        lots = _lots(block, prevailing.lot_m if prevailing else BUILDING_RULES[legend.RESIDENTIAL].lot_m)
        lot_m = prevailing.lot_m if prevailing else BUILDING_RULES[legend.RESIDENTIAL].lot_m
        lots = lots[shapely.area(lots) >= 0.5 * lot_m**2]
        if not len(lots):
            continue
        centres = shapely.centroid(lots)
        r, c = pixels(shapely.get_x(centres), shapely.get_y(centres))
        lot_codes, density = landuse[r, c], population[r, c].astype(np.float64)
        for code in np.unique(lot_codes):
            rule = BUILDING_RULES.get(int(code))
            here = (lot_codes == code) & ((code != legend.OTHER) | (density > 0))
            if rule is None or not here.any():
                continue
            footprints = shapely.buffer(lots[here], -rule.setback_m, join_style="mitre")
            full = ~shapely.is_empty(footprints)
            envelopes = shapely.oriented_envelope(footprints[full])
            keep = (shapely.get_type_id(envelopes) == 3) & (shapely.area(footprints[full]) >= 0.7 * shapely.area(envelopes))
            if not keep.any():
                continue
            corners.extend(np.asarray(e.exterior.coords)[:4] for e in envelopes[keep])
            floors = rule.floors_min + density[here][full][keep] / rule.persons_per_floor
            floors = floors + rng.uniform(-0.5, 0.5, int(keep.sum()))
            heights.append(np.clip(np.round(floors), rule.floors_min, rule.floors_max) * FLOOR_HEIGHT_M)
            codes.append(np.full(int(keep.sum()), code, np.uint8))
    if not corners:
        return np.zeros((0, 4, 2)), np.zeros(0), np.zeros(0, np.uint8)
    return np.stack(corners), np.concatenate(heights), np.concatenate(codes)


# --------------------------------------------------------------------------- meshes


class _Ground:
    """Bilinear heights of the elevation band at CRS points, metres."""

    def __init__(self, conditions: Any):
        self.elevation = np.asarray(conditions.elevation, dtype=np.float64)
        self.inverse = ~conditions.transform

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        from scipy.ndimage import map_coordinates

        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        cols, rows = self.inverse * (xy[:, 0], xy[:, 1])
        return map_coordinates(self.elevation, [np.asarray(rows) - 0.5, np.asarray(cols) - 0.5], order=1, mode="nearest")


def _triangulate(geometry: shapely.Geometry, max_edge_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 2), faces (F, 3)) of a polygon or multipolygon, its boundary densified to ``max_edge_m``."""
    from trimesh.creation import triangulate_polygon

    vertices, faces, count = [], [], 0
    for polygon in shapely.get_parts(geometry):
        if polygon.is_empty or polygon.area <= 0:
            continue
        polygon = shapely.segmentize(polygon, max_edge_m)
        v, f = triangulate_polygon(polygon, engine="earcut")
        vertices.append(v)
        faces.append(f + count)
        count += len(v)
    if not vertices:
        return np.zeros((0, 2)), np.zeros((0, 3), np.int64)
    return np.vstack(vertices), np.vstack(faces)


def _mesh(xy: np.ndarray, z: np.ndarray, faces: np.ndarray, colour, origin: np.ndarray, name: str):
    import trimesh

    local = np.column_stack([xy[:, 0] - origin[0], z - origin[2], -(xy[:, 1] - origin[1])])
    colours = np.broadcast_to(np.asarray(colour, np.uint8), (len(local), 4)).copy()
    mesh = trimesh.Trimesh(local, faces, vertex_colors=colours, process=False)
    mesh.metadata["name"] = name
    return mesh


def _ground_mesh(conditions: Any, origin: np.ndarray, cell_m: float):
    """The terrain over the whole region, pixel edge to edge: a grid every ``cell_m``, heights
    bilinear in the elevation band, vertex colours of the land use at each vertex."""
    import trimesh

    rows, cols = conditions.shape
    step = max(1, int(round(cell_m / conditions.resolution_m)))
    r = np.unique(np.append(np.arange(0, rows + 1, step), rows))
    c = np.unique(np.append(np.arange(0, cols + 1, step), cols))
    rr, cc = np.meshgrid(r, c, indexing="ij")
    x, y = conditions.transform * (cc, rr)
    xy = np.column_stack([np.ravel(x), np.ravel(y)])
    z = _Ground(conditions)(xy)
    nr, nc = len(r), len(c)
    idx = np.arange(nr * nc).reshape(nr, nc)
    a, b, d, e = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    # counter-clockwise seen from above (+y up in the glTF frame)
    faces = np.vstack([np.column_stack([a, d, b]), np.column_stack([b, d, e])])
    codes = np.asarray(conditions.landuse)[np.minimum(rr, rows - 1), np.minimum(cc, cols - 1)].ravel()
    # land-use colours toned towards an earthy grey: streets and buildings stand out on them
    rgb = ((0.55 * legend.land_use_rgb(codes) + 0.45 * np.array([0.62, 0.60, 0.55])) * 255).astype(np.uint8)
    local = np.column_stack([xy[:, 0] - origin[0], z - origin[2], -(xy[:, 1] - origin[1])])
    return trimesh.Trimesh(local, faces, vertex_colors=np.column_stack([rgb, np.full(len(local), 255, np.uint8)]),
                           process=False)


def _box_meshes(corners: np.ndarray, heights: np.ndarray, codes: np.ndarray, ground: _Ground, origin: np.ndarray):
    """Extruded rectangles, all in one mesh: 8 vertices and 12 triangles each, standing on the lowest corner."""
    import trimesh

    n = len(corners)
    base = ground(corners.reshape(-1, 2)).reshape(n, 4).min(axis=1)
    # orient every footprint counter-clockwise in (east, north)
    signed = np.sum(corners[:, :, 0] * np.roll(corners[:, :, 1], -1, 1) - np.roll(corners[:, :, 0], -1, 1) * corners[:, :, 1], 1)
    corners = np.where((signed < 0)[:, None, None], corners[:, ::-1], corners)
    bottom = np.concatenate([corners, base[:, None, None].repeat(4, 1)], axis=2)
    top = np.concatenate([corners, (base + heights)[:, None, None].repeat(4, 1)], axis=2)
    points = np.concatenate([bottom, top], axis=1).reshape(-1, 3)
    local = np.column_stack([points[:, 0] - origin[0], points[:, 2] - origin[2], -(points[:, 1] - origin[1])])
    # faces of one box (0-3 bottom, 4-7 top), wound outwards in the glTF frame
    template = np.array([[4, 5, 6], [4, 6, 7],
                         [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7],
                         [0, 3, 2], [0, 2, 1]])
    faces = (template[None] + 8 * np.arange(n)[:, None, None]).reshape(-1, 3)
    colours = np.array([BUILDING_COLOURS.get(int(c), BUILDING_COLOURS[legend.OTHER]) for c in codes], np.uint8)
    return trimesh.Trimesh(local, faces, vertex_colors=np.repeat(colours, 8, axis=0), process=False)


def build_scene(
    G: nx.Graph,
    conditions: Any,
    *,
    seed: int = 0,
    ground_cell_m: float | None = None,
    buildings: bool = True,
):
    """A glTF-ready 3D scene of a layout on its region (see the module docstring).

    Parameters
    ----------
    G : street graph in the CRS of ``conditions`` (``G.graph["crs"]``), edges with ``geometry``
        and optionally ``road_class`` and ``repair`` (what ``streetlib design`` writes)
    conditions : :class:`streetlib.design.RegionConditions` (land use, population, elevation on
        one grid)
    seed : seeds the storey jitter of the buildings
    ground_cell_m : terrain grid spacing; default the raster's, coarsened to at most 400 x 400
        cells
    buildings : build lots and buildings (off: streets, ground, water and parks only)

    Returns
    -------
    ``trimesh.Scene`` with geometries ``ground``, ``water``, ``parks``, ``streets_<class>``,
    ``buildings``; ``scene.metadata`` holds the georeference (``crs``, ``origin`` easting,
    northing and height of the local origin, ``axes``, ``units``) and counts.

    Raises
    ------
    StreetlibError : an empty layout, or a layout in another CRS than the conditions
    """
    import trimesh

    if G.number_of_edges() == 0:
        raise StreetlibError("the layout has no streets: nothing to build a scene from; check the layout file")
    layout_crs = G.graph.get("crs")
    if layout_crs and conditions.crs and not _same_crs(layout_crs, conditions.crs):
        raise StreetlibError(
            f"the layout is in {layout_crs} but the conditions are in {conditions.crs}; "
            "reproject one of them (the layout as streetlib design wrote it is in the conditions' CRS)"
        )
    rows, cols = conditions.shape
    res = conditions.resolution_m
    west, north = conditions.transform * (0, 0)
    east, south = conditions.transform * (cols, rows)
    bounds = (min(west, east), min(south, north), max(west, east), max(south, north))
    elevation = np.asarray(conditions.elevation, dtype=np.float64)
    origin = np.array([bounds[0], bounds[3], float(np.nanmin(elevation)) if elevation.size else 0.0])
    ground = _Ground(conditions)
    if ground_cell_m is None:
        ground_cell_m = max(res, max(rows, cols) * res / 400)
    scene = trimesh.Scene()
    scene.add_geometry(_ground_mesh(conditions, origin, ground_cell_m), geom_name="ground")

    from rasterio.features import shapes

    landuse = np.asarray(conditions.landuse)
    for code, name, colour, lift, flat in ((legend.WATER, "water", WATER_COLOUR, WATER_LIFT_M, True),
                                           (legend.PARKLAND, "parks", PARK_COLOUR, PARK_LIFT_M, False)):
        mask = landuse == code
        if not mask.any():
            continue
        polygons = [shapely.geometry.shape(g) for g, v in shapes(mask.astype(np.uint8), mask=mask,
                                                                  transform=conditions.transform) if v == 1]
        area = shapely.simplify(shapely.union_all(polygons), res / 2)
        xy, faces = _triangulate(area, 4 * res)
        if not len(faces):
            continue
        z = ground(xy)
        z = np.full(len(xy), z.min()) if flat else z
        scene.add_geometry(_mesh(xy, z + lift, faces, colour, origin, name), geom_name=name)

    surfaces = street_surfaces(G)
    surfaces = _close_junctions(G, surfaces)
    for name, surface in surfaces.items():
        xy, faces = _triangulate(surface, 10.0)
        scene.add_geometry(_mesh(xy, ground(xy) + STREET_LIFT_M, faces, STREET_COLOUR, origin, name),
                           geom_name=f"streets_{name}")
    streets = shapely.union_all(list(surfaces.values()))
    blocks = city_blocks(G, streets, bounds) if buildings else []
    corners, heights, codes = building_footprints(blocks, conditions, seed=seed) if blocks else (np.zeros((0, 4, 2)), [], [])
    if len(corners):
        scene.add_geometry(_box_meshes(corners, np.asarray(heights), np.asarray(codes), ground, origin),
                           geom_name="buildings")
    scene.metadata.update({
        "generator": "streetlib",
        "crs": str(conditions.crs),
        "origin": [float(v) for v in origin],
        "axes": "x east, y up, z south (glTF); easting = origin[0] + x, northing = origin[1] - z, height = origin[2] + y",
        "units": "m",
        "bounds": [float(v) for v in bounds],
        "street_area_m2": float(streets.area),
        "blocks": len(blocks),
        "buildings": int(len(corners)),
    })
    return scene


def _close_junctions(G: nx.Graph, surfaces: dict[str, shapely.Geometry]) -> dict[str, shapely.Geometry]:
    """Add to the widest class the junction discs that no surface covers yet (the notch of flat caps)."""
    if not surfaces:
        return surfaces
    covered = shapely.union_all(list(surfaces.values()))
    missing = shapely.difference(_junction_discs(G), covered)
    widest = next(iter(surfaces))
    out = dict(surfaces)
    if not missing.is_empty:
        out[widest] = shapely.union(out[widest], missing)
    return out


def _same_crs(a: str, b: str) -> bool:
    from pyproj import CRS

    try:
        return CRS.from_user_input(a) == CRS.from_user_input(b)
    except Exception:
        return str(a) == str(b)


# --------------------------------------------------------------------------- files


def write_scene(scene, path: str | Path) -> Path:
    """Write a scene as binary glTF (``.glb``) atomically; ``scene.metadata`` goes into the scene's extras."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_bytes(scene.export(file_type="glb", include_normals=False))
    return path


VIEWER_JS = Path(__file__).resolve().parent / "viewer" / "viewer.min.js"


def write_viewer(glb: str | Path | bytes, path: str | Path, *, title: str = "streetlib city") -> Path:
    """One self-contained HTML page that shows a ``.glb`` with orbit controls, offline.

    The page inlines the scene (base64) and the viewer script (three.js with its GLTFLoader and
    OrbitControls, bundled once from the npm registry; ``streetlib/viewer/README.md``).
    """
    data = glb if isinstance(glb, bytes) else Path(glb).read_bytes()
    if not VIEWER_JS.is_file():
        raise StreetlibError(f"the viewer script is missing ({VIEWER_JS}); reinstall streetlib")
    script = VIEWER_JS.read_text(encoding="utf-8").replace("</script", "<\\/script")
    html = (
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<title>{title}</title><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
        "<style>html,body{margin:0;height:100%;overflow:hidden;background:#dfe6ee}canvas{display:block}"
        "#info{position:absolute;left:8px;bottom:6px;font:12px sans-serif;color:#333}</style></head><body>"
        "<div id=\"info\">drag: orbit, right-drag: pan, wheel: zoom. Streets: streetlib; "
        "OSM data (c) OpenStreetMap contributors, ODbL</div>"
        f"<script id=\"scene\" type=\"application/octet-stream\">{base64.b64encode(data).decode()}</script>"
        f"<script>{script}</script></body></html>\n"
    )
    path = Path(path)
    write_text_atomic(path, html)
    return path


def scene_metadata(path: str | Path) -> Mapping[str, Any]:
    """The georeference and counts stored in a ``.glb`` written by :func:`write_scene`."""
    import trimesh

    return trimesh.load(str(path), force="scene").metadata
