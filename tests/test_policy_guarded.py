"""GUARDED (R* inside the terrain model's permitted set): properties and a hand-computed case.

docs/algorithms.md ("GUARDED") states the rule and these properties: a forbidden mode is
never chosen; with every mode permitted GUARDED is R* exactly (decisions, q, learned
bounds, float for float); the seed 002 bound holds on the permitted modes (the mode chosen
has ``C̄ ≤ C`` or is the effective reference); a forbidden reference sends R* to the
model's first permitted mode, latched, until the reference is permitted again.
"""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_policy_properties import NAMES, bound_values, configs, cost_values

from rstar_exec.errors import CostError
from rstar_exec.policy import RStar, RStarConfig
from rstar_exec.policy.guarded import GuardedRStar, GuardedState, enter, initial, step


@st.composite
def setups(draw: st.DrawFn) -> tuple[dict[str, float], str, RStarConfig]:
    n = draw(st.integers(2, 6))
    bounds = {NAMES[k]: draw(bound_values) for k in range(n)}
    return bounds, draw(st.sampled_from(NAMES[:n])), draw(configs)


@st.composite
def permitted_sets(draw: st.DrawFn, n: int) -> tuple[bool, ...]:
    mask = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    if not any(mask):
        mask[draw(st.integers(0, n - 1))] = True
    return tuple(mask)


@given(setups(), st.lists(cost_values, min_size=1, max_size=60), st.randoms())
def test_with_everything_permitted_guarded_is_rstar_exactly(setup, costs, rnd) -> None:
    bounds, ref, cfg = setup
    rstar = RStar(bounds, ref, cfg)
    guarded = GuardedRStar(RStar(bounds, ref, cfg))
    n = len(bounds)
    everything = (True,) * n
    assert guarded.enter(everything, tuple(range(n))) == rstar.action
    for cost in costs:
        rank = tuple(rnd.sample(range(n), n))  # the model's ranking is irrelevant then
        assert guarded.update(cost, everything, rank) == rstar.update(cost)
        assert guarded.q == dict(rstar.q)  # float for float, not approximately
        assert guarded.lower_bounds == dict(rstar.lower_bounds)
        assert guarded.guard is None


@given(setups(), st.data())
def test_never_a_forbidden_mode_and_the_bound_holds_on_the_permitted(setup, data) -> None:
    bounds, ref, cfg = setup
    n = len(bounds)
    g = GuardedRStar(RStar(bounds, ref, cfg))
    r = g.actions.index(ref)
    first = data.draw(permitted_sets(n))
    g.enter(first, tuple(range(n)))
    assert first[g.state.action]
    for _ in range(data.draw(st.integers(1, 40))):
        cost = data.draw(cost_values)
        permitted = data.draw(permitted_sets(n))
        rank = tuple(data.draw(st.permutations(range(n))))
        before = g.state
        g.update(cost, permitted, rank)
        s = g.state
        assert permitted[s.action]  # never a forbidden mode
        effective = r if s.guard is None else s.guard
        assert permitted[effective]
        # seed 002's bound, on the permitted modes: the chosen mode's C̄ <= C, or it is
        # the effective reference (a', or the guard mode while a' is forbidden)
        assert s.lower_bounds[s.action] <= cost or s.action == effective
        # bounds never increase; only the action taken moves
        for j in range(n):
            assert s.lower_bounds[j] <= before.lower_bounds[j]
            if j != before.action:
                assert s.lower_bounds[j] == before.lower_bounds[j]
        # the guard is engaged exactly while a' is forbidden
        assert (s.guard is None) == permitted[r]


