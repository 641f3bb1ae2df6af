"""Batched policies equal their scalar twins, replica by replica, every step."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.policy import RStarConfig, make_policy
from rstar_exec.policy.batched import make_batched_policy
from rstar_exec.policy.uniform_stream import UniformStream

NAMES = ("DRIVE", "INCHWORM", "SCULL", "WALK", "M4")
POLICIES = ("rstar", "epsilon-rstar", "mab", "mab-nonstationary")


def _assert_lockstep(
    name: str,
    bounds: list[dict[str, float]],
    refs: list[str],
    params: dict,
    seeds: list[int],
    costs: np.ndarray,
    valid: np.ndarray | None,
    buffer_steps: int | None = None,
) -> None:
    n = len(refs)
    actions = tuple(bounds[0])
    scalars = [
        make_policy(
            name,
            lower_bounds=bounds[k],
            reference=refs[k],
            params=params,
            rng=np.random.default_rng(seeds[k]),
        )
        for k in range(n)
    ]
    per_replica = {m: np.array([b[m] for b in bounds]) for m in actions}
    batch = make_batched_policy(
        name,
        n,
        lower_bounds=per_replica,
        reference=refs,
        actions=actions,
        params=params,
        rngs=[np.random.default_rng(s) for s in seeds],
    )
    if buffer_steps is not None and hasattr(batch, "_stream"):
        batch._stream = UniformStream(
            [np.random.default_rng(s) for s in seeds], buffer_steps=buffer_steps
        )
    for t in range(costs.shape[0]):
        for k in range(n):
            if valid is None or valid[t, k]:
                scalars[k].update(float(costs[t, k]))
        batch.update(costs[t], None if valid is None else valid[t])
        got = [batch.action_names[i] for i in batch.actions]
        assert got == [s.action for s in scalars], f"step {t}"
        assert batch.q.tolist() == [[s.q[m] for m in actions] for s in scalars], f"step {t}"
        if name in ("rstar", "epsilon-rstar"):
            assert batch.lower_bounds.tolist() == [
                [s.lower_bounds[m] for m in actions] for s in scalars
            ], f"step {t}"
        else:
            assert batch.counts.tolist() == [[s.counts[m] for m in actions] for s in scalars]


@st.composite
def scenarios(draw: st.DrawFn) -> tuple:
    name = draw(st.sampled_from(POLICIES))
    n = draw(st.integers(1, 5))
    a = draw(st.integers(2, 5))
    steps = draw(st.integers(1, 40))
    grid = st.one_of(st.integers(1, 60).map(float), st.floats(0.5, 100.0))
    bounds = [{NAMES[j]: draw(grid) for j in range(a)} for _ in range(n)]
    refs = [draw(st.sampled_from(NAMES[:a])) for _ in range(n)]
    params = {
        "alpha": draw(st.floats(0.05, 1.0)),
        "delta": draw(st.floats(0.1, 10.0)),
        "lam": draw(st.floats(0.1, 20.0)),
        "rho": draw(st.floats(0.01, 0.99)),
        "epsilon": draw(st.floats(0.0, 1.0)),
    }
    keep = {
        "rstar": ("alpha", "delta", "lam", "rho"),
        "epsilon-rstar": tuple(params),
        "mab": ("epsilon",),
        "mab-nonstationary": ("epsilon", "alpha"),
    }[name]
    params = {k: params[k] for k in keep}
    cost = st.one_of(st.integers(0, 80).map(float), st.floats(0.0, 120.0))
    costs = np.array([[draw(cost) for _ in range(n)] for _ in range(steps)])
    valid = None
    if draw(st.booleans()):
        valid = np.array([[draw(st.booleans()) for _ in range(n)] for _ in range(steps)])
        costs = np.where(valid, costs, np.nan)  # a dropout has no cost to give
    seeds = [draw(st.integers(0, 2**32)) for _ in range(n)]
    buffer_steps = draw(st.sampled_from([None, 1, 2, 3]))
    return name, bounds, refs, params, seeds, costs, valid, buffer_steps


@given(scenarios())
def test_batched_equals_scalar(case: tuple) -> None:
    _assert_lockstep(*case)


@pytest.mark.parametrize("name", POLICIES)
def test_batched_equals_scalar_long_streams_with_dropouts(name: str) -> None:
    g = np.random.default_rng(7)
    n, steps = 24, 400
    bounds = [{"DRIVE": 12.0, "INCHWORM": 45.0, "SCULL": 70.0, "WALK": 140.0}] * n
    refs = [("DRIVE", "WALK", "SCULL")[k % 3] for k in range(n)]
    params = {
        "rstar": {"alpha": 0.1, "delta": 3.0, "lam": 5.0, "rho": 0.05},
        "epsilon-rstar": {"alpha": 0.1, "delta": 3.0, "lam": 5.0, "rho": 0.05, "epsilon": 0.1},
        "mab": {"epsilon": 0.1},
        "mab-nonstationary": {"epsilon": 0.1, "alpha": 0.2},
    }[name]
    nominal = g.choice([12.0, 45.0, 70.0, 140.0, 88.0, 300.0], size=(steps, n))
    costs = np.abs(nominal + g.normal(0.0, 4.0, size=(steps, n)))
    valid = g.random((steps, n)) > 0.15
    _assert_lockstep(name, bounds, refs, params, list(range(n)), costs, valid)


@pytest.mark.parametrize(
    "bit_generator",
    [np.random.PCG64, np.random.PCG64DXSM, np.random.Philox, np.random.SFC64, np.random.MT19937],
)
def test_chunked_uniforms_equal_pairwise_draws(bit_generator) -> None:  # noqa: ANN001
    # The premise of UniformStream: random(2) k times == random(2k) from the same state.
    a = np.random.Generator(bit_generator(12345))
    b = np.random.Generator(bit_generator(12345))
    pairs = np.concatenate([a.random(2) for _ in range(50)])
    assert pairs.tolist() == b.random(100).tolist()


def test_uniform_stream_skips_nothing_for_sitting_out_replicas() -> None:
    stream = UniformStream([np.random.default_rng(s) for s in (1, 2)], buffer_steps=2)
    twins = [np.random.default_rng(s) for s in (1, 2)]
    pattern = [(True, True), (False, True), (True, False), (True, True), (False, True)] * 3
    for row in pattern:
        valid = np.array(row)
        u = stream.draw(valid)
        for k in range(2):
            if row[k]:
                assert u[:, k].tolist() == twins[k].random(2).tolist()


def test_batched_rstar_figures_match_golden() -> None:
    # The hand-computed slip of test_policy_golden, in batched form with one dropout.
    cfg = {"alpha": 0.5, "delta": 1.0, "lam": 4.0, "rho": 0.5}
    bounds = {"DRIVE": 10.0, "INCHWORM": 20.0, "SCULL": 30.0, "WALK": 40.0}
    b = make_batched_policy("rstar", 2, lower_bounds=bounds, reference="DRIVE", params=cfg)
    b.update(np.array([30.0, 30.0]), valid=np.array([True, False]))
    assert b.actions.tolist() == [1, 0]
    assert b.q.tolist() == [[8.0, 0.0, 0.0, 0.0], [-4.0, 0.0, 0.0, 0.0]]
    assert RStarConfig(**cfg) == b.config
