"""The MAB baselines of seed 002, scalar form: stationary (eq. 3-5) and non-stationary (eq. 6).

Both act on the reward ``r = -C`` (J/m), explore every action once first, in action order
(the paper's "explore all actions"), then pick ε-greedily (eq. 5). Each consumes exactly
two uniforms per accepted update (``rng.random(2)``: the ε coin, then the index), also
while exploring, so that the batched form replays the same generator stream.

Unexplored actions have the action value 0.0 (the paper's zero initialisation). Ties of
the greedy argmax go to the first action in A.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Self

import numpy as np

from rstar_exec.errors import ConfigError, CostError, StateError
from rstar_exec.policy.config import check_actions, check_epsilon, check_unit_interval
from rstar_exec.policy.generator_state import (
    check_generator,
    generator_from_snapshot,
    generator_snapshot,
)
from rstar_exec.policy.views import ActionView

_INF = math.inf
SNAPSHOT_VERSION = 1


class _Bandit:
    """Shared state and selection of the two ε-greedy bandits."""

    __slots__ = (
        "_actions",
        "_index",
        "_n",
        "_epsilon",
        "_rng",
        "_i",
        "_value",
        "_count",
        "_last_explored",
    )
    _name = ""
    _extra_keys: tuple[str, ...] = ()

    def __init__(self, actions: Sequence[str], epsilon: float, rng: np.random.Generator) -> None:
        self._actions = check_actions(actions)
        self._index = {a: k for k, a in enumerate(self._actions)}
        self._n = len(self._actions)
        self._epsilon = check_epsilon(epsilon)
        self._rng = check_generator(rng)
        self._i = 0  # first unexplored action, in action order
        self._value = [0.0] * self._n  # Q(a), reward units (-J/m)
        self._count = [0] * self._n  # k_a: times a was taken
        self._last_explored = False

    @property
    def action(self) -> str:
        """The action for the next unit step."""
        return self._actions[self._i]

    @property
    def actions(self) -> tuple[str, ...]:
        """The ordered action set A."""
        return self._actions

    @property
    def epsilon(self) -> float:
        """The exploration probability ε."""
        return self._epsilon

    @property
    def q(self) -> Mapping[str, float]:
        """Live read-only view action -> Q(a) in reward units (-J/m; higher is better)."""
        return ActionView(self._index, self._value)

    @property
    def counts(self) -> Mapping[str, int]:
        """Live read-only view action -> k_a, the number of times it was taken."""
        return ActionView(self._index, self._count)

    def _learn(self, i: int, reward: float) -> None:
        raise NotImplementedError

    def update(self, cost: float, state: Sequence[float] | None = None) -> str:
        """Learn r = -cost for the action just taken; return the next action.

        Raises:
            CostError: ``cost`` is NaN, infinite or negative; nothing is changed.
        """
        if not 0.0 <= cost < _INF:
            raise CostError(
                f"measured cost must be a finite number >= 0 J/m, got {cost!r}; "
                "the policy state is unchanged"
            )
        i = self._i
        self._count[i] += 1
        self._learn(i, -float(cost))
        u_coin, u_pick = self._rng.random(2).tolist()
        count = self._count
        if 0 in count:
            # "explore all actions" first, in action order.
            self._i = count.index(0)
            self._last_explored = False
        elif u_coin < self._epsilon:  # eq. 5: uniform draw with probability ε
            self._i = min(int(u_pick * self._n), self._n - 1)
            self._last_explored = True
        else:  # eq. 4: greedy; ties to the first in A
            value = self._value
            best = 0
            for j in range(1, self._n):
                if value[j] > value[best]:
                    best = j
            self._i = best
            self._last_explored = False
        return self._actions[self._i]

    def _extra_snapshot(self) -> dict[str, Any]:
        return {}

    def snapshot(self) -> dict[str, Any]:
        """Return the complete state, generator included, as plain JSON types."""
        snap = {
            "policy": self._name,
            "version": SNAPSHOT_VERSION,
            "actions": list(self._actions),
            "epsilon": self._epsilon,
            "value": list(self._value),
            "count": list(self._count),
            "action": self.action,
            "explored": self._last_explored,
            "rng": generator_snapshot(self._rng),
        }
        snap.update(self._extra_snapshot())
        return snap

    @classmethod
    def _restore(
        cls,
        snap: Mapping[str, Any],
        build: Callable[[Mapping[str, Any], np.random.Generator], Self],
    ) -> Self:
        name = cls._name
        if not isinstance(snap, Mapping) or snap.get("policy") != name:
            raise StateError(f"not a {name} snapshot: {str(snap)[:80]}")
        keys = {
            "policy",
            "version",
            "actions",
            "epsilon",
            "value",
            "count",
            "action",
            "explored",
            "rng",
            *cls._extra_keys,
        }
        unknown = sorted(set(map(str, snap)) - keys)
        if unknown:
            raise StateError(f"{name} snapshot has unknown keys: {', '.join(unknown)}")
        if snap.get("version") != SNAPSHOT_VERSION:
            raise StateError(
                f"{name} snapshot version {snap.get('version')!r} is not {SNAPSHOT_VERSION}"
            )
        try:
            agent = build(snap, generator_from_snapshot(snap["rng"]))
            value, count = snap["value"], snap["count"]
            n = agent._n
            if not (
                isinstance(value, list)
                and isinstance(count, list)
                and len(value) == n == len(count)
            ):
                raise StateError(f"{name} snapshot: value and count must be lists of {n}")
            if not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in value
            ):
                raise StateError(f"{name} snapshot: values must be finite numbers")
            if not all(isinstance(k, int) and not isinstance(k, bool) and k >= 0 for k in count):
                raise StateError(f"{name} snapshot: counts must be integers >= 0")
            if snap["action"] not in agent._index:
                raise StateError(f"{name} snapshot: action {snap['action']!r} is not an action")
        except KeyError as exc:
            raise StateError(f"{name} snapshot lacks {exc}") from None
        except (ConfigError, TypeError) as exc:
            raise StateError(f"{name} snapshot refused: {exc}") from None
        agent._value[:] = [float(v) for v in value]
        agent._count[:] = list(count)
        agent._i = agent._index[snap["action"]]
        agent._last_explored = bool(snap.get("explored", False))
        return agent

    def __repr__(self) -> str:
        return f"{type(self).__name__}(action={self.action!r}, q={dict(self.q)!r})"


class EpsilonGreedyBandit(_Bandit):
    """Stationary ε-greedy MAB: Q(a) is the sample average of r = -C (eq. 3).

    Args:
        actions: the ordered action set A.
        epsilon: exploration probability in [0, 1] (eq. 5).
        rng: a seeded ``numpy.random.Generator`` (owned by this policy from now on).
    """

    __slots__ = ("_total",)
    _name = "mab"
    _extra_keys = ("total",)

    def __init__(self, actions: Sequence[str], epsilon: float, rng: np.random.Generator) -> None:
        super().__init__(actions, epsilon, rng)
        self._total = [0.0] * self._n  # Σ r over the k_a times a was taken

    def _learn(self, i: int, reward: float) -> None:
        # eq. 3: the sum over the count, as written (not the incremental form).
        self._total[i] += reward
        self._value[i] = self._total[i] / self._count[i]

    def _extra_snapshot(self) -> dict[str, Any]:
        return {"total": list(self._total)}

    @classmethod
    def from_snapshot(cls, snap: Mapping[str, Any]) -> EpsilonGreedyBandit:
        """Rebuild from :meth:`snapshot` output."""
        agent = cls._restore(snap, lambda s, rng: cls(s["actions"], s["epsilon"], rng))
        total = snap.get("total")
        if not (
            isinstance(total, list)
            and len(total) == agent._n
            and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in total
            )
        ):
            raise StateError("mab snapshot: total must be a list of finite numbers, one per action")
        agent._total[:] = [float(v) for v in total]
        return agent


class NonStationaryBandit(_Bandit):
    """Non-stationary ε-greedy MAB: Q(a) <- Q(a) + α (r - Q(a)), Q_0 = 0 (eq. 6).

    Args:
        actions: the ordered action set A.
        epsilon: exploration probability in [0, 1] (eq. 5).
        alpha: constant step size, ``0 < alpha <= 1``.
        rng: a seeded ``numpy.random.Generator`` (owned by this policy from now on).
    """

    __slots__ = ("_alpha",)
    _name = "mab-nonstationary"
    _extra_keys = ("alpha",)

    def __init__(
        self, actions: Sequence[str], epsilon: float, alpha: float, rng: np.random.Generator
    ) -> None:
        super().__init__(actions, epsilon, rng)
        self._alpha = check_unit_interval("alpha", alpha, closed_high=True)

    @property
    def alpha(self) -> float:
        """The constant step size α."""
        return self._alpha

    def _learn(self, i: int, reward: float) -> None:
        v = self._value[i]
        self._value[i] = v + self._alpha * (reward - v)  # eq. 6

    def _extra_snapshot(self) -> dict[str, Any]:
        return {"alpha": self._alpha}

    @classmethod
    def from_snapshot(cls, snap: Mapping[str, Any]) -> NonStationaryBandit:
        """Rebuild from :meth:`snapshot` output."""
        return cls._restore(snap, lambda s, rng: cls(s["actions"], s["epsilon"], s["alpha"], rng))
