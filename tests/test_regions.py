"""Regions tile by tile: tile layout, local statistics, positional dropout masks."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from streetlib.errors import StreetlibError
from streetlib.nn.autoencoder import STREET_SHARE_SCALE, street_share_channels
from streetlib.regions import (
    allocate_street_share,
    cell_totals,
    cells_to_elements,
    local_moments,
    region_uniform,
    tile_windows,
    window_origins,
)


def test_windows_cover_the_region_and_the_last_one_is_aligned_to_the_end():
    assert window_origins(256, 128, 32) == [0, 96, 128]
    assert window_origins(128, 128, 32) == [0]
    assert window_origins(320, 128, 32) == [0, 96, 192]
    with pytest.raises(StreetlibError, match="smaller than one window"):
        window_origins(100, 128, 32)
    with pytest.raises(StreetlibError, match="overlap_px"):
        window_origins(256, 128, 128)


def test_tile_cores_partition_the_region_and_windows_add_a_clamped_halo():
    layout = tile_windows((96, 160), 64, 16)
    covered = torch.zeros(96, 160, dtype=torch.int64)
    for wr, wc, cr, cc in layout:
        covered[cr, cc] += 1
        assert wr.start == max(0, cr.start - 16) and wr.stop == min(96, cr.stop + 16)
        assert wc.start <= cc.start and cc.stop <= wc.stop <= 160
    assert (covered == 1).all() and len(layout) == 2 * 3


def test_local_moments_are_those_of_the_clamped_window_around_each_cell():
    torch.manual_seed(0)
    x = torch.randn(1, 2, 48, 80, dtype=torch.float64)
    sums, squares = cell_totals(x, 8)  # 6 x 10 cells
    mean, var = local_moments(sums, squares, 64, 4)
    for i, j in [(0, 0), (2, 5), (5, 9)]:
        r0, c0 = min(max(i - 1, 0), 6 - 4), min(max(j - 1, 0), 10 - 4)  # box of 4 cells, shifted inside
        window = x[..., r0 * 8 : (r0 + 4) * 8, c0 * 8 : (c0 + 4) * 8]
        torch.testing.assert_close(mean[..., i, j], window.mean((2, 3)))
        torch.testing.assert_close(var[..., i, j], window.var((2, 3), unbiased=False))
    # a window as large as the region: instance norm's own statistics everywhere
    mean, var = local_moments(sums, squares, 64, 10)
    torch.testing.assert_close(mean, x.mean((2, 3), keepdim=True).expand_as(mean))
    torch.testing.assert_close(var, x.var((2, 3), unbiased=False, keepdim=True).expand_as(var))


def test_cell_maps_interpolate_like_f_interpolate_and_crops_agree():
    torch.manual_seed(1)
    maps = torch.randn(1, 3, 5, 7, dtype=torch.float64)
    whole = F.interpolate(maps, scale_factor=4, mode="bilinear", align_corners=False)
    torch.testing.assert_close(cells_to_elements(maps, 4, (0, 0), (20, 28)), whole)
    torch.testing.assert_close(cells_to_elements(maps, 4, (6, 9), (8, 12)), whole[..., 6:14, 9:21])
    torch.testing.assert_close(cells_to_elements(maps, 1, (1, 2), (3, 3)), maps[..., 1:4, 2:5])


def test_region_dropout_masks_depend_on_region_position_only():
    shape = (1, 4, 16, 16)
    a = region_uniform(7, 2, shape, (0, 0))
    b = region_uniform(7, 2, shape, (8, 4))  # a window 8 rows down, 4 columns right
    torch.testing.assert_close(a[..., 8:, 4:], b[..., :8, :12])
    assert not torch.equal(a, region_uniform(8, 2, shape, (0, 0)))  # another seed
    assert not torch.equal(a, region_uniform(7, 3, shape, (0, 0)))  # another layer
    assert 0.45 < float((a >= 0.5).double().mean()) < 0.55


def test_a_region_share_is_spread_where_the_untold_layout_has_street_and_keeps_its_mean():
    streets = np.zeros((130, 96), np.uint8)
    streets[:, :16] = 255  # a dense strip on the left, nothing elsewhere; rows past 128 are padding
    before = streets.copy()
    shares = allocate_street_share(streets, 0.12, cell_px=8, window_cells=4, valid=(128, 96))
    assert shares.shape == (16, 12) and shares.dtype == np.float32
    assert np.array_equal(streets, before)
    assert shares[:, 0].min() > 0.12 > shares[:, -1].max() >= 0.0
    assert float(shares.mean()) == pytest.approx(0.12, abs=1e-6)
    # a layout without street leaves the share asked everywhere; a share that would pass 1 is held at 1
    assert np.all(allocate_street_share(np.zeros((64, 64), np.uint8), 0.2, cell_px=8, window_cells=2) == np.float32(0.2))
    assert allocate_street_share(streets, 0.9, cell_px=8, window_cells=4).max() == 1.0


def test_a_street_share_map_reaches_the_share_channels_cell_by_cell():
    like = torch.zeros(2, 16, 4, 4)
    shares = torch.linspace(0.0, 0.3, 16).reshape(1, 1, 4, 4)
    channels = street_share_channels(shares, like)
    assert channels.shape == (2, 2, 4, 4)
    assert torch.allclose(channels[1, 0], shares[0, 0] / STREET_SHARE_SCALE) and bool((channels[:, 1] == 1).all())
    for bad, message in ((torch.zeros(1, 1, 3, 4), "must be"), (torch.full((1, 1, 4, 4), 1.5), "0..1")):
        with pytest.raises(StreetlibError, match=message):
            street_share_channels(bad, like)
