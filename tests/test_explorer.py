"""The explore app (streetlib.explorer): its Python side without a browser, then the whole app in
headless Chromium under Voilà, and the lazy public API at the top of the package."""

from __future__ import annotations

import html
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
RECIPE = ROOT / "data_recipes" / "sample.yaml"
#: 1 km x 1 km of central Kouvola (inside pyrosm's bundled extract)
BBOX = "26.935,60.525,26.953,60.534"
OTHER_BBOX = "26.945,60.520,26.963,60.529"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def designed():
    from streetlib.explorer import explore

    app = explore(RECIPE, area="kouvola", bbox=BBOX, n=2, seed=0)
    app.design()
    return app


def _layout_layers(app):
    return [layer for layer in app.map.layers if layer.name.startswith("design_")]


def test_design_shows_the_region_the_real_streets_and_each_layout(designed):
    names = [layer.name for layer in designed.map.layers]
    assert "land use" in names and "region" in names
    assert any(name.startswith("real: ") for name in names)
    layers = _layout_layers(designed)
    assert [layer.name for layer in layers] == ["design_00", "design_01"]
    # each layout layer holds that layout's streets, in degrees inside the bbox (with the street width around it)
    west, south, east, north = (float(v) for v in BBOX.split(","))
    for layer, layout in zip(layers, designed.layouts):
        features = layer.data["features"]
        assert len(features) == layout.graph.number_of_edges() > 0
        xy = np.concatenate([np.asarray(f["geometry"]["coordinates"]) for f in features])
        assert west - 0.001 <= xy[:, 0].min() and xy[:, 0].max() <= east + 0.001
        assert south - 0.001 <= xy[:, 1].min() and xy[:, 1].max() <= north + 0.001
    assert list(designed.table.index) == ["real", "design_00", "design_01"]
    assert "junctions" in designed.statistics.value and "design_01" in designed.statistics.value
    assert designed.figure.value[:4] == b"\x89PNG"
    assert designed.status.value.startswith("2 layouts for 1.0 x 1.0 km at 26.935,60.525,26.953,60.534")
    assert designed.export_choice.options == ("design_00", "design_01")


def test_another_seed_gives_other_layouts_and_replaces_the_layers(designed):
    from streetlib.explorer import explore

    app = explore(RECIPE, area="kouvola", bbox=BBOX, n=1, seed=0)
    app.design()
    first = app.table.loc["design_00"].copy()
    raster = app.layouts[0].raster.copy()
    np.testing.assert_array_equal(raster, designed.layouts[0].raster)  # same seed, same layout
    app.seed.value = 5
    app.design()
    assert len(_layout_layers(app)) == 1  # the old layout's layer is gone
    assert np.mean((app.layouts[0].raster > 127) != (raster > 127)) > 0.005
    assert not app.table.loc["design_00"].equals(first)
    assert app.table.loc["real"].equals(designed.table.loc["real"])


def test_the_street_share_control_sets_how_much_street_the_shipped_model_draws(designed):
    from streetlib.explorer import explore

    app = explore(RECIPE, area="kouvola", bbox=BBOX, n=1, seed=0, street_share=0.05)
    assert not app.amount_from_conditions.value and not app.street_share.disabled
    app.design()
    sparse = np.mean(app.layouts[0].raster > 127)
    app.street_share.value = 0.3
    app.design()
    assert np.mean(app.layouts[0].raster > 127) > sparse + 0.1
    app.amount_from_conditions.value = True  # back to the conditions: the layout of the app without a share
    assert app.street_share.disabled
    app.design()
    np.testing.assert_array_equal(app.layouts[0].raster, designed.layouts[0].raster)


def test_a_drawn_rectangle_becomes_the_bbox():
    from streetlib.explorer import explore

    app = explore(RECIPE, area="kouvola", bbox=BBOX)
    ring = [[26.94, 60.52], [26.96, 60.52], [26.96, 60.53], [26.94, 60.53], [26.94, 60.52]]
    app._on_draw(app.draw, "created", {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]}})
    assert app.bbox.value == "26.94000,60.52000,26.96000,60.53000"
    assert [tuple(corner) for corner in app._region.bounds] == [(60.52, 26.94), (60.53, 26.96)]


@pytest.mark.parametrize("bbox, message", [
    ("26.9,60.5", "bbox must be four numbers"),
    ("26.97,60.52,26.93,60.54", "west < east"),
    ("26.9400,60.5250,26.9403,60.5252", "give a larger region"),
    ("26.00,60.00,26.02,60.01", "lies outside the data of area kouvola"),
])
def test_bad_input_is_one_line_in_the_app_and_the_button_comes_back(bbox, message):
    from streetlib.explorer import explore

    app = explore(RECIPE, area="kouvola", bbox=BBOX)
    app.bbox.value = bbox
    app.start().join(timeout=120)
    assert message in html.unescape(app.status.value) and "error" in app.status.value
    assert "\n" not in app.status.value and "Traceback" not in app.status.value
    assert not app.design_button.disabled and app.layouts == []


