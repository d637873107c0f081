"""Packed datasets (streetlib.tileset.pack_dataset) and the device training script that reads them."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from synthesis_fixtures import make_dataset, tiny_profile

from streetlib.errors import StreetlibError
from streetlib.profile import profile_to_dict
from streetlib.tileset import TileDataset, load_manifest, pack_dataset, read_tile, tile_ids

ROOT = Path(__file__).resolve().parents[1]
#: what a lent accelerator machine lacks: the script must train without importing any of them
GEO = ("rasterio", "geopandas", "shapely", "pyproj", "pyogrio", "pandas", "affine", "osmnx", "pyrosm",
       "skimage", "cv2", "numba", "sknw", "matplotlib")


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("tiny") / "data")


def test_a_pack_reads_back_as_the_dataset_it_was_made_from(data, tmp_path):
    pack = pack_dataset(data, tmp_path / "tiny.npz", splits=("train",))
    manifest = load_manifest(pack)
    assert tile_ids(manifest) == tile_ids(load_manifest(data), "train")
    for tile_id in tile_ids(manifest):
        packed, original = read_tile(pack, tile_id), read_tile(data, tile_id)
        assert np.array_equal(packed.streets, original.streets) and np.array_equal(packed.landuse, original.landuse)
        assert packed.transform == original.transform and packed.crs == original.crs
        # elevation is a tilted plane here: bilinear between cell means gives it back inside the tile
        np.testing.assert_allclose(packed.elevation[2:-2, 2:-2], original.elevation[2:-2, 2:-2], atol=0.05)
        assert packed.population.sum() == pytest.approx(original.population.sum(), rel=0.02)
        assert packed.population.dtype == packed.elevation.dtype == np.float32
    item = TileDataset(pack, "train")[0]
    assert set(item) == {"streets", "landuse", "population", "elevation", "tile_id"}
    with pytest.raises(StreetlibError, match="no tile 't09'.*splits \\['train'\\]"):
        read_tile(pack, "t09")  # a test tile: not packed


def test_a_pack_refuses_what_it_cannot_hold(data, tmp_path):
    with pytest.raises(StreetlibError, match="must end in .npz"):
        pack_dataset(data, tmp_path / "tiny.zip")
    with pytest.raises(StreetlibError, match="coarse_px must divide"):
        pack_dataset(data, tmp_path / "tiny.npz", coarse_px=5)
    (tmp_path / "broken.npz").write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(StreetlibError, match="not a readable packed dataset"):
        load_manifest(tmp_path / "broken.npz")


def test_the_device_script_trains_from_a_pack_without_the_geo_libraries(data, tmp_path):
    from streetlib.train import load_checkpoint, train_autoencoder, train_cgan

    profile = tiny_profile(data, tmp_path / "start", ae_steps=4, cgan_steps=4)
    train_autoencoder(profile, progress=False)
    start = train_cgan(profile, progress=False).last
    bigger = profile.replace(
        generator=dataclasses.replace(profile.generator, latent_channels=2),
        discriminator=dataclasses.replace(profile.discriminator, scales=2),
        train_cgan=dataclasses.replace(profile.train_cgan, steps=24, feature_matching_weight=1.0, diversity_weight=1.0),
    )
    profile_path = tmp_path / "bigger.yaml"
    profile_path.write_text(yaml.safe_dump({k: v for k, v in profile_to_dict(bigger).items()}))
    pack = pack_dataset(data, tmp_path / "tiny.npz", splits=("train", "test"))
    blocker = tmp_path / "blocker"
    blocker.mkdir()
    (blocker / "sitecustomize.py").write_text(
        "import builtins\n_real = builtins.__import__\n"
        f"def _guard(name, *a, **k):\n    if name.split('.')[0] in {GEO!r} and (len(a) < 4 or not a[3]):\n"
        "        raise ImportError('no ' + name + ' on this machine')\n    return _real(name, *a, **k)\n"
        "builtins.__import__ = _guard\n")

    def device_script(run, *options):
        done = subprocess.run(
            [sys.executable, str(ROOT / "benchmarks" / "gpu_train.py"), "--pack", str(pack), "--profile",
             str(profile_path), "--run", str(run), "--device", "cpu", *options],
            env={"PYTHONPATH": f"{blocker}:{ROOT}", "PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "1"},
            capture_output=True, text=True, timeout=300,
        )
        assert done.returncode == 0, done.stderr[-2000:]

    run = tmp_path / "gpu"
    device_script(run, "--init-from", str(start), "--snapshot-every", "10")
    summary = json.loads((run / "cgan" / "gpu_run.json").read_text())
    assert summary["first_step"] == 4 and summary["last_step"] == 24 and summary["steps"] == 20
    payload = load_checkpoint(run / "cgan" / "last.pt")  # the CPU tools load what the device wrote
    assert payload["step"] == 24 and "latent.project.weight" in payload["models"]["generator"]
    assert (run / "cgan" / "snapshots" / "step_000020.pt").is_file()
    assert torch.isfinite(payload["models"]["generator"]["output.0.weight"]).all()
    scratch = tmp_path / "scratch"  # from step 0 on the start's encoder, as a new recipe's first device run
    device_script(scratch, "--autoencoder", str(start), "--steps", "6")
    assert json.loads((scratch / "cgan" / "gpu_run.json").read_text())["first_step"] == 0
    assert load_checkpoint(scratch / "cgan" / "last.pt")["step"] == 6
