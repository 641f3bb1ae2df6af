"""The Gibbs sampler's flat form (forest.ForestBank) against the per-forest reference.

``reconstruct.reference_gibbs`` is :func:`gibbs_reconstruct` as it was before 2026-12-22
afternoon (one closure per forest, a dense CDF row per leaf, one forest's level-wise start
per cell): the new path must give the same samples from the same seed, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.learn.forest import FeatureConditional, FlatTree, ForestBank, fit_conditional
from rstar_exec.learn.reconstruct import gibbs_reconstruct, reference_gibbs


def _grid_rows(n: int, rng: np.random.Generator) -> np.ndarray:
    """A 3 x 4 'DEM' (a plane plus a step, noisy) and one tilt feature: 13 columns."""
    gx, gy = np.meshgrid(np.arange(4.0), np.arange(3.0))
    out = np.empty((n, 13))
    for k in range(n):
        a, b = rng.normal(0, 0.3, 2)
        z = a * gx + b * gy + (rng.random() < 0.5) * 0.8 * (gx > rng.uniform(0, 3))
        out[k, :12] = (z + rng.normal(0, 0.05, z.shape)).ravel()
        out[k, 12] = a + rng.normal(0, 0.05)
    return out


@pytest.fixture(scope="module")
def grid_models() -> dict[int, FeatureConditional]:
    rng = np.random.default_rng(0)
    X = _grid_rows(700, rng)
    train = X.copy()
    train[rng.random(train.shape) < 0.3] = np.nan  # synthetic occlusions
    train[:, 12] = X[:, 12]
    return {
        i: fit_conditional(train, i, n_trees=5, bins=8, max_depth=5, min_samples_leaf=8, seed=i)
        for i in range(12)
    }


def _stump(column: int, threshold: float, left_hist, right_hist) -> FlatTree:
    hist = np.array([[0.0] * len(left_hist), left_hist, right_hist], dtype=float)
    return FlatTree(
        np.array([column, -1, -1]),
        np.array([threshold, 0.0, 0.0]),
        np.array([1, -1, -1]),
        np.array([2, -1, -1]),
        hist,
    )


def test_the_bank_is_the_mapping_it_was_built_from(grid_models):
    bank = ForestBank(grid_models)
    assert len(bank) == 12 and list(bank) == list(grid_models)
    assert all(bank[i] is grid_models[i] for i in grid_models)
    assert ForestBank(bank)[3] is grid_models[3]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.booleans(), min_size=12, max_size=12), st.integers(0, 2**31 - 1))
def test_the_banks_start_is_each_forests_conditional_argmax(grid_models, hidden, seed):
    bank = ForestBank(grid_models)
    x = _grid_rows(1, np.random.default_rng(seed))[0]
    x[:12][np.asarray(hidden)] = np.nan
    cells = [i for i in range(12) if hidden[i]] or [0]
    expected = [int(np.argmax(grid_models[c].probability_missing(x))) for c in cells]
    assert bank.start_bins(x, cells).tolist() == expected


@pytest.mark.parametrize("fraction", [0.25, 0.5, 1.0])
@pytest.mark.parametrize("seed", [1, 2])
def test_the_new_sweep_gives_the_reference_samples_bit_for_bit(grid_models, fraction, seed):
    x = _grid_rows(1, np.random.default_rng(100 + seed))[0]
    cols = np.arange(4 - round(fraction * 4), 4)  # the front columns hidden
    x[(np.arange(3)[:, None] * 4 + cols[None, :]).ravel()] = np.nan
    a = reference_gibbs(x, grid_models, burn_in=5, samples=12, rng=np.random.default_rng(seed))
    b = gibbs_reconstruct(x, grid_models, burn_in=5, samples=12, rng=np.random.default_rng(seed))
    c = gibbs_reconstruct(
        x, ForestBank(grid_models), burn_in=5, samples=12, rng=np.random.default_rng(seed)
    )
    assert a.missing == b.missing == c.missing
    assert np.array_equal(a.samples, b.samples) and np.array_equal(a.samples, c.samples)
    assert np.array_equal(a.reconstruction, c.reconstruction)


def test_empty_leaves_and_a_leaf_root_draw_as_the_reference():
    # cell 0: tree A splits on column 2; tree B's right leaf is empty; cell 1: one leaf only
    edges = np.array([0.0, 1.0, 2.0, 3.0])
    a = _stump(2, 0.0, [1.0, 0.0, 0.0], [0.0, 0.5, 0.5])
    b = _stump(2, 0.0, [0.0, 1.0, 0.0], [0.0, 0.0, 0.0])
    only = FlatTree(
        np.array([-1]), np.array([0.0]), np.array([-1]), np.array([-1]), np.array([[0.2, 0.0, 0.8]])
    )
    models = {0: FeatureConditional(0, edges, (a, b)), 1: FeatureConditional(1, edges, (only,))}
    for x2 in (-1.0, 1.0, np.nan):
        x = [np.nan, np.nan, x2]
        if np.isnan(x2):
            models = {
                **models,
                2: FeatureConditional(2, edges, (_stump(0, 1.5, [1, 0, 0], [0, 0, 1]),)),
            }
        ref = reference_gibbs(x, models, burn_in=3, samples=400, rng=np.random.default_rng(4))
        new = gibbs_reconstruct(x, models, burn_in=3, samples=400, rng=np.random.default_rng(4))
        assert np.array_equal(ref.samples, new.samples)


def test_a_plain_mapping_is_packed_once_and_again_when_changed(grid_models):
    from rstar_exec.learn.reconstruct import bank_of

    models = dict(grid_models)
    first = bank_of(models)
    assert bank_of(models) is first and bank_of(first) is first
    models[0] = fit_conditional(_grid_rows(300, np.random.default_rng(5)), 0, n_trees=2, seed=9)
    again = bank_of(models)
    assert again is not first and again[0] is models[0]
    assert bank_of(dict(models)) is not again  # another mapping: its own bank


def test_forests_of_different_bins_and_tree_counts_share_one_bank():
    rng = np.random.default_rng(6)
    X = _grid_rows(500, rng)
    X[rng.random(X.shape) < 0.25] = np.nan
    models = {
        i: fit_conditional(X, i, n_trees=2 + i % 3, bins=5 + 3 * (i % 2), max_depth=4, seed=i)
        for i in range(12)
    }
    x = _grid_rows(1, np.random.default_rng(7))[0]
    x[[1, 2, 3, 6, 7, 10, 11]] = np.nan
    a = reference_gibbs(x, models, burn_in=4, samples=10, rng=np.random.default_rng(8))
    b = gibbs_reconstruct(x, models, burn_in=4, samples=10, rng=np.random.default_rng(8))
    assert np.array_equal(a.samples, b.samples)
