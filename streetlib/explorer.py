"""Explore street layouts in Jupyter: choose a region on a map, design layouts, compare, export.

:func:`explore` returns an :class:`Explorer`, a widget app in the style of
``GeoDataFrame.explore``: an ipyleaflet map with no tile layer (it works offline) that holds
the region's land use, its real streets by OSM road class and each designed layout as layers
that switch on and off; beside it the controls (recipe area, bbox typed or drawn as a
rectangle, model, number of layouts, seed, dropout and where it applies, repair, the amount of
street for a model that takes it), a Design button, a progress bar, the paper's five statistics of the real streets and of each layout with
a small figure of them, and an Export button that writes what ``streetlib design`` writes.

The work runs off the widget thread (:meth:`Explorer.design` in a worker thread) so that the
map stays responsive, and each layout appears on the map as soon as it is extracted. Errors
show in the app as the CLI's one-line messages. Without a browser (papermill, tests) call
:meth:`Explorer.design` and :meth:`Explorer.export` directly: the widgets are ordinary objects.

All map data is reprojected to EPSG:4326 (the map's GeoJSON); the region's grid stays in the
recipe's metric CRS.
"""

from __future__ import annotations

import io
import math
import os
import threading
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import geopandas as gpd
import numpy as np
import pandas as pd

from streetlib.design import parse_bbox
from streetlib.errors import StreetlibError
from streetlib.plot import LAYOUT_COLOURS
from streetlib.sources.download import OFFLINE_ENV

#: the recipe the app opens with, resolved against the working directory and then the repository
DEFAULT_RECIPE = "data_recipes/sample.yaml"
#: the side of the region the app proposes for an area without a bbox of its own (m)
DEFAULT_REGION_SIDE_M = 2000.0
#: the area choice that reads the bbox from OpenStreetMap online (Overpass) instead of a recipe's files
ONLINE_AREA = "online: OpenStreetMap"
#: the shipped model, and the sample model ``make reproduce`` trains (offered when it exists)
SAMPLE_CHECKPOINT = "runs/sample/cgan/last.pt"
#: real streets by OSM highway class: (layer name, classes, colour, weight in px)
REAL_STREET_LAYERS = (
    ("real: primary roads", ("motorway", "trunk", "primary"), "#444444", 4),
    ("real: secondary and tertiary", ("secondary", "tertiary"), "#555555", 3),
    ("real: residential and other", None, "#777777", 1.5),
)
#: the paper's five statistics, as the table shows them
TABLE_COLUMNS = {
    "connectivity_index": ("t_ci", "{:.2f}"),
    "intersection_count": ("junctions", "{:.0f}"),
    "total_street_length_m": ("length km", "{:.2f}"),
    "transportation_convenience": ("g_tc", "{:.2f}"),
    "metric_reach_m": ("reach m", "{:.0f}"),
}


# --------------------------------------------------------------------------- map layers


def _geojson(frame: gpd.GeoDataFrame) -> dict[str, Any]:
    return frame.to_crs("EPSG:4326").__geo_interface__


def land_use_frame(conditions) -> gpd.GeoDataFrame:
    """The region's land-use raster as polygons, one per connected patch of one code.

    Parameters
    ----------
    conditions : :class:`streetlib.design.RegionConditions`

    Returns
    -------
    GeoDataFrame in ``conditions.crs`` with ``code``, ``land_use`` (its name) and ``colour``
    (the legend's), what the model reads, sea and land use implied by buildings included.
    """
    import rasterio.features
    import shapely.geometry

    from streetlib.legend import LAND_USE, LAND_USE_COLOURS

    shapes = rasterio.features.shapes(conditions.landuse, transform=conditions.transform)
    rows = [(int(code), shapely.geometry.shape(geometry)) for geometry, code in shapes]
    return gpd.GeoDataFrame(
        {"code": [c for c, _ in rows], "land_use": [LAND_USE.get(c, str(c)) for c, _ in rows],
         "colour": [LAND_USE_COLOURS.get(c, "#cccccc") for c, _ in rows]},
        geometry=[g for _, g in rows], crs=conditions.crs,
    )


