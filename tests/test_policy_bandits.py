"""Golden traces of the baselines (ε-R*, the two MABs) and the policy factory."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from rstar_exec.errors import ConfigError
from rstar_exec.policy import (
    EpsilonGreedyBandit,
    EpsilonRStar,
    NonStationaryBandit,
    Policy,
    PolicySpec,
    RStar,
    RStarConfig,
    make_policy,
)

BOUNDS = {"DRIVE": 10.0, "INCHWORM": 20.0, "SCULL": 30.0, "WALK": 40.0}
DEFAULTS = {"alpha": 0.5, "delta": 1.0, "lam": 4.0, "rho": 0.5}


def test_stationary_bandit_explores_then_sample_average() -> None:
    b = EpsilonGreedyBandit(("A", "B", "C"), 0.0, np.random.default_rng(0))
    assert b.action == "A"
    # Explore all actions first, in order: A (r=-10) -> B (r=-5) -> C (r=-20).
    assert b.update(10.0) == "B"
    assert b.update(5.0) == "C"
    # All explored; ε = 0: argmax Q = (-10, -5, -20) -> B.
    assert b.update(20.0) == "B"
    # B at 15: eq. 3, Q_B = (-5 - 15) / 2 = -10 = Q_A: tie -> the first in A.
    assert b.update(15.0) == "A"
    assert dict(b.q) == {"A": -10.0, "B": -10.0, "C": -20.0}
    assert dict(b.counts) == {"A": 1, "B": 2, "C": 1}
    # A at 4: Q_A = (-10 - 4) / 2 = -7 -> A.
    assert b.update(4.0) == "A" and b.q["A"] == -7.0


def test_nonstationary_bandit_eq6() -> None:
    b = NonStationaryBandit(("A", "B", "C"), 0.0, 0.5, np.random.default_rng(0))
    # Q_0 = 0; eq. 6 with α = 0.5: Q_A = 0 + 0.5(-10 - 0) = -5; Q_B = -2; Q_C = -1.
    assert [b.update(c) for c in (10.0, 4.0, 2.0)] == ["B", "C", "C"]
    assert dict(b.q) == {"A": -5.0, "B": -2.0, "C": -1.0}
    # C at 6: Q_C = -1 + 0.5(-6 + 1) = -3.5 -> argmax is B (-2).
    assert b.update(6.0) == "B" and b.q["C"] == -3.5


def test_epsilon_one_is_the_uniform_draw_of_eq5() -> None:
    # ε = 1: once all are explored, each action is A[floor(u1 * |A|)], u1 the second uniform
    # of the step's pair; the pair is drawn while exploring too (two uniforms every step).
    b = NonStationaryBandit(tuple(BOUNDS), 1.0, 0.5, np.random.default_rng(42))
    twin = np.random.default_rng(42)
    unexplored_first = ["INCHWORM", "SCULL", "WALK"]
    for step in range(30):
        action = b.update(12.0)
        _, u_pick = twin.random(2)
        expected = unexplored_first[step] if step < 3 else tuple(BOUNDS)[int(u_pick * 4)]
        assert action == expected, step


RSTAR_KEYS = ("policy", "version", "actions", "reference", "config", "q", "lower_bounds", "action")


def test_epsilon_rstar_draws_and_otherwise_follows_rstar() -> None:
    cfg = RStarConfig(**DEFAULTS)
    e = EpsilonRStar(BOUNDS, "DRIVE", cfg, 0.25, np.random.default_rng(3))
    twin = np.random.default_rng(3)
    explored = 0
    for cost in [30.0, 22.0, 22.0, 10.0, 50.0, 12.0, 8.0, 41.0] * 4:
        # A plain R* in ε-R*'s current state gives the greedy choice of this step.
        snap = {k: v for k, v in e.snapshot().items() if k in RSTAR_KEYS}
        r = RStar.from_snapshot({**snap, "policy": "rstar"})
        info = e.step(cost)
        greedy = r.update(cost)
        u_coin, u_pick = twin.random(2)
        if u_coin < 0.25:
            explored += 1
            assert info.explored and info.action == tuple(BOUNDS)[int(u_pick * 4)]
        else:
            assert not info.explored and info.action == greedy
        # The learning part (q, C̄) is R*'s, whatever the draw.
        assert dict(e.q) == dict(r.q) and dict(e.lower_bounds) == dict(r.lower_bounds)
    assert 0 < explored < 32


def test_epsilon_zero_is_rstar() -> None:
    cfg = RStarConfig(**DEFAULTS)
    e = EpsilonRStar(BOUNDS, "DRIVE", cfg, 0.0, np.random.default_rng(3))
    r = RStar(BOUNDS, "DRIVE", cfg)
    for cost in [30.0, 22.0, 22.0, 10.0, 50.0, 12.0, 8.0, 41.0] * 3:
        assert e.update(cost) == r.update(cost)


@pytest.mark.parametrize("name", ["rstar", "epsilon-rstar", "mab", "mab-nonstationary"])
def test_factory_builds_every_name(name: str) -> None:
    p = make_policy(
        name,
        lower_bounds=BOUNDS,
        reference="DRIVE",
        defaults=DEFAULTS,
        params=None if name == "rstar" else {"epsilon": 0.1},
        rng=np.random.default_rng(0),
    )
    assert isinstance(p, Policy)
    assert p.actions == tuple(BOUNDS)
    assert p.snapshot()["policy"] == name
    p.update(12.0, state=[0.1, 0.2])  # the state vector is accepted and ignored


def test_factory_from_spec_and_refusals() -> None:
    spec = PolicySpec(name="epsilon-rstar", epsilon=0.2, alpha=0.3)
    p = make_policy(
        spec, lower_bounds=BOUNDS, reference="WALK", defaults=DEFAULTS, rng=np.random.default_rng(0)
    )
    assert isinstance(p, EpsilonRStar) and p.config.alpha == 0.3 and p.epsilon == 0.2
    assert p.config.lam == 4.0 and p.reference == "WALK"
    with pytest.raises(ConfigError, match="unknown policy 'greedy'"):
        make_policy("greedy", lower_bounds=BOUNDS, reference="DRIVE")
    with pytest.raises(ConfigError, match="policy rstar takes alpha, delta, lam, rho; not epsilon"):
        make_policy(
            "rstar", lower_bounds=BOUNDS, reference="DRIVE", params={**DEFAULTS, "epsilon": 0.1}
        )
    with pytest.raises(ConfigError, match="policy rstar needs rho"):
        make_policy(
            "rstar",
            lower_bounds=BOUNDS,
            reference="DRIVE",
            params={"alpha": 0.1, "delta": 1.0, "lam": 1.0},
        )
    with pytest.raises(ConfigError, match="policy mab needs a seeded"):
        make_policy("mab", lower_bounds=BOUNDS, params={"epsilon": 0.1})
    with pytest.raises(ConfigError, match="policy rstar needs lower_bounds and reference"):
        make_policy("rstar", params=DEFAULTS)
    with pytest.raises(ValidationError, match="Extra inputs are not permitted"):
        PolicySpec.model_validate({"name": "rstar", "gamma": 0.9})
    with pytest.raises(ValidationError, match="less than or equal to 1"):
        PolicySpec.model_validate({"name": "rstar", "alpha": 2.0})
    with pytest.raises(ValidationError, match="finite number"):
        PolicySpec.model_validate({"name": "rstar", "delta": float("inf")})