def test_a_missing_checkpoint_is_one_line():
    from streetlib.explorer import explore

    app = explore(RECIPE, area="kouvola", bbox=BBOX, model="runs/none/cgan/last.pt")
    app._safely(app.design)
    assert app.model.value == "file" and "runs/none/cgan/last.pt" in app.status.value
    assert "\n" not in app.status.value


def test_design_runs_off_the_widget_thread_and_refuses_a_second_start():
    from streetlib.explorer import explore

    app = explore(RECIPE, area="kouvola", bbox=BBOX, n=1)
    worker = app.start()
    assert worker is not None and app.start() is None and "still designing" in app.status.value
    worker.join(timeout=300)
    assert not worker.is_alive() and len(app.layouts) == 1 and app.progress.value == app.progress.max


def test_export_writes_what_design_writes_for_the_chosen_layout(designed, tmp_path):
    import pandas as pd

    from streetlib.graph import load_graph

    designed.export_choice.value = "design_01"
    written = designed.export(out_dir=tmp_path)
    names = {p.name for p in tmp_path.iterdir()}
    assert {"design_01.gpkg", "design_01.shp", "design_01.geojson", "design_01.tif", "design_01.png", "design_01.pdf",
            "metrics.csv", "conditions"} <= names
    assert "design_00.gpkg" not in names and all(p.exists() for p in written)
    G = load_graph(tmp_path / "design_01.gpkg")
    assert G.number_of_edges() == designed.layouts[1].graph.number_of_edges()
    table = pd.read_csv(tmp_path / "metrics.csv", index_col="layout")
    assert list(table.index) == ["real", "design_01"]
    assert table.at["design_01", "total_street_length_m"] == pytest.approx(
        designed.table.at["design_01", "total_street_length_m"], rel=1e-6)


def test_a_layout_explores_itself_on_a_map_without_tiles(designed):
    m = designed.layouts[0].explore()
    names = [layer.name for layer in m.layers]
    assert names[0] == "land use" and names[-1] == "design_00"
    assert not any(type(layer).__name__ == "TileLayer" for layer in m.layers)


def test_online_the_app_reads_any_bbox_from_openstreetmap(overpass, monkeypatch):
    from streetlib.explorer import ONLINE_AREA, explore

    monkeypatch.delenv("STREETLIB_OFFLINE", raising=False)
    app = explore(RECIPE, area=ONLINE_AREA, bbox="24.935,60.165,24.965,60.185", n=1)
    app.design()
    assert app.table.at["real", "total_street_length_m"] == pytest.approx(1110, rel=0.1)
    assert [layer.name for layer in app.map.layers if layer.name.startswith("real: ")] == ["real: residential and other"]
    monkeypatch.setenv("STREETLIB_OFFLINE", "1")
    assert ONLINE_AREA not in explore(RECIPE, area="kouvola", bbox=BBOX).area.options


# --------------------------------------------------------------------------- the public API


