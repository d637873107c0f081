"""How close a model's layouts come to the real ones on tiles it did not train on.

One home for what training (validation, :func:`validation_score`), the
benchmarks (``benchmarks/sample_quality.py``, ``benchmarks/condition_response.py``)
and the model card measure:

- :func:`raster_scores`: one street raster through the default extraction, then
  the paper's five statistics and the extras of :mod:`streetlib.metrics`;
- :func:`street_agreement`: how alike two layouts are (IoU with a tolerance), for the
  sample-to-sample variety;
- :func:`land_use_street_pixels`: street and land pixels per land-use class, so
  that a set of tiles gives street shares per class (on water, on parkland...);
- :func:`validation_score`: a model's layouts for a set of tiles against the
  tiles' real layouts, by distribution (Wasserstein-1 / σ and KS per metric),
  with the structure (largest connected piece, dead ends) and condition numbers
  the targets of docs/model.md name.

Lower scores are closer. Nothing here trains or changes a model.
"""

from __future__ import annotations

import math
import random
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np

from streetlib import legend
from streetlib.metrics import PAPER_METRICS

#: street pixels are those above this grey level (the extraction's threshold)
STREET_THRESHOLD = 127


def raster_scores(raster: np.ndarray, tile: Any, *, seed: int = 0, threshold: float = STREET_THRESHOLD) -> dict[str, float]:
    """The paper's five statistics and the extras of one street raster's extracted graph.

    Parameters
    ----------
    raster : uint8 (H, W), 0..255, street above ``threshold``
    tile : the tile it stands for (``transform``, ``crs``): gives metres and the area
    seed : seeds transportation convenience's vertex pairs

    Returns
    -------
    dict: :data:`streetlib.metrics.PAPER_METRICS`, the extras of
    :func:`streetlib.metrics.layout_extras`, ``street_pixel_share``, and ``explained_share``
    (:func:`streetlib.fidelity.raster_fidelity`: low where the raster has blobs no street
    stroke accounts for).
    """
    from streetlib.metrics import layout_extras, layout_metrics

    resolution_m = abs(tile.transform.a)
    area_km2 = raster.shape[0] * raster.shape[1] * resolution_m**2 / 1e6
    street = np.asarray(raster) > threshold
    G = raster_graph(raster, tile, threshold=threshold)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an empty tile's undefined metrics are NaN
        row = layout_metrics(G, seed=seed, area_km2=area_km2)
        row.update(layout_extras(G))
    row["street_pixel_share"] = float(street.mean())
    if G.number_of_edges():
        from streetlib.fidelity import raster_fidelity

        # blobs and smears are street pixels no stroke along the graph accounts for
        row["explained_share"] = raster_fidelity(raster, G, transform=tile.transform, threshold=threshold)["explained_share"]
    else:
        row["explained_share"] = math.nan
    return row


def raster_graph(raster: np.ndarray, tile: Any, *, threshold: float = STREET_THRESHOLD) -> Any:
    """The street graph of one raster by the default extraction, in ``tile``'s CRS and metres.

    Street everywhere is no layout (an untrained G draws it): it gives an empty graph, not an error.
    """
    import networkx as nx

    from streetlib.extract import extract_graph

    if (np.asarray(raster) > threshold).all():
        return nx.Graph(crs=tile.crs)
    return extract_graph(raster, transform=tile.transform, crs=tile.crs, threshold=threshold)


def street_agreement(first: np.ndarray, second: np.ndarray, *, tolerance_px: int = 1,
                     threshold: float = STREET_THRESHOLD) -> float:
    """IoU of two street rasters' street pixels, a pixel within ``tolerance_px`` of the other's counting as shared.

    How alike two layouts are, with a street drawn one pixel aside still the same street:
    shared = (pixels of the first within the tolerance of the second + the same the other way) / 2,
    IoU = shared / (|first| + |second| - shared).

    Parameters
    ----------
    first, second : uint8 (H, W), 0..255, street above ``threshold``
    tolerance_px : Chebyshev distance in pixels (a (2 t + 1)-square dilation)

    Returns
    -------
    float in [0, 1]: 1 for the same streets, 0 for streets nowhere near each other; NaN when
    neither raster has a street pixel.

    Examples
    --------
    >>> a = np.zeros((8, 8), np.uint8); a[3] = 255
    >>> b = np.zeros((8, 8), np.uint8); b[4] = 255
    >>> street_agreement(a, b), street_agreement(a, b, tolerance_px=0)
    (1.0, 0.0)
    """
    from scipy.ndimage import binary_dilation

    a, b = np.asarray(first) > threshold, np.asarray(second) > threshold
    if not (a.any() or b.any()):
        return math.nan
    square = np.ones((2 * tolerance_px + 1,) * 2, bool)
    shared = (np.count_nonzero(a & binary_dilation(b, square)) + np.count_nonzero(b & binary_dilation(a, square))) / 2
    return float(shared / (a.sum() + b.sum() - shared))


