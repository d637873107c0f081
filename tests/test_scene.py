"""3D scenes: street ribbons without gaps, blocks and buildings by the rules, glTF that round-trips, a viewer."""

from __future__ import annotations

import base64
import shutil
import subprocess

import networkx as nx
import numpy as np
import pytest
import shapely
import trimesh
from rasterio.transform import from_origin

from streetlib import legend
from streetlib.design import RegionConditions, save_conditions
from streetlib.errors import StreetlibError
from streetlib.graph import graph_from_lines, save_graph
from streetlib.scene import (
    ROAD_WIDTHS_M,
    build_scene,
    building_footprints,
    city_blocks,
    street_surfaces,
    write_scene,
    write_viewer,
)

CRS = "EPSG:32635"
WEST, NORTH, RES = 500_000.0, 6_700_500.0, 5.0


def conditions(landuse: int = legend.RESIDENTIAL, density: float = 3000.0, size_px: int = 100, slope: float = 0.0):
    rows = cols = size_px
    x_m = np.arange(cols, dtype=np.float32)[None, :] * RES
    return RegionConditions(
        landuse=np.full((rows, cols), landuse, np.uint8), population=np.full((rows, cols), density, np.float32),
        elevation=np.repeat(10.0 + slope * x_m, rows, axis=0).astype(np.float32),
        transform=from_origin(WEST, NORTH, RES, RES), crs=CRS,
    )


def plus(arm_m: float = 200.0) -> nx.Graph:
    cx, cy = WEST + 250.0, NORTH - 250.0
    lines = [shapely.LineString([(cx - arm_m, cy), (cx + arm_m, cy)]), shapely.LineString([(cx, cy - arm_m), (cx, cy + arm_m)])]
    return graph_from_lines(lines, crs=CRS)


def grid(n_lines: int = 4, spacing_m: float = 100.0) -> nx.Graph:
    x0, y0 = WEST + 50.0, NORTH - 450.0
    span = (n_lines - 1) * spacing_m
    lines = [shapely.LineString([(x0 + i * spacing_m, y0), (x0 + i * spacing_m, y0 + span)]) for i in range(n_lines)]
    lines += [shapely.LineString([(x0, y0 + j * spacing_m), (x0 + span, y0 + j * spacing_m)]) for j in range(n_lines)]
    return graph_from_lines(lines, crs=CRS)


def test_a_plus_gives_four_ribbons_meeting_in_one_junction_without_holes():
    G = plus()
    assert G.number_of_edges() == 4 and sorted(d for _, d in G.degree()) == [1, 1, 1, 1, 4]
    surfaces = street_surfaces(G)
    street = surfaces["residential"]
    width = ROAD_WIDTHS_M["residential"]
    assert street.geom_type == "Polygon" and len(street.interiors) == 0
    # four 200 m arms of 7 m, whose ends overlap in the 7 x 7 m junction square
    assert street.area == pytest.approx(4 * 200 * width - width**2, rel=1e-9)
    scene = build_scene(G, conditions(), buildings=False)
    mesh = scene.geometry["streets_residential"]
    assert mesh.area == pytest.approx(street.area, rel=1e-6)  # the triangles cover it once: no gap, no overlap
    # draped: every street vertex sits just above the (flat) ground
    assert np.allclose(mesh.vertices[:, 1], 0.3, atol=1e-6)


def test_junctions_of_two_classes_belong_to_the_wider_street():
    G = plus()
    (u, v), *_ = [e for e in G.edges if G.nodes[e[0]]["y"] == G.nodes[e[1]]["y"]]
    for a, b in G.edges:
        if G.nodes[a]["y"] == G.nodes[b]["y"]:
            G.edges[a, b]["road_class"] = "primary"
    surfaces = street_surfaces(G)
    assert set(surfaces) == {"primary", "residential"}
    assert surfaces["primary"].intersection(surfaces["residential"]).area < 1e-6
    union = shapely.union_all(list(surfaces.values()))
    assert union.geom_type == "Polygon" and len(union.interiors) == 0


def test_a_closed_grid_gives_its_blocks():
    G = grid(n_lines=4, spacing_m=100.0)
    street = shapely.union_all(list(street_surfaces(G).values()))
    blocks = city_blocks(G, street)
    assert len(blocks) == 9  # 3 x 3 cells
    side = 100.0 - ROAD_WIDTHS_M["residential"]
    assert all(b.area == pytest.approx(side**2, rel=0.01) for b in blocks)
    # the region's border closes the land outside the grid into blocks too
    assert len(city_blocks(G, street, (WEST, NORTH - 500, WEST + 500, NORTH))) > 9