def _land_use_layer(conditions):
    import ipyleaflet

    def style(feature):
        colour = feature["properties"]["colour"]
        return {"fillColor": colour, "color": colour, "weight": 0, "fillOpacity": 0.45}

    return ipyleaflet.GeoJSON(data=_geojson(land_use_frame(conditions)), style_callback=style, name="land use")


def _real_street_layers(conditions) -> list:
    import ipyleaflet

    lines = conditions.street_lines
    if lines is None or lines.empty:
        return []
    named = {c for _, classes, _, _ in REAL_STREET_LAYERS if classes for c in classes}
    layers = []
    for name, classes, colour, weight in REAL_STREET_LAYERS:
        chosen = lines[lines["highway"].isin(classes)] if classes else lines[~lines["highway"].isin(named)]
        if len(chosen):
            layers.append(ipyleaflet.GeoJSON(data=_geojson(chosen[["highway", "geometry"]]), name=name,
                                             style={"color": colour, "weight": weight, "opacity": 0.9}))
    return layers


def _layout_layer(layout, colour: str):
    import ipyleaflet

    from streetlib.graph import to_geodataframes

    _, edges = to_geodataframes(layout.graph)
    return ipyleaflet.GeoJSON(data=_geojson(edges[["road_class", "geometry"]]) if len(edges) else
                              {"type": "FeatureCollection", "features": []},
                              name=layout.name, style={"color": colour, "weight": 2.5, "opacity": 0.95})


def _region_layer(bbox: Sequence[float]):
    import ipyleaflet

    west, south, east, north = bbox
    return ipyleaflet.Rectangle(bounds=((south, west), (north, east)), color="#000000", weight=1, fill=False,
                                dash_array="4 4", name="region")


def _zoom_for(bbox: Sequence[float], width_px: int = 640) -> int:
    # web-mercator: the world is 256 * 2**zoom px wide; fit the bbox's width into the map
    span = max(bbox[2] - bbox[0], (bbox[3] - bbox[1]) / max(np.cos(np.radians((bbox[1] + bbox[3]) / 2)), 0.1))
    return int(np.clip(np.floor(np.log2(360.0 / max(span, 1e-6) * width_px / 256)), 1, 19))


def layout_map(conditions, layouts: Sequence = (), *, bbox: Sequence[float] | None = None):
    """An ipyleaflet map, with no tile layer, of a region's land use, real streets and layouts.

    Parameters
    ----------
    conditions : :class:`streetlib.design.RegionConditions`
    layouts : :class:`streetlib.design.Layout` objects, one layer each
    bbox : (west, south, east, north) in degrees to centre on (default: the conditions' extent)

    Returns
    -------
    ``ipyleaflet.Map`` with a layers control.
    """
    import ipyleaflet

    m = _blank_map(tuple(bbox) if bbox is not None else region_bbox(conditions))
    for layer in [_land_use_layer(conditions), *_real_street_layers(conditions),
                  *(_layout_layer(x, LAYOUT_COLOURS[k % len(LAYOUT_COLOURS)]) for k, x in enumerate(layouts))]:
        m.add(layer)
    m.add(ipyleaflet.LayersControl(position="topright"))
    return m


def _blank_map(bbox: Sequence[float], **options):
    """An ipyleaflet map centred on ``bbox`` with no layer at all: no basemap, so nothing is fetched."""
    import ipyleaflet

    return ipyleaflet.Map(center=((bbox[1] + bbox[3]) / 2, (bbox[0] + bbox[2]) / 2), zoom=_zoom_for(bbox), layers=(),
                          scroll_wheel_zoom=True, attribution_control=False, **options)


def region_bbox(conditions) -> tuple[float, float, float, float]:
    """The conditions' grid extent as (west, south, east, north) in degrees."""
    from rasterio.transform import array_bounds
    from rasterio.warp import transform_bounds

    south, west, north, east = array_bounds(*conditions.shape, conditions.transform)
    return tuple(float(v) for v in transform_bounds(conditions.crs, "EPSG:4326", west, south, east, north))


