"""The one condition encoding: bands, ranges, options, and the street <-> target mapping."""

import math

import numpy as np
import pytest
import torch

from streetlib.encoding import encode_conditions, slope, streets_to_target, target_to_streets
from streetlib.errors import StreetlibError
from streetlib.profile import Encoding


def bands(size=8):
    landuse = np.arange(size * size, dtype=np.uint8).reshape(size, size) % 10
    population = np.linspace(0, 100000, size * size, dtype=np.float32).reshape(size, size)
    elevation = np.linspace(0, 300, size * size, dtype=np.float32).reshape(size, size)
    return landuse, population, elevation


def test_default_is_the_papers_three_bands_in_documented_ranges():
    landuse, population, elevation = bands()
    x = encode_conditions(landuse, population, elevation)
    assert x.shape == (3, 8, 8) and x.dtype == torch.float32
    # band 2: land-use code / 9
    assert torch.allclose(x[2], torch.from_numpy(landuse).float() / 9)
    # band 1: log1p(population) / log1p(50 000), clipped to [0, 1]
    assert x[1, 0, 0] == 0 and x[1].max() == 1.0
    p = population[3, 3]
    assert x[1, 3, 3].item() == pytest.approx(min(1.0, math.log1p(p) / math.log1p(50000)), rel=1e-5)
    # band 0: elevation centred on the tile mean, / 100 m, clipped to [-1, 1]
    assert x[0].min() == -1.0 and x[0].max() == 1.0
    centre = (elevation[4, 0] - elevation.mean()) / 100
    assert x[0, 4, 0].item() == pytest.approx(centre, abs=1e-5)


def test_missing_dem_gives_a_zero_elevation_band():
    landuse, population, _ = bands()
    x = encode_conditions(landuse, population, np.zeros((8, 8), np.float32))
    assert torch.all(x[0] == 0)


def test_onehot_and_slope_option():
    landuse, population, _ = bands()
    yy, xx = np.mgrid[0:8, 0:8]
    plane = (0.5 * 5.0 * xx).astype(np.float32)  # rises 0.5 m per metre eastwards at 5 m/px
    enc = Encoding(landuse="onehot", terrain="elevation+slope", slope_scale=1.0)
    x = encode_conditions(landuse, population, plane, encoding=enc, resolution_m=5.0)
    assert x.shape == (enc.channels, 8, 8) == (13, 8, 8)
    assert torch.allclose(x[1], torch.full((8, 8), 0.5))  # slope 0.5 / scale 1
    onehot = x[3:]
    assert torch.all(onehot.sum(0) == 1)
    assert torch.equal(onehot.argmax(0), torch.from_numpy(landuse).long())


def test_slope_of_a_plane():
    yy, xx = torch.meshgrid(torch.arange(6.0), torch.arange(6.0), indexing="ij")
    z = 3.0 * xx + 4.0 * yy  # per pixel; at 1 m/px the gradient magnitude is 5
    assert torch.allclose(slope(z, 1.0), torch.full((6, 6), 5.0))


def test_batches_keep_leading_dimensions():
    landuse, population, elevation = (torch.from_numpy(np.stack([a, a])) for a in bands())
    x = encode_conditions(landuse, population, elevation)
    assert x.shape == (2, 3, 8, 8)
    assert torch.equal(x[0], encode_conditions(*bands()))


def test_mismatched_bands_fail():
    landuse, population, elevation = bands()
    with pytest.raises(ValueError, match="share one"):
        encode_conditions(landuse, population[:4], elevation)


def test_streets_round_trip_and_threshold():
    streets = np.array([[0, 255], [255, 0]], np.uint8)
    target = streets_to_target(streets)
    assert target.shape == (1, 2, 2)
    assert torch.equal(target, torch.tensor([[[-1.0, 1.0], [1.0, -1.0]]]))
    assert np.array_equal(target_to_streets(target), streets)
    # the extraction threshold 127 means "network output >= 0"
    out = target_to_streets(torch.tensor([[[-0.01, 0.0, 0.5, 2.0]]]))
    assert (out > 127).tolist() == [[False, True, True, True]] and out.dtype == np.uint8


def test_unmapped_other_land_is_unknown_not_open():
    from streetlib.encoding import unmapped
    from streetlib.profile import Encoding

    codes = np.zeros((96, 96), np.uint8)  # an extract without any land-use polygon
    codes[:, 48:] = 1  # ... except its right half, mapped residential
    codes[40:44, 70:74] = 0  # a small open lot inside the mapped half
    unknown = unmapped(torch.from_numpy(codes).long(), 0.3, 31).numpy()
    assert unknown[:, :20].all()  # deep in the unmapped half
    assert not unknown[40:44, 70:74].any()  # open land among mapped land stays "other"
    assert not unknown[:, 48:].any()  # mapped land is never unknown
    encoding = Encoding(landuse="onehot", unmapped_below=0.3, unmapped_window_px=31)
    x = encode_conditions(codes, np.zeros((96, 96), np.float32), np.zeros((96, 96), np.float32), encoding=encoding)
    landuse = x[-10:]
    assert torch.equal(landuse[:, :, :20].sum(0), torch.zeros(96, 20))  # all ten bands 0
    assert torch.equal(landuse[0, 40:44, 70:74], torch.ones(4, 4))  # "other"
    with pytest.raises(StreetlibError, match="needs landuse: onehot"):
        Encoding(unmapped_below=0.3)
