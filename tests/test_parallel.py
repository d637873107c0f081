"""Parallel builds: a process pool and a Dask cluster write exactly what a serial build writes."""

from __future__ import annotations

import filecmp

import numpy as np
import pytest

from streetlib import parallel
from streetlib.cli import main
from streetlib.dataset import build_dataset
from streetlib.errors import StreetlibError
from streetlib.recipe import load_recipe
from streetlib.tileset import BANDS, load_manifest, read_tile
from tests.conftest import REPO

SAMPLE = REPO / "data_recipes" / "sample.yaml"


@pytest.fixture(scope="module")
def serial_sample(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "dataset"
    build_dataset(load_recipe(SAMPLE), out, progress=False, workers=1)
    return out


def assert_same_dataset(a, b):
    """Same manifest, and every band of every tile the same array and the same bytes."""
    manifest_a, manifest_b = load_manifest(a), load_manifest(b)
    assert manifest_a == manifest_b
    for record in manifest_a["tiles"]:
        tile_a, tile_b = read_tile(a, record["id"], manifest_a), read_tile(b, record["id"], manifest_b)
        for band in BANDS:
            np.testing.assert_array_equal(getattr(tile_a, band), getattr(tile_b, band), err_msg=f"{record['id']} {band}")
            assert filecmp.cmp(a / record["files"][band], b / record["files"][band], shallow=False)
        assert tile_a.transform == tile_b.transform and tile_a.crs == tile_b.crs
    assert sorted(p.relative_to(a) for p in a.rglob("*")) == sorted(p.relative_to(b) for p in b.rglob("*"))


def test_default_build_on_all_cores_equals_the_serial_build(sample_dataset, serial_sample):
    # sample_dataset (conftest) is built with the defaults: all cores for the areas with enough tiles
    assert_same_dataset(serial_sample, sample_dataset)


def test_pool_build_of_a_small_recipe_equals_the_serial_build(tmp_path, tiny_osm_xml, monkeypatch):
    recipe_path = tmp_path / "r.yaml"
    recipe_path.write_text("name: tiny\ntile_size_px: 64\nareas: [{name: a, osm: tiny.osm}]\n")
    recipe = load_recipe(recipe_path)
    build_dataset(recipe, tmp_path / "serial", progress=False, workers=1)
    pools = []
    pool_map = parallel._pool_map
    monkeypatch.setattr(parallel, "_pool_map", lambda *args: pools.append(args[-1]) or pool_map(*args))
    build_dataset(recipe, tmp_path / "pool", progress=False, workers=2)
    assert pools == [2]  # two worker processes did the tiles, whatever the machine's cores
    assert_same_dataset(tmp_path / "serial", tmp_path / "pool")


@pytest.mark.slow
def test_dask_cluster_build_equals_the_serial_build(tmp_path, serial_sample):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        assert main(["data", "build", str(SAMPLE), "--out", str(tmp_path / "dask"), "--quiet",
                     "--scheduler", cluster.scheduler_address]) == 0
    assert_same_dataset(serial_sample, tmp_path / "dask")


def test_unreachable_scheduler_is_one_clear_error(tmp_path, tiny_osm_xml, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr(parallel, "DASK_CONNECT_TIMEOUT", "2s")
    recipe_path = tmp_path / "r.yaml"
    recipe_path.write_text("name: tiny\ntile_size_px: 64\nareas: [{name: a, osm: tiny.osm}]\n")
    with pytest.raises(StreetlibError, match=r"cannot connect to the Dask scheduler at tcp://127\.0\.0\.1:9"):
        build_dataset(load_recipe(recipe_path), tmp_path / "out", progress=False, scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "out" / "manifest.json").exists()


def test_worker_counts(monkeypatch):
    monkeypatch.setattr(parallel, "default_workers", lambda: 8)
    assert parallel.resolve_workers(None, 1000) == 8  # all cores
    assert parallel.resolve_workers(None, 40) == 2  # at least MIN_JOBS_PER_WORKER jobs each
    assert parallel.resolve_workers(None, 5) == 1  # a handful of tiles: serial
    assert parallel.resolve_workers(3, 5) == 3 and parallel.resolve_workers(3, 2) == 2
    with pytest.raises(StreetlibError, match="at least 1"):
        parallel.resolve_workers(0, 10)
    results = list(parallel.map_ordered(divmod, [7, 9, 11], shared=(100,), workers=2, progress=False))
    assert results == [divmod(100, 7), divmod(100, 9), divmod(100, 11)]


def test_workers_flag_is_validated(capsys):
    with pytest.raises(SystemExit):
        main(["data", "build", str(SAMPLE), "--out", "x", "--workers", "0"])
    assert "must be at least 1" in capsys.readouterr().err