def area_bbox(recipe, area: str, side_m: float = DEFAULT_REGION_SIDE_M) -> tuple[float, float, float, float]:
    """The bbox the app proposes for a recipe area: the area's own bbox, else a square of
    ``side_m`` at the middle of what its OSM extract covers, cut to the extract."""
    from streetlib.sources.osm import extract_bounds, read_streets

    source = next(a for a in recipe.areas if a.name == area)
    if source.bbox is not None:
        return tuple(source.bbox)
    if not isinstance(source.osm, str):
        raise StreetlibError(f"area {area}: give a bbox (its OSM source is not a local file the app can read)")
    bounds = extract_bounds(source.osm)  # the file's header: no need to read it
    if bounds is None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bounds = read_streets(path=source.osm, highway_types=recipe.highway_types).total_bounds
    west, south, east, north = (float(v) for v in bounds)
    lon, lat = (west + east) / 2, (south + north) / 2
    half_lat = side_m / 2 / 111_320.0
    half_lon = half_lat / max(math.cos(math.radians(lat)), 0.1)
    return (round(max(west, lon - half_lon), 5), round(max(south, lat - half_lat), 5),
            round(min(east, lon + half_lon), 5), round(min(north, lat + half_lat), 5))


def statistics_table(table: pd.DataFrame) -> pd.DataFrame:
    """The paper's five statistics of ``table`` (rows: ``real`` and layouts) with short column names."""
    present = [c for c in TABLE_COLUMNS if c in table.columns]
    shown = table[present].copy()
    if "total_street_length_m" in shown:
        shown["total_street_length_m"] = shown["total_street_length_m"] / 1000
    return shown.rename(columns={c: TABLE_COLUMNS[c][0] for c in present})


def _resolve(path: str) -> Path | None:
    # notebooks run from notebooks/ or the repository root; the package sits in the repository
    for base in (Path.cwd(), Path(__file__).resolve().parents[1]):
        if (base / path).exists():
            return base / path
    return None


# --------------------------------------------------------------------------- the app


