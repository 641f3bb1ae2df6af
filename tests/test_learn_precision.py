"""Seed 001 Fig. 5's machinery: occlusion from the front, the two methods, precision."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.learn import precision as pr
from rstar_exec.learn.features import FEATURE_NAMES, N_FEATURES
from rstar_exec.learn.forest import FeatureConditional, FlatTree

ROWS, COLS = 20, 18
FAR = FEATURE_NAMES.index("dem_r18_c09")  # a cell 1.8 m ahead, on the centre line


def test_precision_counts_permitted_choices_and_right_stops_by_hand() -> None:
    permitted = np.array(
        [
            [True, False, False, False],  # DRIVE chosen: right
            [False, True, False, True],  # DRIVE chosen: wrong
            [False, False, False, False],  # stop where nothing is permitted: right
            [False, False, True, False],  # stop where SCULL was permitted: wrong
            [False, False, True, False],  # SCULL: right
        ]
    )
    assert pr.precision([0, 0, None, None, 2], permitted) == pytest.approx(3 / 5)
    assert pr.precision([0, 3, None, 2, 2], permitted) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        pr.precision([0], permitted)


@given(
    st.lists(
        st.tuples(st.integers(-1, 3), st.lists(st.booleans(), min_size=4, max_size=4)),
        min_size=1,
        max_size=30,
    )
)
def test_precision_is_the_share_of_right_choices(rows) -> None:
    choices = [None if c < 0 else c for c, _ in rows]
    P = np.array([p for _, p in rows])
    right = sum(
        (c is None and not any(p)) or (c is not None and p[c])
        for c, p in zip(choices, P, strict=True)
    )
    assert pr.precision(choices, P) == pytest.approx(right / len(rows))


def test_occlusion_hides_the_rows_farthest_ahead_first() -> None:
    dem = np.zeros((ROWS, COLS))
    for p, hidden in ((0, 0), (10, 2), (40, 8), (100, 20)):
        out = pr.occlude(dem, p)
        assert np.isnan(out).all(axis=1).sum() == hidden
        assert np.isnan(out[ROWS - hidden :]).all() and not np.isnan(out[: ROWS - hidden]).any()
    assert not np.isnan(dem).any()  # the input is not changed


def test_terrain_features_follow_the_dem_and_the_body_part_is_kept() -> None:
    S = np.arange(N_FEATURES, dtype=float)
    dem = np.zeros((ROWS, COLS))
    dem[18, 9] = 0.25
    x = pr.state_with_dem(S, dem)
    assert x[FAR] == pytest.approx(0.25)
    assert np.array_equal(x[pr.N_TERRAIN :], S[pr.N_TERRAIN :])
    assert (x[list(pr.COVERAGE)] == 1.0).all()
    # hidden, the LSq plane through the zeros fills it with 0
    assert pr.state_with_dem(S, pr.occlude(dem, 20))[FAR] == pytest.approx(0.0)


class _FarCellQ(pr.QModel):
    """Q(DRIVE) = 1 − 10·h, Q(WALK) = 10·h − 0.5 at the far cell h; the others −1."""

    name = "far-cell"

    def predict(self, X):
        h = np.atleast_2d(X)[:, FAR]
        mu = np.column_stack([1 - 10 * h, -np.ones_like(h), -np.ones_like(h), 10 * h - 0.5])
        return mu, np.full_like(mu, 0.01)


def _point_forest(cell: int, value: float) -> FeatureConditional:
    """A forest that always answers ``value`` for ``cell`` (one leaf)."""
    edges = np.linspace(value - 0.016, value + 0.016, 33)
    hist = np.zeros((1, 32))
    hist[0, 16] = 1.0
    leaf = FlatTree(np.array([-1]), np.array([0.0]), np.array([-1]), np.array([-1]), hist)
    return FeatureConditional(cell, edges, (leaf,))


def test_a_constructed_case_lsq_forgets_the_hidden_obstacle_and_qpdf_recalls_it() -> None:
    # three states with a 0.25 m rock 1.8 m ahead: WALK is permitted, DRIVE is not;
    # one flat state: DRIVE is permitted
    dems = np.zeros((4, ROWS, COLS))
    dems[:3, 18, 9] = 0.25
    S = np.zeros((4, N_FEATURES))
    permitted = np.array([[False, False, False, True]] * 3 + [[True, False, False, False]])
    q = _FarCellQ()
    lsq = pr.curve(lambda s, d, rng: pr.choose_lsq(q, s, d), S, dems, permitted, levels=(0, 50))
    assert lsq["precision"] == [1.0, pytest.approx(0.25)]  # hidden: every state drives
    # forests that "know" the rock (what trained ones would learn of such a site)
    forests = {c: _point_forest(c, 0.25 if c == 18 * COLS + 9 else 0.0) for c in range(360)}
    qpdf = pr.curve(
        lambda s, d, rng: pr.choose_qpdf(q, s, d, forests, rng, burn_in=1, samples=3),
        S[:3],
        dems[:3],
        permitted[:3],
        levels=(0, 50, 100),
    )
    assert qpdf["precision"] == [1.0, 1.0, 1.0] and qpdf["stops"] == [0, 0, 0]


def test_the_qpdf_q_trains_on_the_forests_reconstruction_of_every_training_dem() -> None:
    """Seed 001: each Q on its own method's reconstruction (here the forests' Gibbs mean)."""
    from tiny_forests import SHIPPED, tiny_forests

    from rstar_exec.learn.dataset import load_dataset, raw_dems
    from rstar_exec.learn.reconstruct import gibbs_reconstruct

    ts = load_dataset(SHIPPED)
    dems = raw_dems(SHIPPED)[0].astype(float)
    forests = pr.forests_over_columns(tiny_forests())
    own = pr.reconstructed_transitions(ts, dems, forests, burn_in=2, samples=3)
    same = ts.episode[1:] == ts.episode[:-1]
    np.testing.assert_array_equal(own.S[1:][same], own.S_next[:-1][same])  # carried over
    cov = [FEATURE_NAMES.index(n) for n in FEATURE_NAMES if n.startswith("cov_")]
    assert (own.S[:, cov] == 1.0).all() and (own.S_next[:, cov] == 1.0).all()
    body = slice(pr.N_TERRAIN, None)
    np.testing.assert_array_equal(own.S_next[:, body], ts.S_next[:, body])  # only terrain moves
    np.testing.assert_array_equal(own.R, ts.R)
    i = int(np.flatnonzero(np.isnan(dems).any(axis=(1, 2)))[0])  # a row with missing cells
    v = pr.forest_vector(ts.S_next[i], dems[i])
    mean = gibbs_reconstruct(
        v, forests, burn_in=2, samples=3, rng=np.random.default_rng([0, 2 * i])
    ).reconstruction
    want = pr.state_with_dem(ts.S_next[i], mean[: pr.N_DEM].reshape(dems[i].shape))
    np.testing.assert_array_equal(own.S_next[i], want)
    assert not np.allclose(own.S_next[i], pr.neutral_coverage(ts.S_next[i]))  # not the LSq fill
