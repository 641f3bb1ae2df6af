"""Forward stage-wise feature selection (seed 000 Alg. 2) and Monte-Carlo returns."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rstar_exec.learn import discounted_returns, select_features


def test_discounted_returns_by_hand():
    # One episode of three rewards 1 at γ = 0.5: 1 + 0.5(1 + 0.5) = 1.75, 1.5, 1.
    np.testing.assert_allclose(discounted_returns([1, 1, 1], [0, 0, 0], 0.5), [1.75, 1.5, 1])
    # Two episodes restart the sum; so does `done`.
    np.testing.assert_allclose(discounted_returns([1, 2, 3], [0, 0, 1], 0.5), [2.0, 2.0, 3.0])
    np.testing.assert_allclose(
        discounted_returns([1, 2, 3], [0, 0, 0], 0.5, done=[True, False, False]),
        [1.0, 3.5, 3.0],
    )


def _pool(n_episodes: int = 10, per: int = 40, seed: int = 1):
    rng = np.random.default_rng(seed)
    n = n_episodes * per
    noise = rng.normal(size=n)
    const = np.full(n, 3.0)
    signal = rng.uniform(0, 1, size=n)
    X = np.column_stack([noise, const, signal])
    C = rng.integers(0, 2, size=n)
    y = np.where(signal > 0.5, 10.0, 0.0) + np.where(C == 1, 1.0, 0.0)
    return X, C, y, np.repeat(np.arange(n_episodes), per)


def test_the_informative_feature_is_chosen_first_and_selection_stops_on_validation():
    X, C, y, ep = _pool()
    sel = select_features(X, C, y, ep, 2, bins=10, names=["noise", "const", "signal"])
    assert sel.stages[0].feature == 2 and sel.stages[0].name == "signal"
    assert sel.selected == (2,) and sel.names == ("signal",)
    assert sel.stopped == "validation"
    # The step in y is at 0.5 and bins of 0.1 represent it exactly: residual ~0.
    assert sel.stages[0].train_mse < 1e-20
    assert sel.stages[0].validation_mse < sel.baseline_validation_mse
    assert len(sel.validation_episodes) == 2  # 20 % of 10 episodes, whole ones
    assert 1 not in [s.feature for s in sel.stages]


def test_max_features_caps_the_selection():
    X, C, y, ep = _pool()
    y = y + X[:, 0]  # now the noise column carries signal too
    sel = select_features(X, C, y, ep, 2, max_features=1)
    assert len(sel.selected) == 1 and sel.stopped == "max_features"


def test_too_few_episodes_is_refused():
    X, C, y, _ = _pool()
    with pytest.raises(ValueError, match="2 episodes"):
        select_features(X, C, y, np.zeros(len(y)), 2)


pools = st.integers(20, 60).flatmap(
    lambda n: st.tuples(
        arrays(float, (n, 3), elements=st.floats(-5, 5, allow_nan=False, width=32)),
        arrays(float, (n,), elements=st.floats(-10, 10, allow_nan=False, width=32)),
        st.floats(-2, 2, allow_nan=False),
        st.integers(0, 3),
    )
)


@settings(max_examples=60, deadline=None)
@given(pools)
def test_a_constant_feature_is_never_picked(pool):
    X, y, value, where = pool
    X = np.insert(X, where, value, axis=1)  # a constant column at position `where`
    C = np.arange(len(y)) % 2
    ep = np.arange(len(y)) // 5
    sel = select_features(X, C, y, ep, 2, bins=4)
    assert where not in sel.selected
    assert all(s.feature != where for s in sel.stages)
    # The kept set is the one with the lowest validation error seen.
    if sel.selected:
        kept = sel.stages[len(sel.selected) - 1].validation_mse
        assert kept == min(s.validation_mse for s in sel.stages)
        assert kept < sel.baseline_validation_mse
