"""The learned selector: averaged Q, argmax, the switch margin, on a hand-built Q."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from learn_chain import chain_set

from rstar_exec.learn.model import LearnedQ, fit_model
from rstar_exec.learn.pwc import Binning, PiecewiseConstantQ
from rstar_exec.learn.selector import LearnedSelector


def _hand_q() -> LearnedQ:
    """One feature x (standardised with mean 0, std 1), two bins split at x = 0.

    Q(0, x) = 1 for x < 0, 0 for x >= 0; Q(1, x) = 0 for x < 0, 2 for x >= 0.
    """
    b = Binning(
        keep=np.array([0]),
        mean=np.zeros(1),
        std=np.ones(1),
        low=np.array([-1.0]),
        width=np.array([1.0]),
        bins=2,
    )
    regs = (
        PiecewiseConstantQ.from_parts(b, np.array([[1.0, 0.0]]), 0.0, 1),
        PiecewiseConstantQ.from_parts(b, np.array([[0.0, 2.0]]), 0.0, 1),
    )
    return LearnedQ(("other", "x"), (1,), np.zeros(1), np.ones(1), regs)


SEL = LearnedSelector(_hand_q(), ("DRIVE", "WALK"))


def test_one_sample_is_its_argmax() -> None:
    np.testing.assert_array_equal(SEL.q_values(np.array([9.0, -0.5])), [1.0, 0.0])
    assert SEL.choose(np.array([9.0, -0.5]), None) == 0
    assert SEL.choose(np.array([9.0, 0.5]), None) == 1


def test_q_is_averaged_over_the_samples_of_the_last_primitive() -> None:
    # Samples x = −0.5, −0.5, 0.5: Q̄ = (2/3, 2/3): a tie, to the lowest index;
    # x = −0.5, 0.5: Q̄ = (0.5, 1.0) → WALK by 0.5.
    X3 = np.array([[0.0, -0.5], [0.0, -0.5], [0.0, 0.5]])
    np.testing.assert_allclose(SEL.q_values(X3), [2 / 3, 2 / 3])
    assert SEL.choose(X3, None) == 0
    X2 = np.array([[0.0, -0.5], [0.0, 0.5]])
    np.testing.assert_allclose(SEL.q_values(X2), [0.5, 1.0])
    assert SEL.choose(X2, None) == 1


def test_a_switch_needs_more_than_the_margin() -> None:
    X2 = np.array([[0.0, -0.5], [0.0, 0.5]])  # WALK better by 0.5
    assert LearnedSelector(_hand_q(), ("D", "W"), switch_margin=0.6).choose(X2, 0) == 0
    assert LearnedSelector(_hand_q(), ("D", "W"), switch_margin=0.5).choose(X2, 0) == 0
    assert LearnedSelector(_hand_q(), ("D", "W"), switch_margin=0.4).choose(X2, 0) == 1
    assert LearnedSelector(_hand_q(), ("D", "W"), switch_margin=9.0).choose(X2, 1) == 1


def test_a_mode_not_allowed_is_never_chosen_and_is_left() -> None:
    X = np.array([0.0, 0.5])  # WALK better by 2
    assert SEL.choose(X, None, allowed=[True, False]) == 0
    big = LearnedSelector(_hand_q(), ("D", "W"), switch_margin=9.0)
    assert big.choose(X, 1, allowed=[True, False]) == 0
    with pytest.raises(ValueError, match="at least one"):
        SEL.choose(X, None, allowed=[False, False])


@pytest.mark.parametrize(
    ("args", "words"),
    [
        ((np.zeros((0, 2)), None), "T >= 1"),
        ((np.zeros(3), None), "rows of 2 features"),
        ((np.zeros(2), 2), "not a mode index"),
    ],
)
def test_bad_calls_are_refused(args: tuple[object, object], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        SEL.choose(*args)  # type: ignore[arg-type]


def test_bad_construction_is_refused() -> None:
    with pytest.raises(ValueError, match="switch_margin"):
        LearnedSelector(_hand_q(), ("D", "W"), switch_margin=-1.0)
    with pytest.raises(ValueError, match="3 mode names"):
        LearnedSelector(_hand_q(), ("D", "W", "S"))


@settings(max_examples=60, deadline=None)
@given(
    xs=st.lists(st.floats(-3, 3), min_size=1, max_size=8),
    margin=st.floats(0, 3),
    now=st.sampled_from([None, 0, 1]),
)
def test_the_choice_is_the_averaged_argmax_unless_within_the_margin(xs, margin, now) -> None:
    X = np.column_stack([np.zeros(len(xs)), xs])
    q = SEL.q_values(X)
    got = LearnedSelector(_hand_q(), ("D", "W"), switch_margin=margin).choose(X, now)
    best = int(np.argmax(q))
    if now is None or q[best] - q[now] > margin:
        assert got == best
    else:
        assert got == now


def test_the_selector_of_a_fitted_chain_drives_smooth_and_walks_rough() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        m = fit_model(chain_set(20))
    sel = LearnedSelector(m.q, m.modes, switch_margin=0.1)
    assert sel.feature_names == ("noise", "t", "flat")
    assert sel.choose(np.array([[0.3, -0.7, 2.0], [-0.2, -0.6, 2.0]]), 1) == 0
    assert sel.choose(np.array([[0.3, 0.7, 2.0], [-0.2, 0.6, 2.0]]), 0) == 1
