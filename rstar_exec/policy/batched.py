"""Batched (N-replica, numpy) forms of every policy, and a factory naming them.

``make_batched_policy`` mirrors :func:`rstar_exec.policy.factory.make_policy`: the same
names and parameters, plus the replica count and one generator per replica.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from rstar_exec.errors import ConfigError
from rstar_exec.policy.batched_bandits import (
    BatchedEpsilonGreedyBandit,
    BatchedNonStationaryBandit,
)
from rstar_exec.policy.batched_rstar import BatchedEpsilonRStar, BatchedRStar
from rstar_exec.policy.factory import RANDOMISED, PolicySpec, _config, _name_and_params

BatchedPolicy = (
    BatchedRStar | BatchedEpsilonRStar | BatchedEpsilonGreedyBandit | BatchedNonStationaryBandit
)


def make_batched_policy(
    spec: PolicySpec | str,
    n: int,
    *,
    lower_bounds: Mapping[str, object] | None = None,
    reference: str | Sequence[str] | None = None,
    actions: Sequence[str] | None = None,
    params: Mapping[str, float] | None = None,
    defaults: Mapping[str, float] | None = None,
    rngs: Sequence[np.random.Generator] | None = None,
) -> BatchedPolicy:
    """Build a batched policy of ``n`` replicas by name (see ``make_policy``).

    Raises:
        ConfigError: as ``make_policy``; also a missing ``rngs`` for a randomised policy.
    """
    name, p = _name_and_params(spec, params, defaults)
    if name in RANDOMISED and rngs is None:
        raise ConfigError(f"policy {name} needs rngs: one seeded Generator per replica")
    if name in ("rstar", "epsilon-rstar") and (lower_bounds is None or reference is None):
        raise ConfigError(f"policy {name} needs lower_bounds and reference")
    if name in ("mab", "mab-nonstationary") and actions is None:
        if lower_bounds is None:
            raise ConfigError(f"policy {name} needs actions (or lower_bounds for their order)")
        actions = tuple(lower_bounds)
    if name == "rstar":
        assert lower_bounds is not None and reference is not None  # checked above
        return BatchedRStar(n, lower_bounds, reference, _config(p), actions)
    if name == "epsilon-rstar":
        assert lower_bounds is not None and reference is not None and rngs is not None
        return BatchedEpsilonRStar(
            n, lower_bounds, reference, _config(p), p["epsilon"], rngs, actions
        )
    assert actions is not None and rngs is not None  # checked above
    if name == "mab":
        return BatchedEpsilonGreedyBandit(n, actions, p["epsilon"], rngs)
    return BatchedNonStationaryBandit(n, actions, p["epsilon"], p["alpha"], rngs)


__all__ = [
    "BatchedEpsilonGreedyBandit",
    "BatchedEpsilonRStar",
    "BatchedNonStationaryBandit",
    "BatchedPolicy",
    "BatchedRStar",
    "make_batched_policy",
]