def land_use_street_pixels(raster: np.ndarray, landuse: np.ndarray, threshold: float = STREET_THRESHOLD) -> np.ndarray:
    """Per land-use code, (street pixels, all pixels) of one tile.

    Returns
    -------
    int64 array (N_CODES, 2); summed over tiles, column 0 / column 1 is the share of
    each class's land that is street.
    """
    codes = np.asarray(landuse).astype(np.int64).ravel()
    street = (np.asarray(raster) > threshold).ravel()
    n = len(legend.LAND_USE)
    return np.stack([np.bincount(codes[street], minlength=n)[:n], np.bincount(codes, minlength=n)[:n]], axis=1)


def condition_shares(counts: np.ndarray) -> dict[str, float]:
    """Street shares per land use from summed :func:`land_use_street_pixels` counts.

    Returns
    -------
    dict: ``street_share_<class>`` (share of that class's land that is street; NaN
    without such land) and ``water_share_of_streets`` (share of all street pixels that lie
    on water).
    """
    out: dict[str, float] = {}
    for code, name in legend.LAND_USE.items():
        street, land = counts[code]
        out[f"street_share_{name.replace('/', '_').replace(' ', '_')}"] = street / land if land else math.nan
    total = counts[:, 0].sum()
    out["water_share_of_streets"] = counts[legend.WATER, 0] / total if total else math.nan
    return out


@contextmanager
def _global_rng_kept() -> Iterator[None]:
    """Evaluation inside training must not move the RNGs training draws from (resume is exact)."""
    import torch

    state = (torch.get_rng_state(), np.random.get_state(), random.getstate())
    try:
        yield
    finally:
        torch.set_rng_state(state[0])
        np.random.set_state(state[1])
        random.setstate(state[2])


