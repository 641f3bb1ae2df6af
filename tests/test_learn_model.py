"""The fitting pipeline (seed 000): standardise, perturb, select, FQI, on a known chain."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from learn_chain import FEATURES, chain_set, reward

from rstar_exec.learn.model import FitConfig, fit_model


def _fit(episodes: int = 10, **cfg: object):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return fit_model(chain_set(episodes), FitConfig(**cfg))  # type: ignore[arg-type]


def test_the_constant_feature_is_dropped_with_a_warning() -> None:
    with pytest.warns(UserWarning, match="zero-variance feature.*flat"):
        m = fit_model(chain_set())
    assert m.summary.dropped_features == ("flat",)
    assert 2 not in m.q.selected


def test_selection_picks_the_terrain_feature_first_and_the_policy_is_the_best_one() -> None:
    m = _fit()
    assert m.summary.stages[0].name == "t" and m.q.selected[0] == FEATURES.index("t")
    grid = np.linspace(-0.95, 0.95, 20)
    grid = grid[np.abs(grid) > 0.15]  # away from the boundary bin
    X = np.column_stack([np.zeros_like(grid), grid, np.full_like(grid, 2.0)])
    best = (grid > 0).astype(int)
    np.testing.assert_array_equal(np.argmax(m.q.q(X), axis=1), best)


def test_q_gaps_are_the_reward_gaps_of_the_fixed_point() -> None:
    # s' does not depend on the mode, so Q(c, t) − Q(c', t) → r(t, c) − r(t, c'): 1 on
    # smooth ground (DRIVE over WALK), 2 on rough (WALK over DRIVE). Loose: 300 rows.
    m = _fit(40, iterations=200, tol=1e-9)
    X = np.array([[0.0, t, 2.0] for t in (-0.8, -0.5, 0.5, 0.8)])
    q = m.q.q(X)
    gaps = np.array([reward(t, 0) - reward(t, 1) for t in X[:, 1]])
    np.testing.assert_allclose(q[:, 0] - q[:, 1], gaps, atol=0.4)
    assert m.summary.converged and m.summary.iterations_run < 200


def test_summary_reports_rows_kinds_copies_and_the_stopping_rule() -> None:
    m = _fit(perturb_copies=3, iterations=30, tol=0.0)
    s = m.summary
    assert s.rows == 300 and s.rows_trained == 1200
    assert s.episodes_by_kind == {"expert": 5, "perturbed": 5}
    assert s.iterations_run == 30 and not s.converged and len(s.max_change) == 30
    assert s.selection_rows == 1200
    assert len(s.validation_episodes) == 2  # 20 % of 10 episodes, whole
    assert all(np.isfinite([st.train_mse, st.validation_mse]).all() for st in s.stages)
    assert m.dictionary_sha256 == "d" * 64 and m.modes == ("DRIVE", "WALK")


def test_zero_copies_train_on_the_rows_themselves() -> None:
    m = _fit(perturb_copies=0)
    assert m.summary.rows_trained == 300


def test_the_fit_is_reproducible_from_its_seed() -> None:
    a, b = _fit(seed=4), _fit(seed=4)
    X = chain_set(seed=9).S
    np.testing.assert_array_equal(a.q.q(X), b.q.q(X))


@pytest.mark.parametrize(
    ("cfg", "words"),
    [
        ({"gamma": 1.0}, "gamma"),
        ({"bins": 0}, "bins"),
        ({"validation_fraction": 1.0}, "validation_fraction"),
        ({"perturb_copies": -1}, "perturb_copies"),
    ],
)
def test_bad_configs_are_refused(cfg: dict[str, object], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        fit_model(chain_set(), FitConfig(**cfg))  # type: ignore[arg-type]


def test_too_few_expert_episodes_is_refused() -> None:
    with pytest.raises(ValueError, match="at least 2 expert episodes"), warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        fit_model(chain_set(episodes=1))


def test_the_input_width_is_checked() -> None:
    m = _fit()
    with pytest.raises(ValueError, match="rows of 3 features"):
        m.q.q(np.zeros((1, 2)))


def test_a_mode_no_row_took_gets_no_q_and_is_never_chosen() -> None:
    from rstar_exec.learn.selector import LearnedSelector

    ts = chain_set(modes=("DRIVE", "WALK", "SCULL"), try_others=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        m = fit_model(ts)
    assert any("no rows in mode(s) SCULL" in str(w.message) for w in caught)
    assert m.summary.unseen_modes == ("SCULL",) and m.q.regressors[2] is None
    q = m.q.q(ts.S[:5])
    assert np.isneginf(q[:, 2]).all() and np.isfinite(q[:, :2]).all()
    sel = LearnedSelector(m.q, m.modes)
    assert sel.choose(ts.S[:3], 2) in (0, 1)  # leaves it whatever the margin
    with pytest.raises(ValueError, match="no allowed mode has a learned Q"):
        sel.choose(ts.S[:3], None, allowed=[False, False, True])
