"""Config and input validation: each bad value its own clear error, nothing changed."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rstar_exec.errors import ConfigError, CostError, StateError
from rstar_exec.policy import (
    EpsilonGreedyBandit,
    EpsilonRStar,
    NonStationaryBandit,
    RStar,
    RStarConfig,
    policy_from_snapshot,
)
from rstar_exec.policy.batched import BatchedEpsilonRStar, BatchedRStar, make_batched_policy

BOUNDS = {"DRIVE": 12.0, "INCHWORM": 45.0, "SCULL": 70.0, "WALK": 140.0}
GOOD = {"alpha": 0.1, "delta": 3.0, "lam": 5.0, "rho": 0.05}


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("alpha", 0.0, r"alpha must be in \(0, 1\], got 0.0"),
        ("alpha", 1.5, r"alpha must be in \(0, 1\], got 1.5"),
        ("alpha", -0.1, r"alpha must be in \(0, 1\]"),
        ("alpha", math.nan, r"alpha must be finite, got nan"),
        ("delta", 0.0, r"delta must be a finite number > 0, got 0.0"),
        ("delta", -1.0, r"delta must be a finite number > 0"),
        ("delta", math.inf, r"delta must be finite, got inf"),
        ("lam", 0.0, r"lam \(lambda\) must be a finite number > 0, got 0.0"),
        ("lam", -2.0, r"lam \(lambda\) must be a finite number > 0"),
        ("rho", 0.0, r"rho must be in \(0, 1\), got 0.0"),
        ("rho", 1.0, r"rho must be in \(0, 1\), got 1.0"),
        ("rho", "0.1", r"rho must be a number, got '0.1'"),
        ("alpha", True, r"alpha must be a number, got True"),
    ],
)
def test_config_each_bad_value_its_own_message(field: str, value: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        RStarConfig(**{**GOOD, field: value})


def test_config_is_frozen_and_converts_ints() -> None:
    cfg = RStarConfig(alpha=1, delta=3, lam=5, rho=0.5)
    assert isinstance(cfg.delta, float) and cfg.alpha == 1.0
    with pytest.raises(AttributeError):
        cfg.alpha = 0.5  # type: ignore[misc]


@pytest.mark.parametrize(
    ("bounds", "message"),
    [
        ({}, "actions must not be empty"),
        ({**BOUNDS, "WALK": 0.0}, "lower bound of WALK must be a finite number > 0, got 0.0"),
        ({**BOUNDS, "SCULL": -3.0}, "lower bound of SCULL must be a finite number > 0"),
        ({**BOUNDS, "DRIVE": math.inf}, "lower bound of DRIVE must be finite, got inf"),
        ({**BOUNDS, "DRIVE": math.nan}, "lower bound of DRIVE must be finite, got nan"),
        ({**BOUNDS, "DRIVE": None}, "lower bound of DRIVE must be a number, got None"),
    ],
)
def test_lower_bounds_refused(bounds: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        RStar(lower_bounds=bounds, reference="DRIVE", config=RStarConfig(**GOOD))


def test_reference_and_actions_refused() -> None:
    cfg = RStarConfig(**GOOD)
    with pytest.raises(
        ConfigError, match="reference must be one of DRIVE, INCHWORM, SCULL, WALK; got 'SWIM'"
    ):
        RStar(lower_bounds=BOUNDS, reference="SWIM", config=cfg)
    with pytest.raises(ConfigError, match="lower_bounds has no value for: WALK"):
        RStar({k: v for k, v in BOUNDS.items() if k != "WALK"}, "DRIVE", cfg, actions=tuple(BOUNDS))
    with pytest.raises(ConfigError, match="lower_bounds names modes not in actions: WALK"):
        RStar(BOUNDS, "DRIVE", cfg, actions=("DRIVE", "INCHWORM", "SCULL"))
    with pytest.raises(ConfigError, match="duplicate actions: DRIVE"):
        RStar(BOUNDS, "DRIVE", cfg, actions=("DRIVE", "DRIVE", "INCHWORM", "SCULL", "WALK"))
    with pytest.raises(ConfigError, match="config must be an RStarConfig"):
        RStar(BOUNDS, "DRIVE", GOOD)  # type: ignore[arg-type]


def _policies() -> list:
    cfg = RStarConfig(**GOOD)
    return [
        RStar(BOUNDS, "DRIVE", cfg),
        EpsilonRStar(BOUNDS, "DRIVE", cfg, 0.3, np.random.default_rng(1)),
        EpsilonGreedyBandit(tuple(BOUNDS), 0.3, np.random.default_rng(2)),
        NonStationaryBandit(tuple(BOUNDS), 0.3, 0.2, np.random.default_rng(3)),
    ]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -0.5, -1e-300])
@pytest.mark.parametrize("index", range(4))
def test_bad_cost_refused_and_state_unchanged(bad: float, index: int) -> None:
    policy = _policies()[index]
    for c in (30.0, 50.0, 12.0):
        policy.update(c)
    before = json.dumps(policy.snapshot())
    with pytest.raises(CostError, match="measured cost must be a finite number >= 0 J/m"):
        policy.update(bad)
    assert json.dumps(policy.snapshot()) == before


def test_zero_cost_is_accepted() -> None:
    a = _policies()[0]
    a.update(0.0)
    assert a.lower_bounds["DRIVE"] == 12.0 - 0.05 * 12.0


def test_views_are_read_only_and_live() -> None:
    a = _policies()[0]
    q = a.q
    with pytest.raises(TypeError):
        q["DRIVE"] = 1.0  # type: ignore[index]
    a.update(88.0)
    assert q["DRIVE"] == a.q["DRIVE"] != -5.0
    assert list(a.lower_bounds) == list(BOUNDS)


@pytest.mark.parametrize(
    ("epsilon", "message"),
    [
        (-0.1, r"epsilon must be in \[0, 1\]"),
        (1.1, r"epsilon must be in \[0, 1\]"),
        (math.nan, "epsilon must be finite"),
    ],
)
def test_epsilon_refused(epsilon: float, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        EpsilonGreedyBandit(("A", "B"), epsilon, np.random.default_rng(0))


def test_rng_refused() -> None:
    with pytest.raises(ConfigError, match="rng must be a seeded numpy.random.Generator"):
        EpsilonGreedyBandit(("A", "B"), 0.1, np.random.RandomState(0))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="alpha must be in"):
        NonStationaryBandit(("A", "B"), 0.1, 0.0, np.random.default_rng(0))


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda s: s.update(policy="nope"), "not a policy snapshot"),
        (lambda s: s.update(version=2), "version 2 is not 1"),
        (lambda s: s.update(extra=1), "unknown keys: extra"),
        (lambda s: s.pop("q"), "lacks 'q'"),
        (lambda s: s.update(q=[0.0]), "lists of one length"),
        (lambda s: s.update(q=[0.0, None, 0.0, 0.0]), "q values must be finite numbers"),
        (lambda s: s.update(action="SWIM"), "action 'SWIM' is not an action"),
        (lambda s: s["config"].update(rho=2.0), r"rho must be in \(0, 1\)"),
        (lambda s: s.update(lower_bounds=[12.0, -1.0, 70.0, 140.0]), "lower bound of INCHWORM"),
    ],
)
def test_bad_snapshot_refused(mutate, message: str) -> None:  # noqa: ANN001
    snap = _policies()[0].snapshot()
    mutate(snap)
    with pytest.raises(StateError, match=message):
        policy_from_snapshot(snap)


def test_bad_generator_state_refused() -> None:
    snap = _policies()[1].snapshot()
    snap["rng"] = {"bit_generator": "Evil", "state": {}}
    with pytest.raises(StateError, match="not a supported bit generator"):
        policy_from_snapshot(snap)
    snap["rng"] = {"bit_generator": "PCG64", "state": "x"}
    with pytest.raises(StateError, match="random generator state refused"):
        policy_from_snapshot(snap)


def test_batched_refuses_bad_costs_and_changes_nothing() -> None:
    cfg = RStarConfig(**GOOD)
    b = BatchedRStar(3, BOUNDS, "DRIVE", cfg)
    b.update(np.array([30.0, 88.0, 12.0]))
    q, lb, a = b.q.copy(), b.lower_bounds.copy(), b.actions.copy()
    with pytest.raises(CostError, match=r"replica 1: measured cost .* got nan"):
        b.update(np.array([30.0, np.nan, 12.0]))
    with pytest.raises(CostError, match=r"costs must have shape \(3,\)"):
        b.update(np.array([30.0, 12.0]))
    with pytest.raises(CostError, match="valid must be a bool array"):
        b.update(np.array([30.0, 1.0, 12.0]), valid=np.array([1, 0, 1]))
    assert (b.q == q).all() and (b.lower_bounds == lb).all() and (b.actions == a).all()
    # A dropped-out replica's cost is not looked at.
    b.update(np.array([30.0, np.nan, 12.0]), valid=np.array([True, False, True]))
    assert b.q[1].tolist() == q[1].tolist()
    with pytest.raises(ValueError, match="read-only"):
        b.q[0, 0] = 1.0


def test_batched_construction_refused() -> None:
    cfg = RStarConfig(**GOOD)
    with pytest.raises(ConfigError, match="n \\(replicas\\) must be an int >= 1"):
        BatchedRStar(0, BOUNDS, "DRIVE", cfg)
    with pytest.raises(ConfigError, match="lower bound of SCULL \\(replica 2\\)"):
        BatchedRStar(3, {**BOUNDS, "SCULL": np.array([1.0, 2.0, -1.0])}, "DRIVE", cfg)
    with pytest.raises(ConfigError, match="reference must be one mode or 3 modes"):
        BatchedRStar(3, BOUNDS, ["DRIVE", "WALK"], cfg)
    with pytest.raises(ConfigError, match="rngs must hold 2 generators"):
        BatchedEpsilonRStar(2, BOUNDS, "DRIVE", cfg, 0.1, [np.random.default_rng(0)])
    shared = np.random.default_rng(0)
    with pytest.raises(ConfigError, match="distinct generators"):
        BatchedEpsilonRStar(2, BOUNDS, "DRIVE", cfg, 0.1, [shared, shared])
    with pytest.raises(ConfigError, match="policy mab needs rngs"):
        make_batched_policy("mab", 2, actions=("A", "B"), params={"epsilon": 0.1})
