"""Fitted Q-iteration (seed 000 Alg. 1): a chain with a known fixed point, and properties."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rstar_exec.learn import PiecewiseConstantQ, fitted_q_iteration


def _chain(n_loops: int = 5):
    """Two states 0 <-> 1 forever, two modes; r(s, c) below; the mode does not move s."""
    reward = {(0, 0): 1.0, (0, 1): 0.5, (1, 0): 0.0, (1, 1): 0.2}
    S, C, R, S2 = [], [], [], []
    for _ in range(n_loops):
        for s in (0, 1):
            for c in (0, 1):
                S.append([float(s)])
                C.append(c)
                R.append(reward[(s, c)])
                S2.append([float(1 - s)])
    return np.array(S), np.array(C), np.array(R), np.array(S2), np.zeros(len(R), bool)


def test_two_state_chain_reaches_its_fixed_point():
    # V(0) = 1 + γ V(1), V(1) = 0.2 + γ V(0): V(0) = (1 + 0.2γ)/(1 − γ²) = 1.16/0.36.
    S, C, R, S2, done = _chain()
    fq = fitted_q_iteration(S, C, R, S2, done, 2, gamma=0.8, iterations=400, tol=1e-12)
    v0, v1 = 1.16 / 0.36, 0.2 + 0.8 * 1.16 / 0.36
    q = fq.q([[0.0], [1.0]])
    np.testing.assert_allclose(q, [[1 + 0.8 * v1, 0.5 + 0.8 * v1], [0.8 * v0, 0.2 + 0.8 * v0]])
    assert fq.converged and fq.iterations_run < 400
    np.testing.assert_array_equal(fq.greedy([[0.0], [1.0]]), [0, 1])


def test_thirty_iterations_equal_thirty_steps_of_value_iteration():
    S, C, R, S2, done = _chain()
    fq = fitted_q_iteration(S, C, R, S2, done, 2, gamma=0.8, iterations=30)
    assert fq.iterations_run == 30 and not fq.converged
    r = np.array([[1.0, 0.5], [0.0, 0.2]])
    Q = np.zeros((2, 2))
    for _ in range(30):  # by hand: Q(s, c) = r(s, c) + γ max_c' Q(1 − s, c')
        Q = r + 0.8 * Q.max(axis=1)[::-1, None]
    np.testing.assert_allclose(fq.q([[0.0], [1.0]]), Q, atol=1e-9)


def test_a_terminal_sample_takes_only_its_reward():
    S = np.array([[0.0], [1.0]])
    fq = fitted_q_iteration(
        S, [0, 0], [1.0, 5.0], np.array([[1.0], [np.nan]]), [False, True], 1, iterations=50
    )
    np.testing.assert_allclose(fq.q(S)[:, 0], [1.0 + 0.8 * 5.0, 5.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"C": [0, 0]}, "no samples for mode"),
        ({"C": [0, 2]}, "integer modes"),
        ({"R": [np.inf, 0.0]}, "infinite"),
        ({"gamma": 1.0}, "gamma"),
        ({"iterations": 0}, "iterations"),
    ],
)
def test_bad_input_is_refused(kwargs, match):
    args = {
        "S": [[0.0], [1.0]],
        "C": [0, 1],
        "R": [0.0, 1.0],
        "S_next": [[1.0], [0.0]],
        "done": [False, False],
        "n_modes": 2,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        fitted_q_iteration(**args)


datasets = st.integers(4, 30).flatmap(
    lambda n: st.tuples(
        arrays(float, (n, 2), elements=st.floats(-3, 3, allow_nan=False, width=32)),
        arrays(float, (n,), elements=st.floats(-10, 10, allow_nan=False, width=32)),
        arrays(float, (n, 2), elements=st.floats(-3, 3, allow_nan=False, width=32)),
        arrays(bool, (n,)),
    )
)


@settings(max_examples=50, deadline=None)
@given(datasets)
def test_gamma_zero_is_a_one_step_fit(data):
    S, R, S2, done = data
    C = np.arange(len(R)) % 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fq = fitted_q_iteration(S, C, R, S2, done, 2, gamma=0.0, iterations=5)
        for c in (0, 1):
            one = PiecewiseConstantQ(bins=10).fit(S[C == c], R[C == c])
            np.testing.assert_allclose(fq.q(S)[:, c], one.predict(S), atol=1e-9)
    assert fq.converged and fq.iterations_run == 2  # the second iteration changes nothing


@settings(max_examples=30, deadline=None)
@given(datasets)
def test_any_regressor_with_fit_and_predict_plugs_in(data):
    S, R, S2, done = data
    C = np.arange(len(R)) % 2

    class Mean:
        def fit(self, X, y):
            self.m = float(np.mean(y))
            return self

        def predict(self, X):
            return np.full(len(X), self.m)

    fq = fitted_q_iteration(S, C, R, S2, done, 2, regressor=Mean, gamma=0.5, iterations=3)
    assert fq.q(S).shape == (len(R), 2) and np.isfinite(fq.q(S)).all()
