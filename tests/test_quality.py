"""streetlib.quality: the validation score that chooses models, and the agreement between layouts."""

import numpy as np
import pytest
from synthesis_fixtures import make_dataset, make_tile

from streetlib.quality import set_score, street_agreement, validation_score
from streetlib.tileset import iter_tiles


class Copies:
    """A stand-in synthesizer whose layouts are a fixed function of the tile."""

    def __init__(self, draw):
        self.draw = draw

    def sample(self, tile, *, n, dropout=None, seed=0):
        return np.stack([self.draw(tile)] * n)


@pytest.fixture(scope="module")
def tiles(tmp_path_factory):
    return list(iter_tiles(make_dataset(tmp_path_factory.mktemp("tiny") / "data", n_train=2, n_test=10), "test"))


def test_a_model_that_draws_the_real_streets_scores_zero_and_others_do_not(tiles):
    perfect = validation_score(Copies(lambda t: t.streets), tiles)
    assert perfect["score"] == pytest.approx(0.0, abs=1e-12) and perfect["ks"] == pytest.approx(0.0, abs=1e-12)
    # another tile's streets: the same kind of grid, a different spacing
    shifted = validation_score(Copies(lambda t: make_tile(int(t.id[1:]) + 50).streets), tiles)
    dense = validation_score(Copies(lambda t: _grid(t.streets.shape, 4)), tiles)  # far denser than any real tile
    assert 0 < shifted["score"] < dense["score"]
    # the score of any subset of tiles (one area's, say) is the same measure on those rows
    assert set_score(shifted["real_rows"], shifted["synthesized_rows"]) == pytest.approx(shifted["score"])
    assert set_score(shifted["real_rows"][:5], shifted["real_rows"][:5]) == pytest.approx(0.0, abs=1e-12)
    # areas of unequal size weigh the same: the mean of each area's own score, not the pooled one
    areas = ["big"] * 7 + ["small"] * 3
    split = validation_score(Copies(lambda t: make_tile(int(t.id[1:]) + 50).streets), tiles, areas=areas)
    big = set_score(split["real_rows"][:7], split["synthesized_rows"][:7])
    small = set_score(split["real_rows"][7:], split["synthesized_rows"][7:])
    assert split["area_scores"] == pytest.approx({"big": big, "small": small})
    assert split["area_balanced_score"] == pytest.approx((big + small) / 2)
    assert perfect["water_share_of_streets"] == perfect["real_water_share_of_streets"]


def test_lone_strokes_count_as_tiles_without_a_junction(tiles):
    def lone_stroke(tile):
        out = np.zeros_like(tile.streets)
        out[len(out) // 2, 4:-4] = 255  # one street, no junction
        return out

    lone = validation_score(Copies(lone_stroke), tiles)
    grid = validation_score(Copies(lambda t: _grid(t.streets.shape, 16)), tiles)
    assert lone["junction_free_share"] == 1.0 and grid["junction_free_share"] == 0.0
    assert lone["real_junction_free_share"] == grid["real_junction_free_share"] < 1.0


def _grid(shape, spacing):
    out = np.zeros(shape, np.uint8)
    out[::spacing] = 255
    out[:, ::spacing] = 255
    return out


def test_street_agreement_tolerates_one_pixel_and_no_more():
    a = np.zeros((20, 20), np.uint8)
    a[10] = 255
    assert street_agreement(a, a) == 1.0
    assert street_agreement(a, np.roll(a, 1, axis=0)) == 1.0
    assert street_agreement(a, np.roll(a, 2, axis=0)) == 0.0
    half = a.copy()
    half[10, 10:] = 0  # half the street: 11 of a's pixels lie within 1 px of it, its 10 within a's
    assert street_agreement(a, half) == pytest.approx(10.5 / (20 + 10 - 10.5))
    assert np.isnan(street_agreement(np.zeros_like(a), np.zeros_like(a)))
