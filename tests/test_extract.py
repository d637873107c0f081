"""Extraction on drawn streets with known answers, bad input, the CLI and the steps figure."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import cv2
import networkx as nx
import numpy as np
import pytest
import shapely
from rasterio.transform import from_origin

from streetlib.errors import StreetlibError
from streetlib.extract import (
    METHODS,
    binarize,
    build_pixel_graph,
    clean,
    extract_graph,
    extract_steps,
    merge_redundant_vertices,
    remove_corner_triangles,
    skeletonize,
)
from streetlib.rasterize import rasterize_streets

# a 1 km square at 5 m/px, top-left corner at (0, 1000): metres in, metres out
TRANSFORM = from_origin(0, 1000, 5, 5)
SIZE = 200


def draw(*lines, size: int = SIZE) -> np.ndarray:
    """Streets burned the project's way (3 px at 5 m/px)."""
    geoms = [g if isinstance(g, shapely.Geometry) else shapely.LineString(g) for g in lines]
    return rasterize_streets(geoms, TRANSFORM, (size, size))


def degrees(G: nx.Graph) -> dict[int, int]:
    counts: dict[int, int] = {}
    for _, d in G.degree():
        counts[d] = counts.get(d, 0) + 1
    return counts


def total_length(G: nx.Graph) -> float:
    return sum(d["length"] for *_, d in G.edges(data=True))


def extract(image, method="streetlib", **params):
    return extract_graph(image, transform=TRANSFORM, crs="EPSG:32635", method=method, **params)


# --------------------------------------------------------------------------- known shapes


@pytest.mark.parametrize("method", ["streetlib", "paper"])
def test_plus_is_one_four_way_junction_and_four_dead_ends(method):
    G = extract(draw([(200, 500), (800, 500)], [(500, 200), (500, 800)]), method)
    assert degrees(G) == {4: 1, 1: 4}
    assert total_length(G) == pytest.approx(1200, rel=0.05)
    (centre,) = [n for n, d in G.degree() if d == 4]
    assert (G.nodes[centre]["x"], G.nodes[centre]["y"]) == pytest.approx((500, 500), abs=5)


@pytest.mark.parametrize("method", ["streetlib", "paper"])
def test_t_junction(method):
    G = extract(draw([(200, 700), (800, 700)], [(500, 700), (500, 200)]), method)
    assert degrees(G) == {3: 1, 1: 3}
    assert total_length(G) == pytest.approx(1100, rel=0.05)


def test_three_by_three_grid():
    grid = [[(200, k), (800, k)] for k in (200, 500, 800)] + [[(k, 200), (k, 800)] for k in (200, 500, 800)]
    G = extract(draw(*grid))
    # the corners are bends (degree 2, merged away): 4 T junctions and one crossing
    assert degrees(G) == {3: 4, 4: 1}
    assert G.number_of_edges() == 8
    assert total_length(G) == pytest.approx(3600, rel=0.05)


def test_ring_is_one_node_with_a_loop():
    ring = shapely.Point(500, 500).buffer(250, quad_segs=64).exterior
    G = extract(draw(ring))
    assert G.number_of_nodes() == 1 and G.number_of_edges() == 1
    (u, v), = G.edges()
    assert u == v
    assert total_length(G) == pytest.approx(2 * math.pi * 250, rel=0.05)


def test_diagonal_line_length_and_the_paper_staircase():
    image = draw([(100, 100), (900, 700)])
    G = extract(image)
    assert degrees(G) == {1: 2}
    assert total_length(G) == pytest.approx(1000, rel=0.05)
    # the paper keeps the 4-connected staircase that its triangle rule leaves
    assert total_length(extract(image, "paper")) > 1.02 * total_length(G)


def test_curve_length():
    curve = shapely.LineString([(100 + 8 * t, 500 + 300 * np.sin(t / 25)) for t in range(101)])
    G = extract(draw(curve))
    assert degrees(G) == {1: 2}
    assert total_length(G) == pytest.approx(curve.length, rel=0.05)


