"""The MAB baselines over N replicas in lockstep (numpy, A × N inside, (N, A) views).

Replica ``n`` follows exactly the scalar bandit fed the same costs and given the twin of
``rngs[n]``: explore every action once in action order, then ε-greedy (eq. 5) with the
greedy ties to the first action in A; two uniforms per accepted step. ``valid[n] = False``
is a dropout: no learning, no action change, no random draw.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rstar_exec.errors import ConfigError
from rstar_exec.policy.batched_rstar import _readonly, check_costs
from rstar_exec.policy.config import check_actions, check_epsilon, check_unit_interval
from rstar_exec.policy.uniform_stream import UniformStream


class _BatchedBandit:
    """Shared state and ε-greedy selection of the two batched bandits."""

    def __init__(
        self,
        n: int,
        actions: Sequence[str],
        epsilon: float,
        rngs: Sequence[np.random.Generator],
        buffer_steps: int | None,
    ) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"n (replicas) must be an int >= 1, got {n!r}")
        self._names = check_actions(actions)
        self._n = n
        self._epsilon = check_epsilon(epsilon)
        if len(rngs) != n:
            raise ConfigError(f"rngs must hold {n} generators (one per replica), got {len(rngs)}")
        self._stream = UniformStream(rngs, per_step=2, buffer_steps=buffer_steps)
        a = len(self._names)
        self._value = np.zeros((a, n))  # Q(a), reward units (-J/m)
        self._count = np.zeros((a, n), dtype=np.int64)
        self._a = np.zeros(n, dtype=np.int64)
        self._explored = np.zeros(n, dtype=bool)
        self._cols = np.arange(n, dtype=np.int64)
        self._index = np.arange(a, dtype=np.int64)[:, None]
        self._all_explored = False  # counts only grow: once True, stays True

    @property
    def n(self) -> int:
        """Number of replicas N."""
        return self._n

    @property
    def action_names(self) -> tuple[str, ...]:
        """The ordered action set A."""
        return self._names

    @property
    def actions(self) -> np.ndarray:
        """Current action index of each replica, (N,) int (read-only)."""
        return _readonly(self._a)

    @property
    def q(self) -> np.ndarray:
        """Action values Q (reward units), (N, A) (read-only view)."""
        return _readonly(self._value.T)

    @property
    def counts(self) -> np.ndarray:
        """Times each action was taken, (N, A) (read-only view)."""
        return _readonly(self._count.T)

    @property
    def explored(self) -> np.ndarray:
        """Whether each replica's last action came from the uniform draw (read-only)."""
        return _readonly(self._explored)

    def _learn(self, flat: np.ndarray, reward: np.ndarray) -> None:
        raise NotImplementedError

    def update(self, costs: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
        """Advance every valid replica by one step; return the next actions (N,) int.

        Raises:
            CostError: a bad shape or a bad cost of a valid replica; nothing is changed.
        """
        c, v = check_costs(costs, valid, self._n)
        flat = self._a * self._n + self._cols
        if v is not None:
            flat = flat[v]
            c = c[v]
        self._count.reshape(-1)[flat] += 1
        self._learn(flat, -c)
        u = self._stream.draw(v)
        a = len(self._names)
        explore = u[0] < self._epsilon
        pick = np.minimum((u[1] * a).astype(np.int64), a - 1)
        # eq. 4 greedy, ties to the first in A (argmax over the short axis is slow in the
        # (A, N) layout: take the smallest index attaining the maximum instead).
        value = self._value
        greedy = np.where(value == value.max(axis=0), self._index, a).min(axis=0)
        nxt = np.where(explore, pick, greedy)
        if not self._all_explored:
            # "explore all actions" first, in action order.
            unexplored = self._count == 0
            first_unexplored = np.where(unexplored, self._index, a).min(axis=0)
            pending = first_unexplored < a
            nxt = np.where(pending, first_unexplored, nxt)
            explore &= ~pending
            self._all_explored = not pending.any()
        if v is None:
            self._a = nxt
            self._explored = explore
        else:
            self._a = np.where(v, nxt, self._a)
            self._explored = np.where(v, explore, self._explored)
        return self.actions


class BatchedEpsilonGreedyBandit(_BatchedBandit):
    """Stationary ε-greedy MAB (sample average of r = -C, eq. 3) for N replicas.

    Args:
        n: number of replicas.
        actions: the ordered action set A.
        epsilon: exploration probability in [0, 1].
        rngs: one seeded generator per replica.
        buffer_steps: see :class:`~rstar_exec.policy.uniform_stream.UniformStream`.
    """

    def __init__(
        self,
        n: int,
        actions: Sequence[str],
        epsilon: float,
        rngs: Sequence[np.random.Generator],
        buffer_steps: int | None = None,
    ) -> None:
        super().__init__(n, actions, epsilon, rngs, buffer_steps)
        self._total = np.zeros((len(self._names), n))

    def _learn(self, flat: np.ndarray, reward: np.ndarray) -> None:
        total = self._total.reshape(-1)
        total[flat] += reward
        # eq. 3: the sum over the count, as the scalar form computes it.
        self._value.reshape(-1)[flat] = total[flat] / self._count.reshape(-1)[flat]


class BatchedNonStationaryBandit(_BatchedBandit):
    """Non-stationary ε-greedy MAB (constant step size α, eq. 6) for N replicas.

    Args:
        n: number of replicas.
        actions: the ordered action set A.
        epsilon: exploration probability in [0, 1].
        alpha: constant step size, ``0 < alpha <= 1``.
        rngs: one seeded generator per replica.
        buffer_steps: see :class:`~rstar_exec.policy.uniform_stream.UniformStream`.
    """

    def __init__(
        self,
        n: int,
        actions: Sequence[str],
        epsilon: float,
        alpha: float,
        rngs: Sequence[np.random.Generator],
        buffer_steps: int | None = None,
    ) -> None:
        super().__init__(n, actions, epsilon, rngs, buffer_steps)
        self._alpha = check_unit_interval("alpha", alpha, closed_high=True)

    def _learn(self, flat: np.ndarray, reward: np.ndarray) -> None:
        value = self._value.reshape(-1)
        v = value[flat]
        value[flat] = v + self._alpha * (reward - v)  # eq. 6