def test_import_streetlib_stays_light_and_lists_the_public_api():
    code = ("import sys, streetlib; heavy = [m for m in ('torch', 'geopandas', 'rasterio', 'ipyleaflet') if m in sys.modules];"
            "print(heavy); print(sorted(streetlib.__all__)); print(callable(streetlib.explore))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120).stdout
    heavy, names, explore_callable = out.splitlines()
    assert heavy == "[]"
    for name in ("explore", "region_conditions", "load_synthesizer", "iter_layouts", "design_region", "extract_graph",
                 "layout_metrics", "save_graph"):
        assert repr(name) in names
    assert explore_callable == "True"
    import streetlib

    assert all(name in streetlib.__doc__ for name in ("explore(", "iter_layouts(", "layout_metrics("))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        streetlib.nothing  # noqa: B018


# --------------------------------------------------------------------------- in a real browser


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _notebook_with(parameters: dict, path: Path) -> Path:
    import nbformat

    # what papermill does: the values in a cell right after the one tagged "parameters"
    nb = nbformat.read(ROOT / "notebooks" / "07_explore.ipynb", as_version=4)
    at = next(i for i, cell in enumerate(nb.cells) if "parameters" in cell.get("metadata", {}).get("tags", []))
    nb.cells.insert(at + 1, nbformat.v4.new_code_cell("\n".join(f"{k} = {v!r}" for k, v in parameters.items())))
    nbformat.write(nb, path)
    return path


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (Debian package chromium; .ci/run installs it)")
def test_the_app_designs_a_typed_bbox_in_headless_chromium(tmp_path):
    from PIL import Image
    from playwright.sync_api import sync_playwright

    notebook = _notebook_with({"recipe": str(RECIPE), "area": "kouvola", "bbox": BBOX, "n_layouts": 1,
                               "out_dir": str(tmp_path / "export"), "figures_dir": str(tmp_path / "figures")},
                              tmp_path / "07_explore.ipynb")
    port = _free_port()
    env = {**os.environ, "MPLBACKEND": "Agg", "JUPYTER_PLATFORM_DIRS": "1"}
    server = subprocess.Popen(
        [str(Path(sys.executable).parent / "voila"), str(notebook), "--no-browser", f"--port={port}", "--Voila.ip=127.0.0.1",
         "--VoilaConfiguration.file_allowlist=['.*']", "--MappingKernelManager.cull_idle_timeout=0"],
        cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=open(tmp_path / "voila.log", "w"),
    )
    external: list[str] = []
    try:
        url = f"http://127.0.0.1:{port}/"
        for _ in range(120):
            try:
                urllib.request.urlopen(url, timeout=2).close()  # noqa: S310 - loopback only
                break
            except OSError:
                time.sleep(0.5)
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1500, "height": 950})

            def offline(route):
                if route.request.url.startswith(("http://127.0.0.1", "ws://127.0.0.1", "data:", "blob:")):
                    return route.continue_()
                external.append(route.request.url)
                return route.abort()

            page.route("**/*", offline)
            page.goto(url, timeout=240_000)
            # the notebook designs once while Voilà renders it; the app is the last output
            page.wait_for_selector(".leaflet-container", timeout=240_000)
            page.wait_for_selector("table.streetlib-statistics", timeout=240_000)
            table = page.locator("table.streetlib-statistics").last
            before_table = table.inner_text()
            layout_paths = page.locator(".leaflet-overlay-pane path[stroke='#d62728']")
            before_paths = sorted(layout_paths.evaluate_all("ps => ps.map(p => p.getAttribute('d'))"))
            bbox = page.locator(".widget-text", has=page.locator("label", has_text="bbox")).last.locator("input")
            bbox.fill(OTHER_BBOX)
            bbox.press("Enter")
            page.get_by_role("button", name="Design").last.click()
            done = f"at {','.join(f'{float(v):g}' for v in OTHER_BBOX.split(','))}"  # the status line once it is done
            page.wait_for_selector(f"text={done}", timeout=180_000)
            page.wait_for_function(
                "before => { const t = [...document.querySelectorAll('table.streetlib-statistics')].pop();"
                " return t && t.innerText !== before; }", arg=before_table, timeout=30_000)
            page.wait_for_function(
                "before => { const d = [...document.querySelectorAll(\".leaflet-overlay-pane path[stroke='#d62728']\")]"
                ".map(p => p.getAttribute('d')).sort(); return d.length > 0 && JSON.stringify(d) !== before; }",
                arg=json.dumps(before_paths), timeout=60_000)
            page.wait_for_timeout(500)
            shot = tmp_path / "explore_app.png"
            page.locator(".leaflet-container").last.evaluate("m => m.closest('.widget-hbox').scrollIntoView()")
            page.locator(".leaflet-container").last.locator("xpath=ancestor::div[contains(@class,'widget-hbox')][1]") \
                .screenshot(path=str(shot))
            after_table = table.inner_text()
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=30)
    assert after_table != before_table and "design_00" in after_table
    pixels = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert pixels.std() > 20  # not blank: land use, streets, controls
    red = (np.abs(pixels - np.array([0xD6, 0x27, 0x28])).sum(axis=2) < 60).mean()
    assert red > 0.0005  # the designed layout's lines are drawn
    # offline: no map tiles and no code from elsewhere (Voila asks a CDN for the Font Awesome stylesheet only)
    assert all(u.endswith(".css") for u in external), external
    if os.environ.get("STREETLIB_SCREENSHOT"):
        shutil.copy(shot, os.environ["STREETLIB_SCREENSHOT"])


def test_jupyterlab_opens_paired_py_files_as_notebooks_with_the_widgets_installed():
    overrides = json.loads((ROOT / "configs" / "jupyterlab_overrides.json").read_text())
    assert overrides["@jupyterlab/docmanager-extension:plugin"]["defaultViewers"]["python"] == "Jupytext Notebook"
    extensions = Path(sys.prefix) / "share" / "jupyter" / "labextensions"
    for name in ("jupyterlab-jupytext", "jupyter-leaflet", "@jupyter-widgets/jupyterlab-manager"):
        assert (extensions / name / "package.json").is_file(), f"{name} is not installed in {sys.prefix}"
    lab = subprocess.run(["make", "-n", "lab"], cwd=ROOT, capture_output=True, text=True, timeout=60).stdout
    assert "jupyter lab" in lab and "07_explore.ipynb" in lab