def test_streets_touching_the_border():
    image = draw([(0, 500), (1000, 500)], [(500, 500), (500, 1000)])
    G = extract(image)
    assert degrees(G) == {3: 1, 1: 3}
    assert total_length(G) == pytest.approx(1500, rel=0.05)
    for n in (n for n, d in G.degree() if d == 1):  # the dead ends are on the border
        x, y = G.nodes[n]["x"], G.nodes[n]["y"]
        assert min(x, 1000 - x, y, 1000 - y) <= 5
    # OpenCV's thinning leaves the border unthinned: the paper's graph forks there
    paper = extract(image, "paper")
    assert degrees(paper)[1] > 3 and degrees(paper)[3] > 1


def test_a_stub_grazing_the_border_leaves_no_zero_length_street():
    # a 3 x 5 px blob on the left border thins to a 1 px stub whose two ends snap onto one border point
    image = np.zeros((64, 64), np.uint8)
    image[20:23, 0:5] = 255
    image[:, 40:43] = 255
    G = extract_graph(image)
    assert G.number_of_edges() == 1  # only the long street
    assert all(d["length"] > 0 for _, _, d in G.edges(data=True))


def test_two_parallel_streets_4_px_apart():
    image = draw([(200, 500), (800, 500)], [(200, 520), (800, 520)])
    G = extract(image)
    assert degrees(G) == {1: 4} and G.number_of_edges() == 2
    assert total_length(G) == pytest.approx(1200, rel=0.05)
    # the paper's dilation fuses doubled streets into one
    paper = extract(image, "paper")
    assert degrees(paper) == {1: 2} and paper.number_of_edges() == 1


def test_paper_splits_a_many_way_junction():
    image = draw([(200, 500), (800, 500)], [(500, 200), (500, 800)], [(250, 250), (750, 750)])
    paper = extract(image, "paper")
    # every junction pixel is a vertex: one 6-way junction becomes several
    assert sum(d >= 3 for _, d in paper.degree()) >= 3
    assert sum(d >= 3 for _, d in extract(image).degree()) < sum(d >= 3 for _, d in paper.degree())


def test_junctions_move_to_where_the_streets_meet():
    image = draw([(100, 500), (900, 500)], [(500, 500), (200, 900)])  # an oblique T at (500, 500)

    def offset(G):
        (j,) = [n for n, d in G.degree() if d == 3]
        return math.hypot(G.nodes[j]["x"] - 500, G.nodes[j]["y"] - 500)

    # the skeleton bends into the acute side; the streets' extensions meet on the crossing
    assert offset(extract(image)) < 6 < offset(extract(image, junction_shift_m=0))


# --------------------------------------------------------------------------- conventions


def test_graph_conventions_with_a_transform():
    G = extract(draw([(200, 500), (800, 500)], [(500, 200), (500, 800)]))
    assert G.graph["crs"] == "EPSG:32635"
    assert type(G) is nx.Graph
    for u, v, d in G.edges(data=True):
        assert isinstance(d["geometry"], shapely.LineString)
        assert d["length"] == pytest.approx(d["geometry"].length)
        first = shapely.Point(d["geometry"].coords[0])
        assert first.distance(shapely.Point(G.nodes[min(u, v)]["x"], G.nodes[min(u, v)]["y"])) < 1e-6
    for _, d in G.nodes(data=True):
        assert 0 <= d["x"] <= 1000 and 0 <= d["y"] <= 1000


def test_without_a_transform_5_m_per_pixel_from_the_top_left():
    image = draw([(200, 500), (800, 500)])
    G = extract_graph(image)
    assert G.graph["crs"] is None
    xs = [d["x"] for _, d in G.nodes(data=True)]
    ys = [d["y"] for _, d in G.nodes(data=True)]
    assert min(xs) == pytest.approx(200, abs=10) and max(xs) == pytest.approx(800, abs=10)
    assert ys == pytest.approx([-500, -500], abs=5)
    G2 = extract_graph(image, resolution_m=2.0)
    assert total_length(G2) == pytest.approx(total_length(G) * 2 / 5)


def test_input_is_not_modified():
    image = draw([(200, 500), (800, 500)])
    before = image.copy()
    steps = extract_steps(image, transform=TRANSFORM)
    assert np.array_equal(image, before)
    assert steps.binary is not image


