"""Every figure of streetlib: each ``plot_*`` returns a matplotlib Figure, each ``draw_*`` draws on an axis,
and :func:`save_figure` writes a figure as PNG and PDF."""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))

import matplotlib.pyplot as plt  # noqa: E402
import networkx as nx  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from streetlib import legend  # noqa: E402
from streetlib.atomic import atomic_path  # noqa: E402

if TYPE_CHECKING:
    import pandas as pd


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 150) -> list[Path]:
    """Write ``fig`` as PNG and PDF (same stem), each atomically; returns both paths."""
    path = Path(path)
    written = []
    for suffix in (".png", ".pdf"):
        target = path.with_suffix(suffix)
        with atomic_path(target) as tmp:
            fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
        written.append(target)
    return written


def land_use_legend_handles(codes: np.ndarray | None = None) -> list[Patch]:
    """Legend patches for the land-use codes present in ``codes`` (all codes by default)."""
    present = sorted(legend.LAND_USE) if codes is None else sorted(int(c) for c in np.unique(codes))
    return [
        Patch(facecolor=legend.LAND_USE_COLOURS[c], edgecolor="0.4", label=legend.LAND_USE[c])
        for c in present
        if c in legend.LAND_USE
    ]


def streets_over_land_use(streets: np.ndarray, landuse: np.ndarray) -> np.ndarray:
    """RGB image of a layout as the paper draws it: black streets over land-use colours.

    Parameters
    ----------
    streets : uint8 (H, W), 255 street (values > 127 count as street)
    landuse : uint8 (H, W) land-use codes

    Returns
    -------
    float32 (H, W, 3) in [0, 1]
    """
    rgb = legend.land_use_rgb(landuse).copy()
    rgb[np.asarray(streets) > 127] = 0.0
    return rgb


