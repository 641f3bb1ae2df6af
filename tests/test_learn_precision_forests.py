"""The adapter from the scan corpus's forests (occlusion.py's row) to Fig. 5's vector."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.learn import occlusion as oc
from rstar_exec.learn import precision as pr
from rstar_exec.learn.forest import FeatureConditional, FlatTree, fit_conditional
from rstar_exec.learn.reconstruct import gibbs_reconstruct

PITCH = pr.FOREST_COLUMNS.index("pitch_mean_deg")
ROLL = pr.FOREST_COLUMNS.index("roll_mean_deg")


def _stump(cell: int, column: int, threshold: float) -> FeatureConditional:
    """A one-split forest of ``cell``: bin 0 of 2 if column <= threshold, else bin 1."""
    hist = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    tree = FlatTree(
        np.array([column, -1, -1]),
        np.array([threshold, 0.0, 0.0]),
        np.array([1, -1, -1]),
        np.array([2, -1, -1]),
        hist,
    )
    return FeatureConditional(cell, np.array([0.0, 0.5, 1.0]), (tree,))


def _vector(dem: np.ndarray, pitch: float, roll: float) -> np.ndarray:
    """A Fig. 5 forest vector: the DEM, then body features with only pitch and roll set."""
    v = np.full(len(pr.FOREST_COLUMNS), 7.0)  # every other body feature: far off any split
    v[: pr.N_DEM] = dem
    v[PITCH], v[ROLL] = pitch, roll
    return v


def test_the_pitch_and_roll_columns_are_renumbered_by_hand() -> None:
    # occlusion's row: 360 cells, 360 pitch, 361 roll; here pitch_mean_deg and roll_mean_deg
    assert (PITCH, ROLL) == (360, 362)
    out = pr.forests_over_columns(
        {3: _stump(3, 360, 2.0), 4: _stump(4, 361, -1.0), 5: _stump(5, 17, 0.1)}
    )
    assert [int(out[c].trees[0].feature[0]) for c in (3, 4, 5)] == [360, 362, 17]
    assert [out[c].trees[0].feature[1:].tolist() for c in (3, 4, 5)] == [[-1, -1]] * 3
    dem = np.zeros(pr.N_DEM)
    dem[17] = 0.3
    dem[3] = dem[4] = dem[5] = np.nan
    # pitch 1.5° <= 2: bin 0; roll 0.5° > -1: bin 1; cell 17 at 0.3 m > 0.1: bin 1
    v = _vector(dem, pitch=1.5, roll=0.5)
    assert out[3].probability_missing(v).tolist() == [1.0, 0.0]
    assert out[4].probability_missing(v).tolist() == [0.0, 1.0]
    assert out[5].probability_missing(v).tolist() == [0.0, 1.0]
    v = _vector(dem, pitch=2.5, roll=-3.0)
    assert out[3].probability_missing(v).tolist() == [0.0, 1.0]
    assert out[4].probability_missing(v).tolist() == [1.0, 0.0]


def test_the_input_forests_are_left_as_they_were() -> None:
    m = _stump(3, 361, 0.0)
    pr.forests_over_columns({3: m})
    assert m.trees[0].feature.tolist() == [361, -1, -1]


def test_forests_that_are_not_over_the_occlusion_row_are_refused() -> None:
    with pytest.raises(ValueError, match="not a DEM cell"):
        pr.forests_over_columns({360: _stump(360, 3, 0.0)})
    with pytest.raises(ValueError, match="not a DEM cell"):
        pr.forests_over_columns({4: _stump(3, 5, 0.0)})
    with pytest.raises(ValueError, match="splits on column 362"):
        pr.forests_over_columns({3: _stump(3, 362, 0.0)})


@pytest.fixture(scope="module")
def trained() -> dict[int, FeatureConditional]:
    """Small real forests over occlusion rows in which pitch and roll carry the heights."""
    rng = np.random.default_rng(4)
    n = 300
    pitch, roll = rng.uniform(-10, 10, n), rng.uniform(-10, 10, n)
    dems = np.zeros((n, oc.ROWS, oc.COLS))
    dems += (0.01 * pitch)[:, None, None] * np.arange(oc.ROWS)[None, :, None] / oc.ROWS
    dems += (0.01 * roll)[:, None, None] * np.arange(oc.COLS)[None, None, :] / oc.COLS
    dems += rng.normal(0, 0.002, dems.shape)
    X = oc.training_rows(oc.state_rows(dems, pitch, roll), copies=2, rng=rng)
    cells = [0, 17, 180, 340, 359]
    models = {
        c: fit_conditional(
            X, c, n_trees=4, bins=8, max_depth=4, min_samples_leaf=10, max_features=None, seed=c
        )
        for c in cells
    }
    # these forests do split on pitch and roll, so the renumbering is exercised
    used = {int(f) for m in models.values() for t in m.trees for f in t.feature}
    assert {360, 361} <= used
    return models


@settings(max_examples=25, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(-10, 10),
    st.floats(-10, 10),
    st.lists(st.booleans(), min_size=5, max_size=5),
)
def test_gibbs_on_the_adapted_forests_draws_what_occlusion_rows_draw(
    trained: dict[int, FeatureConditional],
    seed: int,
    pitch: float,
    roll: float,
    hide: list[bool],
) -> None:
    rng = np.random.default_rng(seed)
    dem = rng.uniform(-0.1, 0.1, pr.N_DEM)
    for c, h in zip(sorted(trained), hide, strict=True):
        if h:
            dem[c] = np.nan
    row = np.concatenate([dem, [pitch, roll]])  # occlusion.py's layout
    v = _vector(dem, pitch, roll)
    adapted = pr.forests_over_columns(trained)
    for c in trained:
        assert np.array_equal(
            trained[c].probability_missing(row), adapted[c].probability_missing(v)
        )
    a = gibbs_reconstruct(row, trained, burn_in=3, samples=4, rng=np.random.default_rng(seed))
    b = gibbs_reconstruct(v, adapted, burn_in=3, samples=4, rng=np.random.default_rng(seed))
    assert np.array_equal(a.samples[:, : pr.N_DEM], b.samples[:, : pr.N_DEM])