class Explorer:
    """The explore app: widgets, their handlers and what they computed (see the module docstring).

    Attributes after a design: ``conditions`` (:class:`streetlib.design.RegionConditions`),
    ``layouts`` (:class:`streetlib.design.Layout` list), ``table`` (DataFrame of every statistic,
    ``real`` first), ``map`` (the ipyleaflet map), ``widget`` (the whole app).
    """

    def __init__(self, recipe: str | Path = DEFAULT_RECIPE, *, area: str | None = None, bbox: Sequence[float] | str | None = None,
                 model: str | Path = "world", n: int = 2, seed: int = 0, dropout: float | None = None,
                 where: str = "all", repair: bool = True, street_share: float | None = None,
                 out_dir: str | Path = "designs/explore"):
        import ipyleaflet
        import ipywidgets as w

        from streetlib.recipe import load_recipe

        recipe_path = _resolve(str(recipe)) or Path(recipe)
        self.recipe = load_recipe(recipe_path)
        names = [a.name for a in self.recipe.areas]
        if os.environ.get(OFFLINE_ENV, "") in ("", "0"):
            names.append(ONLINE_AREA)
        if area is not None and area not in names:
            raise StreetlibError(f"recipe {recipe_path} has no area {area!r}; areas: {', '.join(names)}")
        self.conditions = None
        self.layouts: list = []
        self.table = pd.DataFrame()
        self._cache: dict[str, Any] = {}
        self._worker: threading.Thread | None = None
        self._layers: list = []

        area = area or names[0]
        if bbox is None and area == ONLINE_AREA:
            raise StreetlibError("the online area needs a bbox: explore(..., area=..., bbox='west,south,east,north')")
        bbox = parse_bbox(bbox) if bbox is not None else area_bbox(self.recipe, area)
        models = [("world (shipped)", "world")]
        sample = _resolve(SAMPLE_CHECKPOINT)
        if sample is not None:
            models.append(("sample (make reproduce)", str(sample)))
        models.append(("checkpoint file", "file"))
        chosen = str(model) if str(model) in {v for _, v in models} else "file"
        style = {"description_width": "6em"}
        self.area = w.Dropdown(options=names, value=area, description="area", style=style)
        self.bbox = w.Text(value=_bbox_text(bbox), description="bbox", style=style,
                           placeholder="west,south,east,north (or draw a rectangle)")
        self.model = w.Dropdown(options=models, value=chosen, description="model", style=style)
        self.checkpoint = w.Text(value="" if chosen != "file" else str(model), description="checkpoint", style=style,
                                 placeholder="runs/NAME/cgan/last.pt")
        self.n = w.IntSlider(value=n, min=1, max=len(LAYOUT_COLOURS), description="layouts", style=style)
        self.seed = w.IntText(value=seed, description="seed", style=style)
        self.trained_rate = w.Checkbox(value=dropout is None, description="dropout as trained", indent=False)
        self.dropout = w.FloatSlider(value=0.5 if dropout is None else dropout, min=0.0, max=0.95, step=0.05,
                                     description="dropout", disabled=dropout is None, style=style)
        self.where = w.Dropdown(options=["all", "structure", "texture"], value=where, description="applies to", style=style)
        # the amount of street, for a model trained with generator.street_share_input (the shipped one)
        self.amount_from_conditions = w.Checkbox(value=street_share is None, description="street amount from the conditions",
                                                 indent=False)
        self.street_share = w.FloatSlider(value=0.15 if street_share is None else street_share, min=0.02, max=0.4,
                                          step=0.01, description="street share", disabled=street_share is None, style=style)
        self.repair = w.Checkbox(value=repair, description="repair connectivity", indent=False)
        # no icons: Voila takes Font Awesome from a CDN, which an offline machine cannot reach
        self.design_button = w.Button(description="Design", button_style="primary")
        self.progress = w.IntProgress(value=0, min=0, max=1, description="", layout=w.Layout(width="12em"))
        self.status = w.HTML(value="")
        self.statistics = w.HTML(value="")
        self.figure = w.Image(format="png", layout=w.Layout(max_width="100%"))
        self.export_choice = w.Dropdown(options=[], description="layout", style=style)
        self.out_dir = w.Text(value=str(out_dir), description="out dir", style=style)
        self.export_button = w.Button(description="Export", disabled=True)

        self.map = _blank_map(bbox, layout=w.Layout(height="560px", width="100%"))
        self._region = _region_layer(bbox)
        self.map.add(self._region)
        self.draw = ipyleaflet.DrawControl(rectangle={"shapeOptions": {"color": "#000000", "weight": 1, "fillOpacity": 0}},
                                           polyline={}, polygon={}, circlemarker={}, marker={}, edit=False, remove=False)
        self.map.add(self.draw)
        self.map.add(ipyleaflet.LayersControl(position="topright"))

        self.area.observe(self._on_area, names="value")
        self.bbox.observe(self._on_bbox, names="value")
        self.trained_rate.observe(lambda change: setattr(self.dropout, "disabled", change["new"]), names="value")
        self.amount_from_conditions.observe(lambda change: setattr(self.street_share, "disabled", change["new"]),
                                            names="value")
        self.model.observe(lambda change: setattr(self.checkpoint, "disabled", change["new"] != "file"), names="value")
        self.checkpoint.disabled = chosen != "file"
        self.draw.on_draw(self._on_draw)
        self.design_button.on_click(lambda _: self.start())
        self.export_button.on_click(lambda _: self._safely(self.export))

        controls = w.VBox([
            w.HTML("<b>Region</b>"), self.area, self.bbox,
            w.HTML("<b>Model</b>"), self.model, self.checkpoint, self.n, self.seed,
            w.HBox([self.trained_rate, self.repair]), self.dropout, self.where,
            self.amount_from_conditions, self.street_share,
            w.HBox([self.design_button, self.progress]), self.status,
            w.HTML("<b>Statistics</b> (the paper's five; real: the region's OSM streets, extracted alike)"),
            self.statistics, self.figure,
            w.HTML("<b>Export</b> (what <code>streetlib design</code> writes)"),
            self.export_choice, self.out_dir, self.export_button,
        ], layout=w.Layout(width="34em"))
        self.widget = w.HBox([w.Box([self.map], layout=w.Layout(flex="1 1 auto")), controls],
                             layout=w.Layout(width="100%"))

    # ----------------------------------------------------------------- display

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self.widget)

    # ----------------------------------------------------------------- handlers

    def _on_area(self, change) -> None:
        if change["new"] == ONLINE_AREA:
            return  # any bbox: keep the one there is
        self._safely(lambda: setattr(self.bbox, "value", _bbox_text(area_bbox(self.recipe, change["new"]))))

    def _on_bbox(self, change) -> None:
        try:
            bbox = parse_bbox(change["new"])
        except StreetlibError:
            return  # half-typed; Design reports it
        # a new rectangle rather than new bounds: jupyter-leaflet does not redraw a moved one
        region = _region_layer(bbox)
        self.map.substitute(self._region, region)
        self._region = region

    def _on_draw(self, target, action, geo_json) -> None:
        if action != "created":
            return
        ring = np.asarray(geo_json["geometry"]["coordinates"][0], dtype=float)
        west, south = ring.min(axis=0)
        east, north = ring.max(axis=0)
        self.bbox.value = f"{west:.5f},{south:.5f},{east:.5f},{north:.5f}"
        self.draw.clear()

    def start(self) -> threading.Thread | None:
        """Design in a worker thread (what the Design button does); ``None`` while one is running."""
        if self._worker is not None and self._worker.is_alive():
            self.status.value = "still designing: wait for the layouts above to finish"
            return None
        self._worker = threading.Thread(target=self._safely, args=(self.design,), daemon=True)
        self._worker.start()
        return self._worker

    def _safely(self, action) -> None:
        self.design_button.disabled = True
        try:
            action()
        except StreetlibError as error:
            self.status.value = f"<span style='color:#b00'>error: {_html(str(error))}</span>"
        except Exception as error:  # noqa: BLE001 - the app shows one line, never a traceback
            self.status.value = f"<span style='color:#b00'>error: {type(error).__name__}: {_html(str(error))}</span>"
        finally:
            self.design_button.disabled = False

    # ----------------------------------------------------------------- work

    def _cached(self, key: str, make):
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def _say(self, text: str, done: int | None = None, total: int | None = None) -> None:
        self.status.value = _html(text)
        if total is not None:
            self.progress.max = total
        if done is not None:
            self.progress.value = done

    def design(self) -> list:
        """Read the region, design the layouts and show them (synchronously; Design runs it in a thread).

        Returns the :class:`streetlib.design.Layout` list, also kept as ``self.layouts``.
        """
        from streetlib.design import iter_layouts, online_region, real_summary, region_conditions
        from streetlib.synthesize import load_synthesizer

        bbox, area, n = parse_bbox(self.bbox.value), self.area.value, self.n.value
        model = self.checkpoint.value.strip() if self.model.value == "file" else self.model.value
        if not model:
            raise StreetlibError("choose a model, or give a checkpoint file (runs/NAME/cgan/last.pt)")
        total = 2 + n
        self._say("reading the region's conditions", 0, total)
        notes: list[str] = []
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            if area == ONLINE_AREA:
                conditions = self._cached(f"conditions {area} {bbox}", lambda: region_conditions(*online_region(bbox=bbox)))
            else:
                conditions = self._cached(f"conditions {area} {bbox}",
                                          lambda: region_conditions(self.recipe, bbox, area=area))
        notes += sorted({str(c.message).split(";")[0] for c in caught if issubclass(c.category, UserWarning)})
        self._say("loading the model", 1, total)
        synth = self._cached(f"model {model}", lambda: load_synthesizer(model))
        real = self._cached(f"real {area} {bbox}", lambda: real_summary(conditions))
        self.conditions, self.layouts = conditions, []
        self._show_region(conditions)
        # not Map.fit_bounds: it needs the kernel's event loop, and this runs in a worker thread
        self.map.center, self.map.zoom = ((bbox[1] + bbox[3]) / 2, (bbox[0] + bbox[2]) / 2), _zoom_for(bbox)
        self.table = pd.DataFrame([real], index=pd.Index(["real"], name="layout")) if real else pd.DataFrame()
        self._show_table()
        options = dict(n=n, dropout=None if self.trained_rate.value else self.dropout.value, where=self.where.value,
                       seed=self.seed.value, repair=self.repair.value, progress=False,
                       street_share=None if self.amount_from_conditions.value else self.street_share.value)
        designs = iter_layouts(synth, conditions, **options)
        for k in range(n):
            self._say(f"designing layout {k + 1} of {n}", 2 + k, total)
            layout = next(designs)
            self.layouts.append(layout)
            layer = _layout_layer(layout, LAYOUT_COLOURS[k % len(LAYOUT_COLOURS)])
            self.map.add(layer)
            self._layers.append(layer)
            self.table = pd.concat([self.table, pd.DataFrame([layout.summary], index=pd.Index([layout.name], name="layout"))])
            self._show_table()
        self.export_choice.options = [x.name for x in self.layouts]
        self.export_choice.value = self.layouts[0].name if self.layouts else None
        self.export_button.disabled = not self.layouts
        rows, cols = conditions.shape
        self._say(f"{n} layout{'s' if n > 1 else ''} for {cols * conditions.resolution_m / 1000:.1f} x "
                  f"{rows * conditions.resolution_m / 1000:.1f} km at {_bbox_text(bbox)}"
                  + "".join(f"; note: {x}" for x in notes), total, total)
        return self.layouts

    def _show_region(self, conditions) -> None:
        for layer in self._layers:
            if layer in self.map.layers:
                self.map.remove(layer)
        self._layers = [_land_use_layer(conditions), *_real_street_layers(conditions)]
        for layer in self._layers:
            self.map.add(layer)

    def _show_table(self) -> None:
        import matplotlib.pyplot as plt

        from streetlib.plot import plot_layout_statistics

        if self.table.empty:
            self.statistics.value, self.figure.value = "<i>no real streets in this region</i>", b""
            return
        shown = statistics_table(self.table)
        formats = {TABLE_COLUMNS[c][0]: TABLE_COLUMNS[c][1].format for c in TABLE_COLUMNS}
        self.statistics.value = shown.to_html(formatters=formats, na_rep="-", classes="streetlib-statistics", border=0)
        figure = plot_layout_statistics(self.table, colours=LAYOUT_COLOURS)
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", dpi=80, bbox_inches="tight")
        plt.close(figure)
        self.figure.value = buffer.getvalue()

    def export(self, name: str | None = None, out_dir: str | Path | None = None) -> list[Path]:
        """Write one layout (default: the one chosen in the app) as ``streetlib design`` does:
        its files, ``conditions/`` and ``metrics.csv`` (the layout and the real streets)."""
        from streetlib.design import save_conditions, write_layout, write_metrics

        if not self.layouts:
            raise StreetlibError("nothing to export yet: click Design first")
        name = name or self.export_choice.value or self.layouts[0].name
        chosen = next((x for x in self.layouts if x.name == name), None)
        if chosen is None:
            raise StreetlibError(f"no layout {name!r}; layouts: {', '.join(x.name for x in self.layouts)}")
        out = Path(out_dir or self.out_dir.value)
        written = save_conditions(out / "conditions", self.conditions) + write_layout(chosen, out)
        real = self.table.loc["real"].dropna().to_dict() if "real" in self.table.index else None
        write_metrics(out, [chosen], real)
        written.append(out / "metrics.csv")
        self.status.value = _html(f"wrote {name} to {out}/ ({len(written)} files)")
        return written


def _bbox_text(bbox: Sequence[float]) -> str:
    return ",".join(f"{v:g}" for v in bbox)


def _html(text: str) -> str:
    import html

    return html.escape(text)


def explore(recipe: str | Path = DEFAULT_RECIPE, **options) -> Explorer:
    """The explore app for a recipe's areas (see :class:`Explorer` for the options).

    Examples
    --------
    In a notebook cell, the last line displays the app::

        import streetlib
        streetlib.explore("data_recipes/sample.yaml", area="kouvola")
    """
    return Explorer(recipe, **options)