def test_skeleton_equals_opencv_zhang_suen():
    # the compiled thinning looks only near the last rounds' deletions; OpenCV looks everywhere
    rng = np.random.default_rng(0)
    for k in range(120):
        shape = (int(rng.integers(1, 70)), int(rng.integers(1, 70)))
        if k % 3:
            noise = cv2.GaussianBlur(rng.random(shape).astype(np.float32), (0, 0), float(rng.uniform(0.5, 4)))
            blobs = (noise > np.quantile(noise, rng.uniform(0.0, 0.95))).astype(np.uint8) * 255
        else:
            blobs = (rng.random(shape) < rng.uniform(0.2, 0.9)).astype(np.uint8) * 255
        ours = skeletonize(blobs > 0)
        theirs = cv2.ximgproc.thinning(blobs, thinningType=cv2.ximgproc.THINNING_ZHANGSUEN) > 0
        assert np.array_equal(ours, theirs), shape


def test_steps_are_separately_usable():
    image = draw([(200, 500), (800, 500)], [(500, 200), (500, 800)])
    binary = binarize(image)
    assert binary.dtype == bool and binary.sum() == (image > 127).sum()
    cleaned = clean(binary, dilation_px=1)
    assert cleaned.sum() > binary.sum()
    pg = build_pixel_graph(skeletonize(cleaned))
    assert pg.vertex.any() and len(pg.edges) >= len(pg.rc) - 1
    assert len(remove_corner_triangles(pg).edges) <= len(pg.edges)
    steps = extract_steps(image, transform=TRANSFORM, method="paper")
    assert steps.skeleton.shape == image.shape
    assert len(steps.pixel_graph.vertex_graph().u) >= steps.graph.number_of_edges()


def test_merged_paths_follow_the_skeleton_and_hold_every_pixel_once():
    # the compiled chain walk: every skeleton pixel that is not a vertex lies on exactly one street,
    # whose path steps from pixel to adjacent pixel; rings (no vertex on them) are loops
    rng = np.random.default_rng(4)
    rings = 0
    for _ in range(40):
        n = int(rng.integers(10, 90))
        noise = cv2.GaussianBlur(rng.random((n, n)).astype(np.float32), (0, 0), float(rng.uniform(0.6, 3)))
        pg = remove_corner_triangles(build_pixel_graph(skeletonize(noise > np.quantile(noise, rng.uniform(0.2, 0.9)))))
        edges = merge_redundant_vertices(pg)
        inner = []
        for k in range(len(edges.u)):
            path = edges.coords[edges.ptr[k]:edges.ptr[k + 1]]
            assert np.abs(np.diff(path, axis=0)).max() <= 1
            inner.append(path[1:-1])
            rings += edges.u[k] == edges.v[k] and len(path) > 3
        nodes = {tuple(rc) for rc in edges.node_rc.astype(int).tolist()}
        listed = [tuple(rc) for rc in np.concatenate(inner).astype(int).tolist()]
        expected = {tuple(rc) for rc in pg.rc[pg.degree > 0].tolist()} - nodes
        assert len(listed) == len(set(listed)) and set(listed) - nodes == expected
    assert rings > 0


def test_clean_fills_small_holes_and_drops_specks():
    mask = np.zeros((40, 40), bool)
    mask[10:30, 10:30] = True
    mask[19:21, 19:21] = False  # a 4 px hole
    mask[35, 5] = True  # a speck
    out = clean(mask, dilation_px=0, min_hole_px=16, min_speck_px=16)
    assert out[19:21, 19:21].all() and not out[35, 5]
    assert clean(mask, dilation_px=0, min_hole_px=0, min_speck_px=0).sum() == mask.sum()