@given(setups(), st.data())
def test_a_forbidden_reference_latches_on_the_models_first_permitted(setup, data) -> None:
    bounds, ref, cfg = setup
    n = len(bounds)
    r = list(bounds).index(ref)
    rank = tuple(data.draw(st.permutations(range(n))))
    others = [j for j in range(n) if j != r]
    allowed = data.draw(st.lists(st.sampled_from(others), min_size=1, unique=True))
    permitted = tuple(j in allowed for j in range(n))
    s = step(
        initial(list(bounds.values()), r, cfg.lam), data.draw(cost_values), permitted, rank, r, cfg
    )
    g = next(j for j in rank if permitted[j])
    assert (s.action, s.guard, s.q[g]) == (g, g, -cfg.lam)
    # it stays there while it is permitted and a' is not, whatever the costs say
    # (R* may still leave it for a cheaper permitted mode: the latch can be released)
    for _ in range(5):
        s = step(s, data.draw(cost_values), permitted, rank, r, cfg)
        assert s.guard == g and permitted[s.action]
    # a' permitted again: back to a', latched
    back = step(s, data.draw(cost_values), (True,) * n, rank, r, cfg)
    assert (back.action, back.guard, back.q[r]) == (r, None, -cfg.lam)


def test_golden_case_by_hand() -> None:
    """Two modes, DRIVE reference, α 0.5, δ 1, λ 2, ρ 0.5, bounds 10 and 20 J/m.

    Step 1, cost 30 in DRIVE, INCHWORM forbidden: dev 20 > δ, c(D) = 20; C̄(D) stays 10
    (30 > 10); q(D) = -2 + 0.5 (20 + 2) = 9, q(I) = 0. R* alone would go to INCHWORM
    (C̄ 20 <= 30, q 0 < 9); GUARDED keeps DRIVE (I ∩ P = {D}).
    Step 2, cost 30, DRIVE forbidden, rank (I, D): the guard engages on INCHWORM:
    q(D) = 9 + 0.5 (20 - 9) = 14.5, q(I) = 0 + 0.5 (0 - 0) = 0, then q(I) = -λ = -2.
    Step 3, cost 15 in INCHWORM, DRIVE still forbidden: dev -5, c(I) = -5, C̄(I) = 20 -
    0.5 (20 - 15) = 17.5; q(I) = -2 + 0.5 (-5 + 2) = -3.5; q(D) = 14.5 + 0.5 (0 - 14.5)
    = 7.25 (the guard is the reference in force: D gets no -λ pull). Stays INCHWORM.
    Step 4, cost 15, both permitted: released, back to DRIVE with q(D) = -2.
    """
    cfg = RStarConfig(alpha=0.5, delta=1.0, lam=2.0, rho=0.5)
    s = initial([10.0, 20.0], 0, cfg.lam)
    s = step(s, 30.0, (True, False), (1, 0), 0, cfg)
    assert s == GuardedState((9.0, 0.0), (10.0, 20.0), 0, None)
    assert RStar({"D": 10.0, "I": 20.0}, "D", cfg).update(30.0) == "I"
    s = step(s, 30.0, (False, True), (1, 0), 0, cfg)
    assert s == GuardedState((14.5, -2.0), (10.0, 20.0), 1, 1)
    s = step(s, 15.0, (False, True), (1, 0), 0, cfg)
    assert s == GuardedState((7.25, -3.5), (10.0, 17.5), 1, 1)
    s = step(s, 15.0, (True, True), (1, 0), 0, cfg)
    assert s.action == 0 and s.guard is None and s.q[0] == -2.0


def test_enter_applies_the_gate_before_the_first_step() -> None:
    cfg = RStarConfig(alpha=0.5, delta=1.0, lam=2.0, rho=0.5)
    s = initial([10.0, 20.0, 30.0], 0, cfg.lam)
    assert enter(s, 0, (True, True, True), (2, 1, 0), cfg.lam) == s
    e = enter(s, 0, (False, True, True), (2, 1, 0), cfg.lam)
    assert (e.action, e.guard, e.q) == (2, 2, (-2.0, 0.0, -2.0))


def test_nothing_permitted_and_a_bad_cost_are_refused() -> None:
    cfg = RStarConfig(alpha=0.5, delta=1.0, lam=2.0, rho=0.5)
    s = initial([10.0, 20.0], 0, cfg.lam)
    with pytest.raises(ValueError, match="operator"):
        step(s, 5.0, (False, False), (0, 1), 0, cfg)
    with pytest.raises(CostError):
        step(s, float("nan"), (True, True), (0, 1), 0, cfg)