def validation_score(
    synth: Any,
    tiles: Sequence[Any],
    *,
    samples: int = 1,
    dropout: float | None = None,
    seed: int = 0,
    real_rows: Sequence[dict[str, float]] | None = None,
    areas: Sequence[str] | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """A model's layouts for ``tiles`` against their real layouts.

    Parameters
    ----------
    synth : a :class:`streetlib.synthesize.Synthesizer`
    tiles : :class:`streetlib.tileset.TileArrays` with real streets
    samples : layouts per tile (seeds ``seed + i``)
    dropout : test-time dropout; ``None``: the rate G was trained with
    real_rows : :func:`raster_scores` of the real tiles, if already computed (they do not
        change between evaluations)
    areas : each tile's area; adds ``area_scores`` (:func:`area_scores`) and
        ``area_balanced_score``, their mean, in which each area weighs the same however many tiles
        it has

    Returns
    -------
    dict: ``score`` (mean over the paper's five statistics of W1/σ; lower is closer),
    ``ks`` (mean KS statistic), per metric ``w1_<metric>``, ``ks_<metric>``,
    ``synthesized_mean_<metric>``; ``largest_piece_median`` (median share of a
    layout's street length in its largest connected piece) and ``dead_end_ratio``
    (synthesized over real mean dead-end share); ``junction_free_share`` and
    ``real_junction_free_share`` (:func:`junction_free_share`); ``explained_share`` (mean over the layouts, see
    :func:`raster_scores`); :func:`condition_shares` of the
    synthesized and (prefix ``real_``) the real set; ``real_rows`` and
    ``synthesized_rows`` (per layout).
    """
    from tqdm.auto import tqdm

    from streetlib.metrics import compare_sets

    with _global_rng_kept():
        if real_rows is None:
            real_rows = [raster_scores(t.streets, t, seed=seed + i) for i, t in enumerate(tiles)]
        rows: list[dict[str, float]] = []
        synth_counts = np.zeros((len(legend.LAND_USE), 2), np.int64)
        real_counts = np.zeros_like(synth_counts)
        for i, tile in enumerate(tqdm(tiles, desc="validation", unit="tile", disable=not progress, leave=False)):
            real_counts += land_use_street_pixels(tile.streets, tile.landuse)
            for raster in synth.sample(tile, n=samples, dropout=dropout, seed=seed + i):
                rows.append(raster_scores(raster, tile, seed=seed + i))
                synth_counts += land_use_street_pixels(raster, tile.landuse)
    with warnings.catch_warnings():
        # early in training G may draw nothing: its metrics are NaN, its distances NaN, not errors
        warnings.simplefilter("ignore")
        out = _summary(compare_sets(list(real_rows), rows), list(real_rows), rows, synth_counts, real_counts)
        if areas is not None:
            out["area_scores"] = area_scores(real_rows, rows, areas)
            out["area_balanced_score"] = float(np.nanmean(list(out["area_scores"].values())))
        return out


def junction_free_share(rows: Sequence[dict[str, float]]) -> float:
    """Share of layouts without a junction: no street, or only open strokes (connectivity index, the
    mean degree of the simplified graph, at most 1.05). A lone curve across a tile where the real one
    holds a small network is the failure it counts.

    >>> junction_free_share([{"connectivity_index": 1.0}, {"connectivity_index": 2.4},
    ...                      {"connectivity_index": float("nan")}, {"connectivity_index": 1.8}])
    0.5
    """
    ci = np.array([r.get("connectivity_index", math.nan) for r in rows], float)
    return float(np.mean(np.nan_to_num(ci, nan=0.0) <= 1.05)) if len(ci) else math.nan


def set_score(real_rows: Sequence[dict[str, float]], rows: Sequence[dict[str, float]]) -> float:
    """The validation score of layouts ``rows`` against ``real_rows`` (:func:`raster_scores` each):
    the mean over the paper's five statistics of the Wasserstein-1 distance over the real set's
    standard deviation. 0 is the real set itself; lower is closer."""
    from streetlib.metrics import compare_sets

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a set without streets has NaN metrics, not errors
        return _score_of(compare_sets(list(real_rows), list(rows)))


def area_scores(real_rows: Sequence[dict[str, float]], rows: Sequence[dict[str, float]],
                areas: Sequence[str]) -> dict[str, float]:
    """:func:`set_score` of each area's layouts against that area's real tiles, by area name.

    ``real_rows`` and ``areas`` hold one entry per tile; ``rows`` the same number of layouts of
    every tile, tile by tile (as :func:`validation_score` draws them). An area whose real tiles
    hold no street scores NaN (its real set has no spread to measure in).
    """
    per_tile = len(rows) // max(1, len(real_rows))
    out = {}
    for name in sorted(set(areas)):
        tiles = [i for i, area in enumerate(areas) if area == name]
        out[name] = set_score([real_rows[i] for i in tiles], [rows[i * per_tile + k] for i in tiles for k in range(per_tile)])
    return out


def _score_of(table) -> float:
    return float(np.nanmean(table.loc[list(PAPER_METRICS), "wasserstein_normalised"]))


def _summary(table, real_rows, rows, synth_counts, real_counts) -> dict[str, Any]:
    out: dict[str, Any] = {
        "score": _score_of(table),
        "ks": float(np.nanmean(table.loc[list(PAPER_METRICS), "ks_statistic"])),
    }
    for metric in PAPER_METRICS:
        out[f"w1_{metric}"] = float(table.loc[metric, "wasserstein_normalised"])
        out[f"ks_{metric}"] = float(table.loc[metric, "ks_statistic"])
        out[f"synthesized_mean_{metric}"] = float(table.loc[metric, "synthesized_mean"])
        out[f"real_mean_{metric}"] = float(table.loc[metric, "real_mean"])
    out["explained_share"] = float(np.nanmean([r["explained_share"] for r in rows])) if rows else math.nan
    pieces = [r["largest_component_length_share"] for r in rows]
    out["largest_piece_median"] = float(np.nanmedian(pieces)) if np.isfinite(pieces).any() else math.nan
    out["junction_free_share"] = junction_free_share(rows)
    out["real_junction_free_share"] = junction_free_share(real_rows)
    real_dead = np.nanmean([r["dead_end_share"] for r in real_rows])
    out["dead_end_ratio"] = float(np.nanmean([r["dead_end_share"] for r in rows]) / real_dead) if real_dead else math.nan
    out.update(condition_shares(synth_counts))
    out.update({f"real_{k}": v for k, v in condition_shares(real_counts).items()})
    out["real_rows"] = real_rows
    out["synthesized_rows"] = rows
    return out
