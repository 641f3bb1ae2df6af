"""Hypothesis properties of R* from docs/algorithms.md, and a stateful test against a tiny model."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import assume, example, given, note
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

from rstar_exec.errors import CostError
from rstar_exec.policy import (
    EpsilonGreedyBandit,
    EpsilonRStar,
    NonStationaryBandit,
    RStar,
    RStarConfig,
    policy_from_snapshot,
)

NAMES = ("DRIVE", "INCHWORM", "SCULL", "WALK", "M4", "M5")

configs = st.builds(
    RStarConfig,
    alpha=st.floats(0.01, 1.0),
    delta=st.floats(0.01, 30.0),
    lam=st.floats(0.01, 100.0),
    rho=st.floats(0.01, 0.99),
)
# Integer-valued bounds and costs make ties (in q and in C̄) frequent.
bound_values = st.one_of(st.integers(1, 200).map(float), st.floats(0.5, 300.0))
cost_values = st.one_of(st.integers(0, 300).map(float), st.floats(0.0, 400.0))


@st.composite
def agents(draw: st.DrawFn, cfg: st.SearchStrategy[RStarConfig] = configs) -> RStar:
    n = draw(st.integers(2, 6))
    bounds = {NAMES[k]: draw(bound_values) for k in range(n)}
    return RStar(bounds, draw(st.sampled_from(NAMES[:n])), draw(cfg))


def model_step(
    q: dict, lb: dict, a: str, ref: str, cfg: RStarConfig, cost: float, order: tuple[str, ...]
) -> str:
    """docs/algorithms.md steps 1-5, written plainly: the model the implementation is held to."""
    dev = cost - lb[a]
    c = {m: (-cfg.lam if m == ref else 0.0) for m in order}
    c[a] = dev if abs(dev) > cfg.delta else 0.0
    lb[a] = lb[a] - cfg.rho * max(lb[a] - cost, 0.0)
    for m in order:
        q[m] = q[m] + cfg.alpha * (c[m] - q[m])
    active = [m for m in order if lb[m] <= cost or m == ref]
    return min(active, key=lambda m: (q[m], lb[m], m != a, order.index(m)))


@given(agents(), st.lists(cost_values, min_size=1, max_size=60))
def test_bounds_never_increase_and_stay_within(agent: RStar, costs: list[float]) -> None:
    for cost in costs:
        taken = agent.action
        before = dict(agent.lower_bounds)
        info = agent.step(cost)
        after = dict(agent.lower_bounds)
        # eq. 19: C̄_{t+1}(a_t) in [min(C, C̄_t(a_t)), C̄_t(a_t)]; all other bounds unchanged.
        assert min(cost, before[taken]) <= after[taken] <= before[taken]
        assert all(after[m] == before[m] for m in before if m != taken)
        assert info.new_bound == after[taken]
        assert (info.previous_bound is None) == (after[taken] == before[taken])


@given(agents(), st.lists(cost_values, min_size=1, max_size=60))
@example(
    RStar(
        {"DRIVE": 10.0, "INCHWORM": 20.0},
        "DRIVE",
        RStarConfig(alpha=0.5, delta=1.0, lam=4.0, rho=0.5),
    ),
    [15.0, 15.0],
)
def test_chosen_action_is_in_the_active_set(agent: RStar, costs: list[float]) -> None:
    for cost in costs:
        action = agent.update(cost)
        # eq. 18: never an action expected to cost more than what is measured now.
        assert agent.lower_bounds[action] <= cost or action == agent.reference


@given(agents(), st.lists(cost_values, min_size=1, max_size=60))
def test_q_signs_and_forgetting(agent: RStar, costs: list[float]) -> None:
    ref, lam = agent.reference, agent.config.lam
    fell_below = dict.fromkeys(agent.actions, False)
    for cost in costs:
        taken = agent.action
        fell_below[taken] |= cost - agent.lower_bounds[taken] < -agent.config.delta
        q_ref = agent.q[ref]
        agent.update(cost)
        for m in agent.actions:
            if m != ref and not fell_below[m]:
                assert agent.q[m] >= 0.0
        if taken != ref:  # q(a') moves monotonically toward -λ while a' is not taken
            tol = 1e-12 * (1.0 + lam + abs(q_ref))
            lo, hi = sorted((q_ref, -lam))
            assert lo - tol <= agent.q[ref] <= hi + tol
            assert abs(agent.q[ref] + lam) <= abs(q_ref + lam) + tol


@given(
    agents(
        st.builds(
            RStarConfig,
            alpha=st.floats(0.01, 0.95),
            delta=st.floats(0.01, 30.0),
            lam=st.floats(0.01, 100.0),
            rho=st.floats(0.01, 0.99),
        )
    ),
    st.lists(st.floats(-0.99, 0.99), min_size=1, max_size=200),
)
def test_in_band_costs_keep_the_reference(agent: RStar, offsets: list[float]) -> None:
    cfg = agent.config
    # q(a') = -λ (1 - α)^k < 0 in exact arithmetic; in floats it underflows to 0 after
    # ln(1e-300 / λ) / ln(1 - α) steps, where a tie could go to a cheaper active mode.
    horizon = math.log(1e-300 / cfg.lam) / math.log(1.0 - cfg.alpha)
    offsets = offsets[: int(horizon)]
    ref = agent.reference
    for u in offsets:
        cost = agent.lower_bounds[ref] + u * cfg.delta  # within δ of C̄_t(a')
        assume(cost >= 0.0)
        assert agent.update(cost) == ref
    assert agent.q[ref] < 0.0


@given(
    alpha=st.floats(0.01, 0.99),
    lam=st.floats(0.1, 100.0),
    delta=st.floats(0.1, 10.0),
    excess=st.floats(1e-3, 500.0),
    frac=st.floats(0.01, 1.0),
    ref_bound=st.floats(5.0, 200.0),
)
def test_latch_release_closed_form(
    alpha: float, lam: float, delta: float, excess: float, frac: float, ref_bound: float
) -> None:
    d = delta + excess  # constant deviation d > δ
    cost = ref_bound + d
    ratio = d / (d + lam)
    # Smallest k with (1 - α)^k < d / (d + λ).
    k = max(1, math.ceil(math.log(ratio) / math.log(1.0 - alpha)))
    while (1.0 - alpha) ** k >= ratio:
        k += 1
    while k > 1 and (1.0 - alpha) ** (k - 1) < ratio:
        k -= 1
    assume(k <= 3000)
    # Stay clear of the boundary, where float rounding decides.
    assume(abs((1.0 - alpha) ** k - ratio) > 1e-9 and abs((1.0 - alpha) ** (k - 1) - ratio) > 1e-9)
    # ALT is in the active set (C̄ <= C) with q = 0; DEAR is not (C̄ > C).
    agent = RStar(
        {"REF": ref_bound, "ALT": frac * cost, "DEAR": cost + 1.0},
        "REF",
        RStarConfig(alpha=alpha, delta=delta, lam=lam, rho=0.5),
    )
    note(f"k={k}")
    for step in range(1, k + 1):
        action = agent.update(cost)
        if step < k:
            assert action == "REF", step
    assert action == "ALT"  # left at exactly step k, for the cheaper active mode


def _policy_of(kind: int, agent: RStar, seed: int, epsilon: float):  # noqa: ANN202
    rng = np.random.default_rng(seed)
    if kind == 0:
        return agent
    if kind == 1:
        return EpsilonRStar(agent.lower_bounds, agent.reference, agent.config, epsilon, rng)
    if kind == 2:
        return EpsilonGreedyBandit(agent.actions, epsilon, rng)
    return NonStationaryBandit(agent.actions, epsilon, agent.config.alpha, rng)


@given(
    st.integers(0, 3),
    agents(),
    st.integers(0, 2**32),
    st.floats(0.0, 1.0),
    st.lists(cost_values, min_size=2, max_size=40),
    st.data(),
)
def test_snapshots_round_trip(
    kind: int, agent: RStar, seed: int, epsilon: float, costs: list[float], data: st.DataObject
) -> None:
    policy = _policy_of(kind, agent, seed, epsilon)
    split = data.draw(st.integers(0, len(costs)))
    for c in costs[:split]:
        policy.update(c)
    text = json.dumps(policy.snapshot(), allow_nan=False)
    twin = policy_from_snapshot(json.loads(text))
    assert type(twin) is type(policy) and json.dumps(twin.snapshot()) == text
    for c in costs[split:]:
        assert policy.update(c) == twin.update(c)
        assert policy.snapshot() == twin.snapshot()


class RStarAgainstModel(RuleBasedStateMachine):
    """R* against :func:`model_step`, with restores from JSON and refused costs mixed in."""

    @initialize(agent=agents())
    def start(self, agent: RStar) -> None:
        self.agent = agent
        self.q = dict(agent.q)
        self.lb = dict(agent.lower_bounds)
        self.a = agent.action

    @rule(cost=cost_values)
    def update(self, cost: float) -> None:
        self.a = model_step(
            self.q,
            self.lb,
            self.a,
            self.agent.reference,
            self.agent.config,
            cost,
            self.agent.actions,
        )
        assert self.agent.update(cost) == self.a

    @rule()
    def restore(self) -> None:
        self.agent = RStar.from_snapshot(json.loads(json.dumps(self.agent.snapshot())))

    @rule(cost=st.sampled_from([math.nan, math.inf, -1.0]))
    def refused(self, cost: float) -> None:
        try:
            self.agent.update(cost)
        except CostError:
            return
        raise AssertionError("bad cost accepted")

    @invariant()
    def same_state(self) -> None:
        if hasattr(self, "agent"):
            assert dict(self.agent.q) == self.q
            assert dict(self.agent.lower_bounds) == self.lb
            assert self.agent.action == self.a


TestRStarAgainstModel = RStarAgainstModel.TestCase