@pytest.mark.parametrize("side_px, loops", [(4, 0), (5, 1)])
def test_a_small_real_block_stays_a_loop_and_a_pinhole_does_not(side_px, loops):
    # a square block of 3 px streets with a street to the border: 20 m a side leaves a 1 px pinhole
    # (filled: strokes crossing at an angle leave such holes), 25 m a 4 px hole (a real block, kept)
    centre = np.zeros((40, 40), np.uint8)
    centre[10, 10:11 + side_px] = centre[10 + side_px, 10:11 + side_px] = 1
    centre[10:11 + side_px, 10] = centre[10:11 + side_px, 10 + side_px] = 1
    centre[10 + side_px // 2, 10 + side_px:] = 1
    image = cv2.dilate(centre, np.ones((3, 3), np.uint8)) * 255
    G = extract_graph(image)
    assert len(nx.cycle_basis(G)) == loops
    assert sorted(d for _, d in G.degree()) == ([1, 3] if loops else [1, 1])



def test_hole_filling_finds_exactly_the_small_enclosed_background_components():
    # the fast path labels only what a 3 x 3 closing fills; it must agree with labelling all background
    from scipy import ndimage

    rng = np.random.default_rng(3)
    for _ in range(100):
        streets = rng.random((int(rng.integers(5, 50)), int(rng.integers(5, 50)))) < rng.uniform(0.3, 0.9)
        labels, n = ndimage.label(~streets)  # 4-connected background
        area = np.bincount(labels.ravel(), minlength=n + 1)
        on_border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
        for min_hole_px in (2, 4, 9, 16):
            small = area < min_hole_px
            small[0] = False
            small[on_border] = False
            expected = streets | small[labels]
            assert np.array_equal(clean(streets, dilation_px=0, min_hole_px=min_hole_px, min_speck_px=0), expected)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((4, 4, 3), np.uint8),
        np.zeros(10, np.uint8),
        np.array([["a", "b"], ["c", "d"]]),
        np.zeros((4, 4), complex),
        np.array([[0.0, np.nan], [255.0, 0.0]]),
        np.array([[0.0, np.inf], [255.0, 0.0]]),
        np.full((8, 8), 255, np.uint8),
        np.array([[0.0, 0.2], [0.9, 1.0]]),  # 0..1 floats with the 0..255 threshold
    ],
)
def test_bad_images_raise_one_clear_error(bad):
    with pytest.raises(StreetlibError):
        extract_graph(bad)


def test_empty_images_give_empty_graphs():
    for image in (np.zeros((0, 7), np.uint8), np.zeros((30, 30), np.uint8), np.zeros((1, 1), bool)):
        G = extract_graph(image)
        assert G.number_of_nodes() == 0 and G.number_of_edges() == 0


def test_one_pixel_wide_images():
    column = np.r_[np.zeros(10), np.full(30, 255), np.zeros(10)]
    for image in (column.reshape(-1, 1), column.reshape(1, -1)):
        for method in METHODS:
            G = extract_graph(image, method=method)
            assert G.number_of_edges() == 1
            assert total_length(G) == pytest.approx(29 * 5, abs=15)


def test_other_dtypes():
    image = draw([(200, 500), (800, 500)])
    reference = extract(image)
    for variant in (image > 127, image.astype(np.float32), image.astype(np.int16)):
        assert degrees(extract(variant)) == degrees(reference)
        assert total_length(extract(variant)) == pytest.approx(total_length(reference))
    assert extract(image.astype(float) / 255, threshold=0.5).number_of_edges() == reference.number_of_edges()


def test_bad_parameters():
    image = draw([(200, 500), (800, 500)])
    with pytest.raises(StreetlibError, match="method"):
        extract_graph(image, method="sknw")
    with pytest.raises(StreetlibError, match="unknown extraction parameter"):
        extract_graph(image, spur_length=3)
    with pytest.raises(StreetlibError, match=">= 0"):
        extract_graph(image, min_spur_m=-1)
    with pytest.raises(StreetlibError):
        extract_graph(image, transform=TRANSFORM, resolution_m=5)
    with pytest.raises(StreetlibError, match="Affine"):
        extract_graph(image, transform=(0, 5, 0, 1000, 0, -5))  # a GDAL geotransform


def test_extraction_works_where_numba_cannot_cache(tmp_path):
    # a read-only install without a writable home gives numba no place for its cache; the compiled
    # loops are then compiled in every process instead of failing
    script = (
        "import numpy as np\n"
        "from streetlib.extract import extract_graph\n"
        "image = np.zeros((64, 64), np.uint8)\n"
        "image[31:34, :] = 255\n"
        "image[:, 31:34] = 255\n"
        "print(sorted(d for _, d in extract_graph(image).degree()))\n"
    )
    env = {**os.environ, "NUMBA_CACHE_LOCATOR_CLASSES": "IPythonCacheLocator"}  # applies to no file
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[1, 1, 1, 1, 4]"


