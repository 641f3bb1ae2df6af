"""PiecewiseConstantQ (seed 000 eq. 3-6): hand-computed cases and least-squares properties."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rstar_exec.learn import PiecewiseConstantQ
from rstar_exec.learn.pwc import Binning


def test_one_feature_two_bins_and_open_border_bins():
    # Raw values 0..3 in 2 bins of width 1.5: {0, 1} -> bin 0, {2, 3} -> bin 1 (3 is the
    # maximum: floor(2) = 2, clipped to the last bin). Bin means of y are 2 and 6.
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    m = PiecewiseConstantQ(bins=2).fit(X, [1.0, 3.0, 5.0, 7.0])
    np.testing.assert_allclose(m.table_, [[2.0, 6.0]], atol=1e-12)
    # Border bins are open: far outside the training range is still a border bin.
    np.testing.assert_allclose(m.predict([[-100.0], [1.4], [1.6], [1e6]]), [2, 2, 6, 6])


def test_minimum_norm_solution_of_two_additive_features():
    # y = x1 + x2 exactly. Every λ = (a, a+1, b, b+1) with a + b = 0 fits; the minimum
    # norm one minimises 4a² + 2, so a = b = 0: λ = (0, 1, 0, 1).
    X = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
    m = PiecewiseConstantQ(bins=2).fit(X, [0.0, 1.0, 1.0, 2.0])
    np.testing.assert_allclose(m.table_, [[0.0, 1.0], [0.0, 1.0]], atol=1e-12)


def test_an_empty_bin_gets_zero():
    # Values 0 and 3 in 3 bins of width 1: the middle bin [1, 2) has no sample.
    X = np.array([[0.0], [0.0], [3.0], [3.0]])
    m = PiecewiseConstantQ(bins=3).fit(X, [1.0, 1.0, 4.0, 4.0])
    np.testing.assert_allclose(m.table_, [[1.0, 0.0, 4.0]], atol=1e-12)
    assert m.predict([[1.5]])[0] == pytest.approx(0.0, abs=1e-12)


def test_zero_variance_feature_is_dropped_with_a_warning():
    X = np.array([[5.0, 0.0], [5.0, 1.0], [5.0, 1.0]])
    with pytest.warns(UserWarning, match="zero-variance"):
        m = PiecewiseConstantQ(bins=2).fit(X, [0.0, 2.0, 2.0])
    assert m.binning_.keep.tolist() == [1]
    np.testing.assert_allclose(m.predict([[123.0, 1.0]]), [2.0])


def test_all_constant_features_predict_the_mean():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = PiecewiseConstantQ(bins=4).fit(np.ones((3, 2)), [1.0, 2.0, 6.0])
    np.testing.assert_allclose(m.predict(np.zeros((2, 2))), [3.0, 3.0])


@pytest.mark.parametrize(
    ("X", "y", "match"),
    [
        (np.zeros(3), [1, 2, 3], "2-D"),
        ([[np.nan]], [1.0], "NaN"),
        ([[1.0], [2.0]], [1.0], "2 samples"),
        (np.zeros((0, 2)), [], "no samples"),
    ],
)
def test_bad_input_is_refused_clearly(X, y, match):
    with pytest.raises(ValueError, match=match):
        PiecewiseConstantQ().fit(X, y)


def test_bins_must_be_a_positive_integer():
    with pytest.raises(ValueError, match="bins"):
        PiecewiseConstantQ(bins=0).fit([[0.0], [1.0]], [0.0, 1.0])


def test_predict_before_fit_and_wrong_width():
    with pytest.raises(ValueError, match="not fitted"):
        PiecewiseConstantQ().predict([[0.0]])
    m = PiecewiseConstantQ(bins=2).fit([[0.0, 1.0], [1.0, 0.0]], [0.0, 1.0])
    with pytest.raises(ValueError, match="features"):
        m.predict([[0.0]])


def test_estimator_conventions():
    m = PiecewiseConstantQ(bins=7)
    assert m.get_params() == {"bins": 7}
    assert m.set_params(bins=3) is m and m.bins == 3
    assert m.fit([[0.0], [1.0]], [0.0, 1.0]) is m


def _design(m: PiecewiseConstantQ, X: np.ndarray) -> np.ndarray:
    cols = m.binning_.columns(X)
    A = np.zeros((X.shape[0], m.binning_.n_features * m.bins))
    A[np.repeat(np.arange(X.shape[0]), cols.shape[1]), cols.reshape(-1)] = 1.0
    return A


problems = st.integers(2, 40).flatmap(
    lambda n: st.tuples(
        arrays(float, (n, 3), elements=st.floats(-5, 5, allow_nan=False, width=32)),
        arrays(float, (n,), elements=st.floats(-100, 100, allow_nan=False, width=32)),
        st.integers(1, 6),
    )
)


@settings(max_examples=60, deadline=None)
@given(problems)
def test_fit_is_the_minimum_norm_least_squares_solution(problem):
    X, y, bins = problem
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = PiecewiseConstantQ(bins=bins).fit(X, y)
    if m.binning_.n_features == 0:
        np.testing.assert_allclose(m.predict(X), np.full(len(y), y.mean()))
        return
    A = _design(m, X)
    expected = np.linalg.lstsq(A, y, rcond=None)[0]
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(m.table_.reshape(-1), expected, atol=1e-8 * scale)


@settings(max_examples=60, deadline=None)
@given(problems, st.data())
def test_prediction_is_a_sum_of_bin_constants(problem, data):
    X, y, bins = problem
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = PiecewiseConstantQ(bins=bins).fit(X, y)
    X2 = data.draw(arrays(float, (5, 3), elements=st.floats(-50, 50, allow_nan=False)))
    idx = m.binning_.index(X2)
    by_hand = [
        sum(m.table_[k, idx[i, k]] for k in range(m.binning_.n_features)) + m.intercept_
        for i in range(5)
    ]
    np.testing.assert_allclose(m.predict(X2), by_hand, atol=1e-9)
    assert idx.size == 0 or (idx.min() >= 0 and idx.max() < bins)


@settings(max_examples=40, deadline=None)
@given(problems, st.data())
def test_refit_equals_a_fresh_fit(problem, data):
    X, y, bins = problem
    y2 = data.draw(arrays(float, (len(y),), elements=st.floats(-100, 100, allow_nan=False)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = PiecewiseConstantQ(bins=bins).fit(X, y).refit(y2)
        b = PiecewiseConstantQ(bins=bins).fit(X, y2)
    np.testing.assert_allclose(a.predict(X), b.predict(X), atol=1e-9 * max(1.0, np.abs(y2).max()))


def test_binning_is_invariant_to_standardisation():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(50, 2))
    a = Binning.from_training(X, 5).index(X)
    b = Binning.from_training(X * 1000.0 + 7.0, 5).index(X * 1000.0 + 7.0)
    np.testing.assert_array_equal(a, b)
