"""Overlapping windows blended into one raster."""

from __future__ import annotations

import numpy as np
import pytest

from streetlib.errors import StreetlibError
from streetlib.stitch import blend_weights, stitch, window_origins


def test_windows_cover_the_region_and_the_last_one_is_aligned_to_the_end():
    assert window_origins(256, 128, 32) == [0, 96, 128]
    assert window_origins(128, 128, 32) == [0]
    assert window_origins(320, 128, 32) == [0, 96, 192]
    with pytest.raises(StreetlibError, match="smaller than one window"):
        window_origins(100, 128, 32)
    with pytest.raises(StreetlibError, match="overlap_px"):
        window_origins(256, 128, 128)


def test_weights_are_one_inside_and_fall_towards_the_edges():
    w = blend_weights(64, 16)
    assert w.dtype == np.float32 and w.shape == (64, 64)
    assert (w[16:48, 16:48] == 1).all()
    assert 0 < w[0, 0] < w[0, 8] < w[0, 20] and w.min() > 0
    np.testing.assert_allclose(w, w[::-1, ::-1])


def test_windows_cut_from_one_raster_stitch_back_to_it_exactly():
    rng = np.random.default_rng(0)
    truth = rng.random((200, 300)).astype(np.float32)
    out = stitch(truth.shape, 64, 16, lambda r, c: truth[r : r + 64, c : c + 64])
    np.testing.assert_allclose(out, truth, rtol=1e-6)


def test_disagreeing_windows_crossfade_without_a_step():
    # left windows say 0, right windows say 1: the blend ramps smoothly across the overlap
    out = stitch((64, 112), 64, 16, lambda r, c: np.full((64, 64), float(c > 0)))
    row = out[32]
    assert row[0] == 0 and row[-1] == 1
    assert (np.diff(row) >= -1e-6).all() and np.abs(np.diff(row)).max() < 0.2