def plot_tiles(dataset: str | Path, *, n: int = 4, split: str = "all", tile_ids: list[str] | None = None) -> Figure:
    """A row per tile: streets over land-use colours, population density, elevation.

    Tiles are spread evenly over the manifest (or given by ``tile_ids``).
    """
    from streetlib.tileset import load_manifest, read_tile
    from streetlib.tileset import tile_ids as ids_of

    manifest = load_manifest(dataset)
    if tile_ids is None:
        available = ids_of(manifest, split)
        picks = np.linspace(0, len(available) - 1, num=min(n, len(available))).round().astype(int)
        tile_ids = [available[i] for i in dict.fromkeys(picks)]
    flags = {t["id"]: t["flags"] for t in manifest["tiles"]}
    splits = {t["id"]: t["split"] for t in manifest["tiles"]}
    fig, axes = plt.subplots(len(tile_ids), 3, figsize=(10, 3.3 * len(tile_ids)), squeeze=False)
    extent_m = manifest["tile_size_px"] * manifest["resolution_m"]
    for row, tile_id in zip(axes, tile_ids):
        tile = read_tile(dataset, tile_id, manifest)
        extent = (0, extent_m, 0, extent_m)
        row[0].imshow(streets_over_land_use(tile.streets, tile.landuse), extent=extent, interpolation="nearest")
        row[0].set_title(f"{tile_id} ({splits[tile_id]})\nstreets over land use", fontsize=9)
        image = row[1].imshow(tile.population, cmap="magma", extent=extent)
        fig.colorbar(image, ax=row[1], fraction=0.046, label="persons / km²")
        proxy = any(f.startswith("population:proxy") for f in flags[tile_id])
        row[1].set_title("population density" + (" (floor-area proxy)" if proxy else ""), fontsize=9)
        image = row[2].imshow(tile.elevation, cmap="terrain", extent=extent)
        fig.colorbar(image, ax=row[2], fraction=0.046, label="m")
        missing = any(f == "elevation:missing" for f in flags[tile_id])
        row[2].set_title("elevation" + (" (missing: constant)" if missing else ""), fontsize=9)
        for ax in row:
            ax.set_xlabel("x (m)", fontsize=8)
            ax.tick_params(labelsize=7)
    fig.legend(handles=land_use_legend_handles(), loc="lower center", ncol=5, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


#: the paper's colours in its statistical comparison figure
REAL_COLOUR = "tab:orange"
SYNTHESIZED_COLOUR = "tab:blue"
#: one colour per designed layout of a region (maps and figures), none of them the real streets' orange
LAYOUT_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#7f7f7f")


def plot_metric_distributions(
    real: pd.DataFrame | Iterable[Mapping[str, float]],
    synthesized: pd.DataFrame | Iterable[Mapping[str, float]],
    *,
    metrics: Sequence[str] | None = None,
    bins: int = 30,
    labels: tuple[str, str] = ("real", "synthesized"),
    ncols: int | None = None,
) -> Figure:
    """The paper's statistical comparison figure: one panel per metric, real vs synthesized.

    Source: paper "Statistical Evaluation", figure "Comparison between the
    street layouts output from the proposed method (blue) and the real-world
    ones (orange)". Each panel overlays the two normalised histograms (shared
    bins over both sets) with their means as dashed lines.

    Parameters
    ----------
    real, synthesized : DataFrame or iterable of dicts
        One row per layout, e.g. from :func:`streetlib.metrics.layout_metrics`.
    metrics : sequence of str, optional
        Columns to draw (default :data:`streetlib.metrics.PAPER_METRICS`).
    bins : int
        Histogram bins per panel.
    labels : (str, str)
        Legend entries for the real and the synthesized set.
    ncols : int, optional
        Panels per row (default: all in one row up to 5).

    Returns
    -------
    matplotlib.figure.Figure
        Axis labels carry the units of :data:`streetlib.metrics.METRIC_LABELS`;
        a panel with no finite value says so instead of drawing.
    """
    from streetlib.metrics import METRIC_LABELS, PAPER_METRICS, metric_table

    metrics = list(PAPER_METRICS if metrics is None else metrics)
    real_table, synth_table = metric_table(real), metric_table(synthesized)
    ncols = ncols or min(len(metrics), 5) or 1
    nrows = max(1, -(-len(metrics) // ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.2 * ncols, 2.8 * nrows), squeeze=False)
    for ax in axes.ravel()[len(metrics):]:
        ax.set_visible(False)
    for ax, name in zip(axes.ravel(), metrics):
        values = []
        for table in (real_table, synth_table):
            column = table[name] if name in table.columns else []
            x = np.asarray(column, dtype=np.float64)
            values.append(x[np.isfinite(x)])
        finite = np.concatenate(values)
        ax.set_xlabel(METRIC_LABELS.get(name, name))
        if finite.size == 0:
            ax.text(0.5, 0.5, "no finite values", ha="center", va="center", transform=ax.transAxes)
            continue
        lo, hi = finite.min(), finite.max()
        edges = np.linspace(lo, hi if hi > lo else lo + 1.0, bins + 1)
        for x, colour, label in zip(values, (REAL_COLOUR, SYNTHESIZED_COLOUR), labels):
            if x.size == 0:
                continue
            ax.hist(x, bins=edges, density=True, alpha=0.5, color=colour, label=f"{label} (n={x.size})")
            ax.axvline(x.mean(), color=colour, linestyle="--", linewidth=1)
        ax.set_ylabel("density")
    axes.ravel()[0].legend(fontsize="small", frameon=False)
    fig.tight_layout()
    return fig


def plot_layout_statistics(table: pd.DataFrame, *, metrics: Sequence[str] | None = None,
                           colours: Sequence[str] | None = None) -> Figure:
    """The paper's statistics of a few layouts of one region beside its real streets (a small figure).

    Parameters
    ----------
    table : one row per layout (index: layout names), ``real`` among them when known, as
        :func:`streetlib.design.write_metrics` returns
    metrics : columns to draw (default :data:`streetlib.metrics.PAPER_METRICS`)
    colours : one colour per designed layout, in row order (default :data:`LAYOUT_COLOURS`)

    Returns
    -------
    matplotlib.figure.Figure, one panel per metric: a dot per layout, the real value as a dashed
    line, so that a handful of samples reads at a glance where histograms would be empty.
    """
    from streetlib.metrics import METRIC_LABELS, PAPER_METRICS

    metrics = list(PAPER_METRICS if metrics is None else metrics)
    designs = [name for name in table.index if name != "real"]
    colours = list(colours or LAYOUT_COLOURS)
    fig, axes = plt.subplots(1, len(metrics), figsize=(1.9 * len(metrics), 2.2), squeeze=False)
    for ax, name in zip(axes.ravel(), metrics):
        ax.set_title(METRIC_LABELS.get(name, name).split(" $")[0].split(" (")[0], fontsize="small")
        ax.tick_params(labelsize="x-small")
        ax.set_xticks([])
        if "real" in table.index and np.isfinite(table.at["real", name]):
            ax.axhline(table.at["real", name], color=REAL_COLOUR, linestyle="--", linewidth=1.2, label="real")
        for k, design in enumerate(designs):
            value = table.at[design, name] if name in table.columns else np.nan
            if np.isfinite(value):
                ax.plot([k], [value], "o", color=colours[k % len(colours)], label=design)
        ax.set_xlim(-0.8, max(len(designs), 1) - 0.2)
        ax.set_ylim(0, 1.15 * max(ax.get_ylim()[1], 1e-9))  # from zero: every statistic is >= 0
    axes.ravel()[0].legend(fontsize="xx-small", frameon=False, loc="best")
    fig.tight_layout()
    return fig


#: line widths and colours of guessed road classes in design previews
ROAD_CLASS_STYLE = {
    "primary": ("#000000", 2.2),
    "secondary": ("#222222", 1.6),
    "tertiary": ("#333333", 1.1),
    "residential": ("#444444", 0.7),
}


def plot_design(raster: np.ndarray, G, landuse: np.ndarray, transform, *, title: str = "") -> Figure:
    """A designed layout: the raster over land-use colours (left) and its street graph (right).

    Parameters
    ----------
    raster : uint8 (H, W), > 127 street
    G : street graph in the raster's CRS; edges may carry ``road_class`` and ``repair``
    landuse : uint8 (H, W) land-use codes on the same grid
    transform : the grid's affine transform (for axes in CRS metres)
    """
    rows, cols = raster.shape
    west, north = transform.c, transform.f
    extent = (west, west + cols * transform.a, north + rows * transform.e, north)
    fig, axes = plt.subplots(1, 2, figsize=(12, 6 * rows / max(cols, 1) + 0.8), squeeze=False)
    left, right = axes[0]
    left.imshow(streets_over_land_use(raster, landuse), extent=extent, interpolation="nearest")
    left.set_title(f"{title} raster over land use", fontsize=9)
    right.imshow(legend.land_use_rgb(landuse), extent=extent, interpolation="nearest", alpha=0.6)
    for *_, data in G.edges(data=True):
        geometry = data.get("geometry")
        if geometry is None:
            continue
        xs, ys = geometry.xy
        colour, width = ROAD_CLASS_STYLE.get(data.get("road_class"), ("#444444", 0.7))
        if data.get("repair"):
            colour = "#d62728" if data.get("over_water") else "#9467bd"
        right.plot(xs, ys, color=colour, linewidth=width, solid_capstyle="round")
    right.set_title(f"{title} graph: {G.number_of_nodes()} vertices, {G.number_of_edges()} edges "
                    "(purple: repair links, red: over water)", fontsize=9)
    for ax in (left, right):
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_aspect("equal")
        ax.ticklabel_format(useOffset=False, style="plain")
        ax.tick_params(labelsize=7)
        ax.set_xlabel("x (m)", fontsize=8)
    fig.legend(handles=land_use_legend_handles(landuse), loc="lower center", ncol=6, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_extraction_steps(
    steps,
    *,
    image: np.ndarray | None = None,
    landuse: np.ndarray | None = None,
    window: tuple[int, int, int, int] | None = None,
    title: str = "",
) -> Figure:
    """The paper's extraction figure, panels (a)-(f), from :func:`streetlib.extract.extract_steps`.

    (a) the skeleton (streets black); (b) the paper's vertices in red; (c) the
    graph G_s joining adjacent vertices; (d) G_s after the corner triangles'
    longest edges are dropped; (e) the vertices left once redundant ones are
    merged away (and, for the default method, spurs pruned and junctions
    consolidated); (f) the final street graph, nodes coloured by degree
    (dead ends blue, intersections red). Titles give the counts.

    Parameters
    ----------
    steps : streetlib.extract.ExtractionSteps
    image : uint8 (H, W), optional: the input street image, drawn first (over
        land-use colours when ``landuse``, uint8 codes on the same grid, is given)
    window : (row0, row1, col0, col1) in pixels, optional: zoom on that part
    title : figure title

    Returns
    -------
    matplotlib Figure; every panel in pixel coordinates (row down).
    """
    from matplotlib.collections import LineCollection

    rows, cols = steps.skeleton.shape
    r0, r1, c0, c1 = window if window is not None else (0, rows, 0, cols)
    ncols = 3 if image is None else 4
    fig, axes = plt.subplots(2, ncols, figsize=(4 * ncols, 8.4), constrained_layout=True)
    axes = list(axes.ravel())
    if image is not None:
        axes[-1].set_axis_off()
        ax = axes.pop(0)
        shown = streets_over_land_use(image, landuse) if landuse is not None else image
        ax.imshow(shown, cmap=None if landuse is not None else "gray", interpolation="nearest")

    def base(ax, title, image=None):
        if image is not None:
            ax.imshow(~image, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
        ax.set_xlim(c0 - 0.5, c1 - 0.5)
        ax.set_ylim(r1 - 0.5, r0 - 0.5)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(title, fontsize=10)

    def polylines(ax, coords, ptr, color, lw=1.0):
        segments = [coords[ptr[k]:ptr[k + 1]][:, ::-1] for k in range(len(ptr) - 1)]
        ax.add_collection(LineCollection(segments, colors=color, linewidths=lw))

    if image is not None:
        base(fig.axes[0], "input street image")
    skeleton = steps.skeleton
    base(axes[0], f"(a) skeleton: {int(skeleton.sum())} px", skeleton)
    pg = steps.pixel_graph
    base(axes[1], f"(b) vertices (red): {int(pg.vertex.sum())}", skeleton)
    vertices = pg.rc[pg.vertex]
    axes[1].plot(vertices[:, 1], vertices[:, 0], "s", color="red", ms=2, mew=0)
    for ax, graph, name in ((axes[2], pg, "(c) graph $G_s$"), (axes[3], steps.triangles_removed, "(d) corner triangles removed")):
        gs = graph.vertex_graph()
        base(ax, f"{name}: {len(gs.u)} edges")
        polylines(ax, gs.coords, gs.ptr, "black", 0.8)
        ax.plot(gs.node_rc[:, 1], gs.node_rc[:, 0], "o", color="red", ms=1.5, mew=0)
    merged = steps.merged
    base(axes[4], f"(e) redundant vertices removed: {len(merged.node_rc)} vertices")
    polylines(axes[4], merged.coords, merged.ptr, "black", 0.8)
    axes[4].plot(merged.node_rc[:, 1], merged.node_rc[:, 0], "o", color="red", ms=2.5, mew=0)
    G = steps.graph
    base(axes[5], f"(f) street graph ({steps.method}): {G.number_of_nodes()} vertices, {G.number_of_edges()} edges")
    inverse = ~steps.transform
    segments = []
    for _, _, data in G.edges(data=True):
        xy = np.asarray(data["geometry"].coords)
        col, row = inverse * (xy[:, 0], xy[:, 1])
        segments.append(np.stack([np.asarray(col) - 0.5, np.asarray(row) - 0.5], axis=1))
    axes[5].add_collection(LineCollection(segments, colors="black", linewidths=1.0))
    if G.number_of_nodes():
        xy = np.array([(d["x"], d["y"]) for _, d in G.nodes(data=True)])
        col, row = inverse * (xy[:, 0], xy[:, 1])
        degree = np.array([d for _, d in G.degree()])
        colours = np.where(degree == 1, "tab:blue", np.where(degree >= 3, "red", "grey"))
        axes[5].scatter(np.asarray(col) - 0.5, np.asarray(row) - 0.5, c=colours, s=8, zorder=3)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def plot_reconstructions(inputs: Sequence[Mapping[str, Any]], outputs: Sequence[Mapping[str, Any]], ids: Sequence[str]):
    """Autoencoder inputs next to reconstructions: a row per tile, a pair of columns per band.

    ``inputs`` / ``outputs``: per tile {band name: (S, S) array} as
    :func:`streetlib.train.condition_views` gives them.
    """
    names = list(inputs[0])
    fig, axes = plt.subplots(len(inputs), 2 * len(names), figsize=(1.9 * 2 * len(names), 2.0 * len(inputs)), squeeze=False)
    for row, (vin, vout, tile_id) in enumerate(zip(inputs, outputs, ids)):
        for j, name in enumerate(names):
            lo, hi = (-1.0, 1.0) if name == "elevation" else (0.0, 1.0)
            for k, (view, label) in enumerate(((vin, "input"), (vout, "reconstruction"))):
                ax = axes[row, 2 * j + k]
                ax.imshow(view[name], vmin=lo, vmax=hi, cmap="viridis", interpolation="nearest")
                ax.set_xticks([])
                ax.set_yticks([])
                if row == 0:
                    ax.set_title(f"{name}\n{label}", fontsize=8)
        axes[row, 0].set_ylabel(tile_id, fontsize=7)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- training and samples


def plot_cgan_samples(real, plain, dropped, landuse, ids, *, rate: float, step: int) -> Figure:
    """The sample grid of cGAN training: per held-out tile, real (over land use and alone), G without
    and with dropout ``rate``, and G over land use. Arrays uint8 (n, H, W); ``landuse`` codes (n, H, W)."""
    columns = [
        ("real over land use", lambda i: streets_over_land_use(real[i], landuse[i])),
        ("real", lambda i: real[i]),
        ("G(F_s), no dropout", lambda i: plain[i]),
        (f"G(F_s), dropout {rate:g}", lambda i: dropped[i]),
        ("G over land use", lambda i: streets_over_land_use(plain[i], landuse[i])),
    ]
    n = len(ids)
    fig, axes = plt.subplots(n, len(columns), figsize=(2.2 * len(columns), 2.3 * n), squeeze=False)
    for i in range(n):
        for j, (title, draw) in enumerate(columns):
            ax = axes[i, j]
            image = draw(i)
            if image.ndim == 2:
                ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
            else:
                ax.imshow(image, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(title, fontsize=8)
        axes[i, 0].set_ylabel(ids[i], fontsize=6)
    fig.suptitle(f"cGAN, step {step}: held-out tiles", fontsize=9)
    fig.tight_layout()
    return fig


def plot_samples(samples: np.ndarray, landuse: np.ndarray | None = None, *, title: str = "", real: np.ndarray | None = None,
                 labels: Sequence[str] | None = None) -> Figure:
    """(real,) then each sample drawn over land-use colours (or grey when no land use); ``labels``
    names the samples (default "sample i")."""
    labels = list(labels) if labels is not None else [f"sample {i}" for i in range(len(samples))]
    panels = ([("real", real)] if real is not None else []) + list(zip(labels, samples))
    cols = min(len(panels), 5)
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.4 * cols, 2.5 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, (label, image) in zip(axes.ravel(), panels):
        if landuse is not None:
            ax.imshow(streets_over_land_use(image, landuse), interpolation="nearest")
        else:
            ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
        ax.set_title(label, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- 3D scenes


def draw_scene(ax, scene, *, elevation_deg: float = 38.0, azimuth_deg: float = -62.0, title: str = "") -> None:
    """Draw a :func:`streetlib.scene.build_scene` scene on a 3D axis (``projection="3d"``), vertex colours kept.

    A quick offline rendering for figures: layers are drawn in order (ground, water and
    parks, streets, buildings) and matplotlib sorts the buildings' faces by depth, which is
    right from above and can be off between close buildings; the viewer page of
    :func:`streetlib.scene.write_viewer` renders a scene properly.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    ax.computed_zorder = False
    lo, hi = None, None
    layers = ("ground", "water", "parks", *sorted(n for n in scene.geometry if n.startswith("streets_")), "buildings")
    for order, name in enumerate(layers):
        mesh = scene.geometry.get(name)
        if mesh is None or not len(mesh.faces):
            continue
        # glTF axes (x east, y up, z south) -> plot axes (east, north, up)
        v = mesh.vertices[:, [0, 2, 1]] * [1.0, -1.0, 1.0]
        colours = mesh.visual.vertex_colors[mesh.faces[:, 0]] / 255.0
        if name == "buildings":  # walls a shade darker than roofs: the boxes read as boxes
            colours = colours.copy()
            colours[np.arange(len(colours)) % 12 >= 2, :3] *= 0.78
        ax.add_collection3d(Poly3DCollection(v[mesh.faces], facecolors=colours, edgecolors="none", linewidths=0,
                                             zorder=order))
        lo = v.min(0) if lo is None else np.minimum(lo, v.min(0))
        hi = v.max(0) if hi is None else np.maximum(hi, v.max(0))
    if lo is not None:
        span = float(max(hi[0] - lo[0], hi[1] - lo[1]))
        ax.set_xlim(lo[0], lo[0] + span)
        ax.set_ylim(lo[1], lo[1] + span)
        ax.set_zlim(lo[2], lo[2] + span / 4)
        ax.set_box_aspect((1, 1, 1 / 4), zoom=1.25)
    ax.view_init(elev=elevation_deg, azim=azimuth_deg)
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=10)


def plot_scenes(scenes: Sequence[Any], titles: Sequence[str]) -> Figure:
    """Scenes side by side, rendered with :func:`draw_scene`."""
    fig = plt.figure(figsize=(6.5 * len(scenes), 6.0))
    for i, (scene, title) in enumerate(zip(scenes, titles)):
        draw_scene(fig.add_subplot(1, len(scenes), i + 1, projection="3d"), scene, title=title)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.95, wspace=0)
    return fig


# --------------------------------------------------------------------------- notebook figures


def plot_losses(table, columns: Sequence[str], *, title: str = "", logy: bool = True, smooth: int = 0):
    """Loss curves from a ``losses.csv`` table (``streetlib.train.read_losses``), one line per column.

    Rows where a column is NaN (e.g. ``heldout_l2`` off evaluation steps) are
    skipped for that column; ``smooth`` > 1 adds a running mean over that many rows.
    """

    fig, ax = plt.subplots(figsize=(6, 3.2))
    for name in columns:
        if name not in table.columns:
            continue
        rows = table[["step", name]].dropna()
        if rows.empty:
            continue
        smoothed = smooth > 1 and len(rows) >= 3 * smooth  # a sparse column (e.g. held-out) is drawn as is
        (line,) = ax.plot(rows["step"], rows[name], label=name, alpha=0.45 if smoothed else 1.0,
                          marker="o" if len(rows) < 20 else None, markersize=3)
        if smoothed:
            kernel = np.ones(smooth) / smooth
            ax.plot(rows["step"].to_numpy()[smooth - 1:], np.convolve(rows[name].to_numpy(), kernel, mode="valid"),
                    color=line.get_color(), label=f"{name} (mean of {smooth})")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel("step")
    ax.set_ylabel("loss")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize="small", frameon=False)
    fig.tight_layout()
    return fig


def plot_image_files(paths: Sequence[str | Path], titles: Sequence[str] | None = None, *, ncols: int = 1, width: float = 10.0):
    """Saved PNGs (e.g. the sample grids training writes) stacked into one figure."""

    paths = [Path(p) for p in paths]
    if not paths:
        fig, ax = plt.subplots(figsize=(4, 1))
        ax.text(0.5, 0.5, "no images", ha="center", va="center")
        ax.set_axis_off()
        return fig
    images = [plt.imread(p) for p in paths]
    ncols = max(1, min(ncols, len(images)))
    nrows = -(-len(images) // ncols)
    aspect = max(im.shape[0] / im.shape[1] for im in images)
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, width / ncols * aspect * nrows + 0.3 * nrows), squeeze=False)
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, image, title in zip(axes.ravel(), images, titles or [p.stem for p in paths]):
        ax.imshow(image, interpolation="antialiased")
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def plot_sample_rows(rows: Sequence[Mapping[str, Any]], *, max_samples: int = 5, titles: Sequence[str] | None = None,
                     per_line: int = 1) -> Figure:
    """A row per condition set: the real layout, then synthesized ones, all over land-use colours.

    Each row is a mapping with ``label`` (str), ``landuse`` (H, W codes),
    ``real`` ((H, W) uint8 or None) and ``samples`` ((n, H, W) uint8). Streets
    are black over the paper's land-use colours; ``titles`` names the sample
    columns (default "synthesized 1", ...). ``per_line`` condition sets share a
    line of the figure (for many tiles).
    """
    n = max(min(len(r["samples"]), max_samples) for r in rows)
    has_real = any(r.get("real") is not None for r in rows)
    group = n + int(has_real)
    lines = -(-len(rows) // per_line)
    cols = group * per_line
    fig, axes = plt.subplots(lines, cols, figsize=(2.3 * cols, 2.4 * lines + 0.5), squeeze=False)
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in axes[:, group * ((len(rows) - 1) % per_line + 1):][-1:].ravel():
        ax.set_axis_off()
    for i, row in enumerate(rows):
        line, first = divmod(i, per_line)
        first *= group
        panels = ([("real", row["real"])] if has_real else []) + [
            ((titles[j] if titles else f"synthesized {j + 1}"), s) for j, s in enumerate(row["samples"][:n])
        ]
        for j, (title, image) in enumerate(panels):
            ax = axes[line, first + j]
            if image is None:
                ax.set_axis_off()
                continue
            ax.imshow(streets_over_land_use(image, row["landuse"]), interpolation="nearest")
            if line == 0 or titles:
                ax.set_title(title, fontsize=8)
        axes[line, first].set_ylabel(row["label"], fontsize=7)
    codes = np.concatenate([r["landuse"].ravel() for r in rows])
    fig.legend(handles=land_use_legend_handles(codes), loc="lower center", ncol=6, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.06 if lines < 3 else 0.03, 1, 1))
    return fig


def draw_graph(ax, G, *, landuse=None, transform=None, by_component: bool = False, colour: str = "k",
               linewidth: float = 1.2, highlight: str | None = None) -> None:
    """Draw a street graph (CRS coordinates) on ``ax``, over land-use colours when given.

    ``by_component`` colours each connected component (largest black, others in
    distinct colours); ``highlight`` names a boolean edge attribute (e.g.
    ``"repair"``) drawn in red on top.
    """
    from matplotlib.collections import LineCollection


    if landuse is not None and transform is not None:
        rows, cols = landuse.shape
        extent = (transform.c, transform.c + cols * transform.a, transform.f + rows * transform.e, transform.f)
        ax.imshow(legend.land_use_rgb(landuse), extent=extent, interpolation="nearest", alpha=0.7)
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
    colours = {}
    if by_component and G.number_of_nodes():
        components = sorted(nx.connected_components(G), key=lambda c: -sum(
            float(d.get("length", 0.0)) for *_, d in G.subgraph(c).edges(data=True)))
        palette = plt.get_cmap("tab10")
        for i, component in enumerate(components):
            for node in component:
                colours[node] = "k" if i == 0 else palette((i - 1) % 10)
    normal, special, normal_c = [], [], []
    for u, v, d in G.edges(data=True):
        geometry = d.get("geometry")
        xy = np.asarray(geometry.coords) if geometry is not None else np.array(
            [[G.nodes[u]["x"], G.nodes[u]["y"]], [G.nodes[v]["x"], G.nodes[v]["y"]]])
        if highlight and d.get(highlight):
            special.append(xy)
        else:
            normal.append(xy)
            normal_c.append(colours.get(u, colour))
    if normal:
        ax.add_collection(LineCollection(normal, colors=normal_c, linewidths=linewidth))
    if special:
        ax.add_collection(LineCollection(special, colors="tab:red", linewidths=linewidth * 1.8))
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if landuse is None or transform is None:
        ax.autoscale_view()


def plot_validation_curves(curves: Mapping[str, pd.DataFrame], *, start: tuple[int, float, float] | None = None,
                           real_junctions: float | None = None, title: str = ""):
    """Several runs' validation score (left) and junctions per tile (right) against the step.

    Parameters
    ----------
    curves : run name -> DataFrame of its ``validation.csv`` (``streetlib.train.read_losses``)
    start : (step, score, junctions per tile) of the state the runs started from, drawn as a star
    real_junctions : the real tiles' junctions per tile, drawn as a line
    """
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.8))
    # past ten runs the default cycle repeats its colours; tab20 keeps every run its own
    palette = itertools.cycle(plt.get_cmap("tab20").colors if len(curves) > 10 else [None])
    for (name, table), colour in zip(curves.items(), palette):
        left.plot(table["step"], table["score"], "-o", ms=3, color=colour, label=name)
        right.plot(table["step"], table["synthesized_mean_intersection_count"], "-o", ms=3, color=colour, label=name)
    if start is not None:
        left.plot(start[0], start[1], "k*", ms=10, label=f"start: step {start[0]}")
        right.plot(start[0], start[2], "k*", ms=10)
    if real_junctions is not None:
        right.axhline(real_junctions, color="k", lw=0.8, ls="--", label="real")
    left.set_title("validation score (lower is closer)", fontsize=9)
    right.set_title("junctions per tile", fontsize=9)
    for ax in (left, right):
        ax.set_xlabel("step")
    if len(curves) > 4:  # a legend that long would hide the curves: one, beside both panels
        handles, labels = left.get_legend_handles_labels()
        extra = [(h, lab) for h, lab in zip(*right.get_legend_handles_labels()) if lab not in labels]
        fig.legend(handles + [h for h, _ in extra], labels + [lab for _, lab in extra], fontsize=7,
                   loc="center left", bbox_to_anchor=(1.0, 0.5))
    else:
        left.legend(fontsize=7)
        right.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_learning_curve(validation, losses, *, chosen_step: int | None = None, title: str = ""):
    """A cGAN run's learning curve: validation score and KS (left), W1/σ of each of the paper's
    five statistics (middle), both losses smoothed and the median largest-piece share (right),
    against the step.

    Parameters
    ----------
    validation : DataFrame of ``RUN/cgan/validation.csv`` (``streetlib.train.read_losses``)
    losses : DataFrame of ``RUN/cgan/losses.csv``
    chosen_step : the step of the checkpoint that was kept (shipped), marked beside the best score
    """
    import matplotlib.pyplot as plt

    from streetlib.metrics import PAPER_METRICS, PAPER_SYMBOLS

    fig, (left, middle, right) = plt.subplots(1, 3, figsize=(14, 3.8))
    left.plot(validation["step"], validation["score"], "k-o", ms=3, label="score (mean W1/σ)")
    left.plot(validation["step"], validation["ks"], "-s", color="tab:gray", ms=3, label="mean KS")
    best = validation.loc[validation["score"].idxmin()]
    left.axvline(best["step"], color="tab:red", lw=0.8, ls="--", label=f"best: step {int(best['step'])}")
    if chosen_step is not None and chosen_step != int(best["step"]):
        left.axvline(chosen_step, color="tab:blue", lw=0.8, ls=":", label=f"shipped: step {chosen_step}")
    left.set_xlabel("step")
    left.set_title("validation score (lower is closer)", fontsize=9)
    left.legend(fontsize=7)
    for metric in PAPER_METRICS:
        middle.plot(validation["step"], validation[f"w1_{metric}"], "-o", ms=2, label=PAPER_SYMBOLS[metric])
    middle.set_xlabel("step")
    middle.set_title("W1/σ per metric", fontsize=9)
    middle.legend(fontsize=7, ncol=2)
    window = max(1, len(losses) // 100)
    for column in ("loss_d", "loss_g"):
        right.plot(losses["step"], losses[column].rolling(window, min_periods=1).mean(), label=column)
    right.plot(validation["step"], validation["largest_piece_median"], "k--", lw=1, label="largest piece (median share)")
    right.set_xlabel("step")
    right.set_title("losses (smoothed) and connectedness", fontsize=9)
    right.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
