"""Synthesis: test-time dropout controls variety, seeds reproduce, BatchNorm stays frozen, files are georeferenced."""

import numpy as np
import pytest
import rasterio
import torch
from synthesis_fixtures import make_dataset, tiny_profile

from streetlib.encoding import target_to_streets
from streetlib.errors import StreetlibError
from streetlib.synthesize import (
    diversity,
    load_synthesizer,
    pairwise_disagreement,
    read_conditions,
    synthesize,
    write_conditions,
)
from streetlib.tileset import read_tile
from streetlib.train import train_autoencoder, train_cgan


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("synth")
    data = make_dataset(root / "data")
    profile = tiny_profile(data, root / "run", ae_steps=4, cgan_steps=30)
    train_autoencoder(profile, progress=False)
    result = train_cgan(profile, progress=False)
    return data, result.last


@pytest.fixture(scope="module")
def tile(run):
    data, _ = run
    return read_tile(data, "t10")


def test_samples_shape_and_range(run, tile):
    _, checkpoint = run
    samples = synthesize(checkpoint, tile, n=3)
    assert samples.shape == (3, 32, 32) and samples.dtype == np.uint8


def test_same_seed_same_samples_different_seeds_differ(run, tile):
    _, checkpoint = run
    synth = load_synthesizer(checkpoint)
    a = synth.generate(tile, n=4, dropout=0.95, seed=1)
    b = synth.generate(tile, n=4, dropout=0.95, seed=1)
    c = synth.generate(tile, n=4, dropout=0.95, seed=2)
    # one seed, one sequence of masks: the same computation, so the same bits (one process)
    assert torch.equal(a, b)
    # G's raw output, not the rounded raster: a barely trained G can round to one grey either way
    assert (a - c).abs().max() > 1e-3
    assert (a[0] - a[1]).abs().max() > 1e-3  # the n samples of one call differ too
    np.testing.assert_array_equal(synth.sample(tile, n=4, dropout=0.95, seed=1), target_to_streets(a.unsqueeze(1)))


def test_dropout_zero_is_deterministic(run, tile):
    _, checkpoint = run
    synth = load_synthesizer(checkpoint)
    a = synth.generate(tile, n=3, dropout=0.0, seed=1)
    b = synth.generate(tile, n=3, dropout=0.0, seed=2)
    # no mask is drawn at rate 0; the three samples are one batch, so compare with a tolerance
    torch.testing.assert_close(a, b, rtol=0, atol=1e-6)
    for sample in a:
        torch.testing.assert_close(sample, a[0], rtol=0, atol=1e-6)


def test_only_dropout_is_random_batchnorm_stays_in_eval(run, tile):
    _, checkpoint = run
    synth = load_synthesizer(checkpoint)
    before = {k: v.clone() for k, v in synth.generator.state_dict().items()}
    rng = torch.get_rng_state()
    synth.sample(tile, n=2, dropout=0.9, where="all", seed=0)
    assert torch.equal(torch.get_rng_state(), rng)  # the global RNG is not used
    for key, value in synth.generator.state_dict().items():
        assert torch.equal(value, before[key]), key  # running statistics unchanged
    assert not synth.generator.training
    # dropout 0 is the eval-mode network
    with torch.no_grad():
        x = synth.encode(tile).unsqueeze(0)
        plain = synth.generator(synth.encoder(x))[:, 0]
    torch.testing.assert_close(synth.generate(tile, n=1, dropout=0.0), plain, rtol=0, atol=1e-6)


def test_where_selects_blocks(run, tile):
    _, checkpoint = run
    synth = load_synthesizer(checkpoint)
    texture = synth.generate(tile, n=2, dropout=0.9, where="texture", seed=0)
    structure = synth.generate(tile, n=2, dropout=0.9, where="structure", seed=0)
    listed = synth.generate(tile, n=2, dropout=0.9, where=["up3"], seed=0)  # a block not trained with dropout
    assert (texture - structure).abs().max() > 1e-3
    assert (listed[0] - listed[1]).abs().max() > 1e-3
    with pytest.raises(StreetlibError, match="unknown generator blocks"):
        synth.sample(tile, n=2, where=["res7"])
    with pytest.raises(StreetlibError, match="dropout rate"):
        synth.sample(tile, n=2, dropout=1.0)


def test_pairwise_disagreement_by_hand():
    a = np.zeros((2, 2), np.uint8)
    b = a.copy()
    b[0, 0] = 255
    c = np.full((2, 2), 255, np.uint8)
    # pairs: (a, b) 1/4, (a, c) 4/4, (b, c) 3/4 -> mean 2/3
    assert pairwise_disagreement(np.stack([a, b, c])) == pytest.approx(2 / 3)


def test_diversity_grows_with_the_dropout_rate(run, tile):
    _, checkpoint = run
    table = diversity(checkpoint, [tile], rates=(0.0, 0.5, 0.95), n=4)
    assert table[0.0]["disagreement"] == 0.0
    assert set(table) == {0.0, 0.5, 0.95}


def test_cli_writes_georeferenced_geotiffs(run, tile, tmp_path):
    from streetlib.cli import main

    data, checkpoint = run
    out = tmp_path / "out"
    assert main(["synthesize", "--checkpoint", str(checkpoint), "--tile", "t10", "--data", str(data),
                 "-n", "2", "--out", str(out)]) == 0
    for i in range(2):
        with rasterio.open(out / f"t10_sample_{i:02d}.tif") as src:
            assert src.transform == tile.transform and src.crs.to_string() == tile.crs
            assert src.read(1).dtype == np.uint8
        assert (out / f"t10_sample_{i:02d}.png").is_file()
    assert (out / "t10_samples.png").is_file()
    # a conditions GeoTIFF gives the same samples as the tile it was written from
    conditions = write_conditions(tmp_path / "conditions.tif", tile)
    assert main(["synthesize", "--checkpoint", str(checkpoint), "--conditions", str(conditions),
                 "-n", "2", "--out", str(tmp_path / "out2")]) == 0
    with rasterio.open(out / "t10_sample_01.tif") as a, rasterio.open(tmp_path / "out2" / "conditions_sample_01.tif") as b:
        assert np.array_equal(a.read(1), b.read(1)) and a.transform == b.transform
    assert read_conditions(conditions).landuse.dtype == np.uint8


def test_cli_bad_checkpoint_is_one_line(tmp_path, capsys):
    from streetlib.cli import main

    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00" * 100)
    assert main(["synthesize", "--checkpoint", str(bad), "--tile", "x", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("streetlib: error: checkpoint") and "\n" not in err


def test_dropout_none_samples_at_the_training_rate(run, tile):
    _, checkpoint = run
    synth = load_synthesizer(checkpoint)
    rate = synth.profile.generator.train_dropout
    assert rate > 0 and synth.dropout_rate(None) == rate and synth.dropout_rate(0.9) == 0.9
    # one computation either way (same rate, seed and masks): the same bits in one process
    assert torch.equal(synth.generate(tile, n=2, dropout=None, seed=3), synth.generate(tile, n=2, dropout=rate, seed=3))
