"""Seed 001's occlusion machinery: both-ways trees, forests, Gibbs, LSq, QPDF and the gate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rstar_exec.learn.forest import FeatureConditional, FlatTree, fit_conditional
from rstar_exec.learn.gate import QPDF, gate
from rstar_exec.learn.reconstruct import gibbs_reconstruct, lsq_plane_fill


def _stump(column: int, threshold: float, left_hist, right_hist) -> FlatTree:
    """A hand-built tree: node 0 splits ``column`` at ``threshold``; nodes 1, 2 are leaves."""
    hist = np.array([[0.0] * len(left_hist), left_hist, right_hist], dtype=float)
    return FlatTree(
        feature=np.array([column, -1, -1]),
        threshold=np.array([threshold, 0.0, 0.0]),
        left=np.array([1, -1, -1]),
        right=np.array([2, -1, -1]),
        hist=hist,
    )


def test_unknown_split_feature_descends_into_both_children():
    tree = _stump(0, 0.5, [1.0, 0.0], [0.0, 1.0])
    X = np.array([[0.2], [0.9], [np.nan]])
    np.testing.assert_allclose(tree.conditional(X), [[1, 0], [0, 1], [0.5, 0.5]])


def test_both_ways_descent_in_a_deeper_hand_built_tree():
    # root: x0 <= 0 ? node1 : node2; node1: x1 <= 0 ? leaf3 : leaf4; node2 is a leaf.
    tree = FlatTree(
        feature=np.array([0, 1, -1, -1, -1]),
        threshold=np.array([0.0, 0.0, 0.0, 0.0, 0.0]),
        left=np.array([1, 3, -1, -1, -1]),
        right=np.array([2, 4, -1, -1, -1]),
        hist=np.array([[0, 0, 0], [0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0]], dtype=float),
    )
    X = np.array([[-1.0, np.nan], [np.nan, -1.0], [np.nan, np.nan], [1.0, np.nan]])
    expected = [
        [0.5, 0.5, 0.0],  # leaves 3 and 4
        [0.5, 0.0, 0.5],  # leaves 3 and 2
        [1 / 3, 1 / 3, 1 / 3],  # every leaf
        [0.0, 0.0, 1.0],  # leaf 2 only: x1 never asked
    ]
    np.testing.assert_allclose(tree.conditional(X), expected)
    rows, leaves = tree.reach(X[:1])
    assert sorted(leaves.tolist()) == [3, 4] and set(rows.tolist()) == {0}


def _pair_models():
    """The joint P(a, b) = 0.4 on the diagonal, 0.1 off it, on bins [0, 1) and [1, 2)."""
    edges = np.array([0.0, 1.0, 2.0])
    a = FeatureConditional(0, edges, (_stump(1, 1.0, [0.8, 0.2], [0.2, 0.8]),))
    b = FeatureConditional(1, edges, (_stump(0, 1.0, [0.8, 0.2], [0.2, 0.8]),))
    return {0: a, 1: b}


def test_gibbs_samples_the_known_joint_of_two_features():
    res = gibbs_reconstruct(
        [np.nan, np.nan], _pair_models(), burn_in=20, samples=6000, rng=np.random.default_rng(1)
    )
    bins = (res.samples >= 1.0).astype(int)
    same = float(np.mean(bins[:, 0] == bins[:, 1]))
    assert same == pytest.approx(0.8, abs=0.03)
    assert float(np.mean(bins[:, 0])) == pytest.approx(0.5, abs=0.05)
    np.testing.assert_allclose(res.reconstruction, res.samples.mean(axis=0))
    assert res.missing == (0, 1)


def test_gibbs_with_one_known_feature_draws_from_its_conditional():
    res = gibbs_reconstruct(
        [np.nan, 0.5], _pair_models(), burn_in=5, samples=4000, rng=np.random.default_rng(2)
    )
    assert (res.samples[:, 1] == 0.5).all()  # known values are never touched
    assert float(np.mean(res.samples[:, 0] < 1.0)) == pytest.approx(0.8, abs=0.03)
    assert ((res.samples[:, 0] >= 0.0) & (res.samples[:, 0] < 2.0)).all()


def test_gibbs_refuses_a_missing_feature_without_a_model():
    with pytest.raises(ValueError, match="no conditional model"):
        gibbs_reconstruct([np.nan, np.nan, np.nan], _pair_models(), rng=np.random.default_rng())


def test_a_forest_learns_a_copied_feature_and_widens_when_its_source_is_hidden():
    rng = np.random.default_rng(0)
    x0 = rng.uniform(0.0, 1.0, 4000)
    X = np.column_stack([x0, x0 + 0.01 * rng.normal(size=x0.size), rng.normal(size=x0.size)])
    X[rng.random(x0.size) < 0.2, 0] = np.nan  # synthetic occlusion of the source
    model = fit_conditional(X, 1, n_trees=8, bins=16, max_depth=6, min_samples_leaf=10, seed=0)
    p_seen = model.probabilities([[0.8, np.nan, 0.0]])[0]
    p_hidden = model.probabilities([[np.nan, np.nan, 0.0]])[0]
    assert p_seen.sum() == pytest.approx(1.0) and p_hidden.sum() == pytest.approx(1.0)
    assert abs(float(model.centres @ p_seen) - 0.8) < 0.08
    near = np.abs(model.centres - 0.8) < 0.1
    assert p_seen[near].sum() > 0.5  # concentrated where the copied source says
    assert p_hidden[near].sum() < 0.3  # source hidden: close to the marginal (uniform)


def test_lsq_plane_fill_recovers_a_plane_and_falls_back_to_zero():
    xs, ys = np.linspace(0, 1, 5), np.linspace(-0.5, 0.5, 4)
    gx, gy = np.meshgrid(xs, ys)
    dem = 1.0 + 2.0 * gx - gy
    holed = dem.copy()
    holed[1:3, 2:] = np.nan
    np.testing.assert_allclose(lsq_plane_fill(holed, xs, ys), dem, atol=1e-12)
    sparse = np.full_like(dem, np.nan)
    sparse[0, 0] = sparse[1, 1] = 5.0
    filled = lsq_plane_fill(sparse, xs, ys)
    assert filled[0, 0] == 5.0 and filled[2, 2] == 0.0


def test_p_positive_by_hand():
    # One component per mode: Φ(1) = 0.8413, Φ(0.8) = 0.7881, Φ(0) = 0.5.
    q = QPDF(mu=np.array([[1.0, 0.8, 0.0]]), var=np.array([[1.0, 1.0, 4.0]]))
    np.testing.assert_allclose(
        q.p_positive,
        [0.5 * (1 + math.erf(1 / math.sqrt(2))), 0.5 * (1 + math.erf(0.8 / math.sqrt(2))), 0.5],
    )
    d = gate(q)
    assert d.permitted == (0,) and d.mode == 0 and not d.operator_call


def test_gate_picks_the_highest_mean_among_permitted_modes():
    # Mode 2 has the highest mean but half its mass below zero: forbidden.
    mu = np.array([[3.0, 5.0, 40.0], [3.0, 5.0, -38.0]])
    var = np.full_like(mu, 0.01)
    d = gate(QPDF(mu, var))
    assert d.permitted == (0, 1) and d.mode == 1
    assert d.p_positive[2] == pytest.approx(0.5) and d.mean[2] == pytest.approx(1.0)


def test_gate_calls_the_operator_when_no_mode_is_safe():
    d = gate(QPDF(np.array([[-1.0, 0.1]]), np.array([[1.0, 1.0]])))
    assert d.mode is None and d.operator_call and d.permitted == ()


def test_zero_variance_components_and_the_mixture_density():
    q = QPDF(np.array([[1.0, -1.0], [1.0, 1.0]]), np.zeros((2, 2)))
    np.testing.assert_allclose(q.p_positive, [1.0, 0.5])
    g = QPDF(np.array([[0.0], [2.0]]), np.ones((2, 1)))
    grid = np.linspace(-8, 10, 4001)
    dens = g.density(grid)[:, 0]
    assert float(np.trapezoid(dens, grid)) == pytest.approx(1.0, abs=1e-6)
    assert float(np.trapezoid(dens * grid, grid)) == pytest.approx(1.0, abs=1e-6)


def test_packed_descent_equals_the_general_descent_on_known_rows():
    rng = np.random.default_rng(5)
    X = rng.normal(size=(1500, 4))
    X[:, 2] = X[:, 0] - X[:, 1] + 0.1 * rng.normal(size=1500)
    model = fit_conditional(X, 2, n_trees=6, bins=12, max_depth=5, min_samples_leaf=5, seed=1)
    Q = rng.normal(size=(40, 4))
    general = model.probabilities(Q)
    for row, expected in zip(Q, general, strict=True):
        np.testing.assert_allclose(model.probability_known(row), expected, atol=1e-12)
    np.testing.assert_allclose(model.probability_known_rows(Q), general, atol=1e-12)
    Q[rng.random(Q.shape) < 0.4] = np.nan  # and with missing values: both ways, level-wise
    for row, expected in zip(Q, model.probabilities(Q), strict=True):
        np.testing.assert_allclose(model.probability_missing(row), expected, atol=1e-12)


def test_one_tree_draws_follow_the_forest_mean_including_empty_leaves():
    # two stumps on column 1; tree B's right leaf is empty (no training sample reached it)
    edges = np.array([0.0, 1.0, 2.0, 3.0])
    tree_a = _stump(1, 0.0, [1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    tree_b = _stump(1, 0.0, [0.0, 1.0, 0.0], [0.0, 0.0, 0.0])
    model = FeatureConditional(0, edges, (tree_a, tree_b))
    rng = np.random.default_rng(3)
    left = np.array([model.packed.draw_bin([0.0, -1.0], *rng.random(2)) for _ in range(20000)])
    right = np.array([model.packed.draw_bin([0.0, 1.0], *rng.random(2)) for _ in range(2000)])
    # left: the mean of A's and B's left leaves, (0.5, 0.5, 0); right: B's leaf is empty,
    # so the normalised mean is A's right leaf alone
    assert np.bincount(left, minlength=3) / 20000 == pytest.approx([0.5, 0.5, 0.0], abs=0.015)
    assert (right == 2).all()
    np.testing.assert_allclose(model.probability_known(np.array([0.0, 1.0])), [0.0, 0.0, 1.0])
    draw = model.sampler()
    values = np.array([draw([0.0, -1.0], u) for u in rng.random((5000, 3)).tolist()])
    assert ((values >= 0.0) & (values < 2.0)).all()  # uniform inside the drawn bins
    assert values.min() < 0.05 and values.max() > 1.95


def test_one_tree_draws_match_a_grown_forest():
    rng = np.random.default_rng(8)
    X = rng.normal(size=(3000, 3))
    X[:, 0] = X[:, 1] + 0.3 * rng.normal(size=3000)
    model = fit_conditional(X, 0, n_trees=8, bins=10, max_depth=4, min_samples_leaf=20, seed=2)
    row = np.array([0.0, 0.7, -0.2])
    expected = model.probability_known(row)
    x, rng = row.tolist(), np.random.default_rng(9)
    bins = np.array([model.packed.draw_bin(x, *u) for u in rng.random((40000, 2)).tolist()])
    observed = np.bincount(bins, minlength=10) / 40000
    np.testing.assert_allclose(observed, expected, atol=0.01)