def test_buildings_follow_land_use_and_density():
    G = grid()
    street = shapely.union_all(list(street_surfaces(G).values()))
    blocks = city_blocks(G, street)
    _, sparse, _ = building_footprints(blocks, conditions(density=300.0))
    corners, dense, codes = building_footprints(blocks, conditions(density=12000.0))
    assert len(dense) > 9 and dense.mean() > 2 * sparse.mean()
    assert (codes == legend.RESIDENTIAL).all()
    # every building stands on its block, inside the street's setback
    footprints = shapely.polygons(corners)
    assert all(any(b.buffer(1e-6).contains(f) for b in blocks) for f in footprints)
    assert len(building_footprints(blocks, conditions(landuse=legend.PARKLAND))[0]) == 0
    assert len(building_footprints(blocks, conditions(landuse=legend.WATER))[0]) == 0


def test_the_scene_round_trips_with_its_bounds_and_georeference(tmp_path):
    scene = build_scene(grid(), conditions(slope=0.05))
    path = write_scene(scene, tmp_path / "city.glb")
    back = trimesh.load(path, force="scene")
    assert {"ground", "streets_residential", "buildings"} <= set(back.geometry)
    lo, hi = back.bounds
    # 500 m x 500 m: x east from the west edge, z south from the north edge, y up from the lowest ground
    np.testing.assert_allclose([lo[0], lo[2], hi[0], hi[2]], [0.0, 0.0, 500.0, 500.0], atol=1e-3)
    assert lo[1] == pytest.approx(0.0, abs=1e-3) and hi[1] > 0.05 * 500
    meta = back.metadata
    assert meta["crs"] == CRS and meta["units"] == "m"
    np.testing.assert_allclose(meta["origin"], [WEST, NORTH, 10.0])
    assert meta["buildings"] == len(back.geometry["buildings"].faces) // 12


def test_bad_input_is_one_clear_error():
    with pytest.raises(StreetlibError, match="no streets") as info:
        build_scene(nx.Graph(crs=CRS), conditions())
    assert "\n" not in str(info.value)
    G = plus()
    G.graph["crs"] = "EPSG:4326"
    with pytest.raises(StreetlibError, match="EPSG:4326 but the conditions are in EPSG:32635"):
        build_scene(G, conditions())


def test_cli_writes_a_scene_and_a_self_contained_viewer(tmp_path):
    from streetlib.cli import main

    save_graph(grid(), tmp_path / "layout.gpkg")
    save_conditions(tmp_path / "conditions", conditions())
    assert main(["scene", str(tmp_path / "layout.gpkg"), "--conditions", str(tmp_path / "conditions"),
                 "--out", str(tmp_path / "city.glb"), "--html", str(tmp_path / "city.html")]) == 0
    html = (tmp_path / "city.html").read_text()
    assert base64.b64encode((tmp_path / "city.glb").read_bytes()).decode() in html
    assert "http://" not in html.split("<script", 1)[0] and "<script src" not in html  # nothing fetched
    assert main(["scene", str(tmp_path / "layout.gpkg"), "--conditions", str(tmp_path / "conditions"),
                 "--out", str(tmp_path / "city.obj")]) == 2


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (Debian package chromium; .ci/run installs it)")
def test_the_viewer_shows_the_scene_in_headless_chromium(tmp_path):
    from PIL import Image

    page = write_viewer(write_scene(build_scene(grid(), conditions(slope=0.05)), tmp_path / "city.glb"),
                        tmp_path / "city.html")
    shot = tmp_path / "shot.png"
    subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}", "--window-size=800,600",
         "--virtual-time-budget=10000", f"--screenshot={shot}", page.as_uri()],
        check=True, capture_output=True, timeout=120,
    )
    pixels = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    background = np.array([0xDF, 0xE6, 0xEE])
    drawn = np.abs(pixels - background).sum(axis=2) > 30
    assert drawn.mean() > 0.05  # not a blank canvas: ground, streets and buildings cover part of the view
    # dark street grey and building colours are both there
    assert (np.abs(pixels - np.array([70, 70, 75])).sum(axis=2) < 60).mean() > 0.001