# --------------------------------------------------------------------------- CLI and figure


def test_cli_png_and_geotiff(tmp_path, capsys):
    import rasterio

    from streetlib.cli import main
    from streetlib.graph import load_graph

    image = draw([(200, 500), (800, 500)], [(500, 200), (500, 800)])
    png = tmp_path / "streets.png"
    cv2.imwrite(str(png), image)
    assert main(["extract", str(png), "--out", str(tmp_path / "g.gpkg")]) == 0
    printed = capsys.readouterr().out
    assert "5 nodes, 1 intersections, 4 dead ends" in printed and "km" in printed
    assert load_graph(tmp_path / "g.gpkg").number_of_nodes() == 5

    tif = tmp_path / "streets.tif"
    profile = dict(driver="GTiff", width=SIZE, height=SIZE, count=1, dtype="uint8", crs="EPSG:32635", transform=TRANSFORM)
    with rasterio.open(tif, "w", **profile) as dst:
        dst.write(image, 1)
    assert main(["extract", str(tif), "--out", str(tmp_path / "g.graphml")]) == 0
    G = load_graph(tmp_path / "g.graphml")
    assert "32635" in G.graph["crs"]
    assert all(0 <= d["x"] <= 1000 for _, d in G.nodes(data=True))

    lonlat = tmp_path / "lonlat.tif"
    with rasterio.open(lonlat, "w", **{**profile, "crs": "EPSG:4326", "transform": from_origin(24, 60, 1e-4, 1e-4)}) as dst:
        dst.write(image, 1)
    assert main(["extract", str(lonlat), "--out", str(tmp_path / "x.gpkg")]) == 2
    assert "geographic" in capsys.readouterr().err
    assert main(["extract", str(tmp_path / "missing.png"), "--out", str(tmp_path / "x.gpkg")]) == 2


def test_extraction_figure():
    from streetlib.plot import plot_extraction_steps

    steps = extract_steps(draw([(200, 500), (800, 500)], [(500, 200), (500, 800)]), transform=TRANSFORM, method="paper")
    fig = plot_extraction_steps(steps, window=(60, 140, 60, 140))
    assert len(fig.axes) == 6
    assert [ax.get_title()[:3] for ax in fig.axes] == ["(a)", "(b)", "(c)", "(d)", "(e)", "(f)"]


def test_a_drawing_with_dark_streets_is_refused_in_one_line_and_read_with_invert(tmp_path, capsys):
    from streetlib.cli import main

    # a cross and a circle, 3 px strokes: white on black, and the same drawn black on white
    light = np.zeros((256, 256), np.uint8)
    cv2.line(light, (20, 128), (236, 128), 255, 3)
    cv2.line(light, (128, 20), (128, 236), 255, 3)
    cv2.circle(light, (128, 128), 70, 255, 3)
    for name, image in (("light.png", light), ("dark.png", 255 - light)):
        cv2.imwrite(str(tmp_path / name), image)
    assert main(["extract", str(tmp_path / "light.png"), "--out", str(tmp_path / "light.gpkg")]) == 0
    expected = capsys.readouterr().out.split(": ", 1)[1].split(" -> ")[0]
    assert "5 intersections, 4 dead ends" in expected
    assert main(["extract", str(tmp_path / "dark.png"), "--out", str(tmp_path / "dark.gpkg")]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "of the pixels are street" in error and "--invert" in error
    assert not (tmp_path / "dark.gpkg").exists()
    assert main(["extract", str(tmp_path / "dark.png"), "--invert", "--out", str(tmp_path / "dark.gpkg")]) == 0
    assert capsys.readouterr().out.split(": ", 1)[1].split(" -> ")[0] == expected
    assert main(["extract", str(tmp_path / "light.png"), "--invert", "--out", str(tmp_path / "x.gpkg")]) == 2
    assert "drop it" in capsys.readouterr().err
