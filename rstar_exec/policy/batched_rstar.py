"""R* and ε-R* over N independent replicas in lockstep (numpy, N × A), for Monte-Carlo.

Replica ``n`` follows exactly the scalar policy fed the same costs (tests hold it to it,
step for step): the same float operations in the same order, and the same tie-breaks
(lower C̄_{t+1}, then keep a_t, then the order of A). ``valid[n] = False`` is a dropout:
replica ``n`` neither learns nor changes action (nor draws a random number).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from rstar_exec.errors import ConfigError, CostError
from rstar_exec.policy.config import (
    RStarConfig,
    check_actions,
    check_epsilon,
    check_positive,
    check_reference,
)
from rstar_exec.policy.uniform_stream import UniformStream


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


def check_costs(costs: object, valid: object, n: int) -> tuple[np.ndarray, np.ndarray | None]:
    """Validate a step's costs (N,) and dropout mask (N,) bool; return them as arrays.

    Costs of dropped-out replicas are not looked at (NaN is fine there).

    Raises:
        CostError: wrong shape, or a valid replica with a NaN, infinite or negative cost.
    """
    c = np.asarray(costs, dtype=np.float64)
    if c.shape != (n,):
        raise CostError(f"costs must have shape ({n},), got {c.shape}")
    v = None
    if valid is not None:
        v = np.asarray(valid)
        if v.shape != (n,) or v.dtype != np.bool_:
            raise CostError(f"valid must be a bool array of shape ({n},), got {v.dtype} {v.shape}")
        c = np.where(v, c, 0.0)
    ok = (c >= 0.0) & (c < np.inf)  # NaN compares False: refused
    if not ok.all():
        k = int(np.flatnonzero(~ok)[0])
        raise CostError(
            f"replica {k}: measured cost must be a finite number >= 0 J/m, got "
            f"{float(c[k])!r} ({int((~ok).sum())} bad); no replica was updated"
        )
    return c, v


class BatchedRStar:
    """p-R* for N replicas: ``.actions`` (N,) int, ``.q`` and ``.lower_bounds`` (N, A).

    Args:
        n: number of replicas.
        lower_bounds: mode -> C̄_0 in J/m, each a number or an (N,) array (per replica).
        reference: the commanded mode, one name or N names.
        config: α, δ, λ, ρ shared by all replicas.
        actions: optional explicit action order.

    Raises:
        ConfigError: a bad count, bound, reference or action list.
    """

    def __init__(
        self,
        n: int,
        lower_bounds: Mapping[str, object],
        reference: str | Sequence[str],
        config: RStarConfig,
        actions: Sequence[str] | None = None,
    ) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"n (replicas) must be an int >= 1, got {n!r}")
        if not isinstance(config, RStarConfig):
            raise ConfigError(f"config must be an RStarConfig, got {config!r}")
        if not isinstance(lower_bounds, Mapping):
            raise ConfigError("lower_bounds must be a mapping mode -> J/m")
        acts = check_actions(tuple(lower_bounds) if actions is None else actions)
        if set(acts) != set(lower_bounds):
            raise ConfigError(f"lower_bounds must name exactly the actions {', '.join(acts)}")
        self._names = acts
        self._n = n
        a = len(acts)
        self._config = config
        # Layout (A, N): each action's row is contiguous, so the per-step reductions over
        # actions are fast elementwise passes over N; the properties show (N, A) views.
        lb = np.empty((a, n))
        for j, name in enumerate(acts):
            col = np.broadcast_to(np.asarray(lower_bounds[name], dtype=np.float64), (n,))
            bad = ~((col > 0.0) & np.isfinite(col))
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                check_positive(f"lower bound of {name} (replica {k})", float(col[k]))
            lb[j] = col
        self._lb = lb
        refs = [reference] * n if isinstance(reference, str) else list(reference)
        if len(refs) != n:
            raise ConfigError(f"reference must be one mode or {n} modes, got {len(refs)}")
        self._ref = np.array([check_reference(r, acts) for r in refs], dtype=np.int64)
        self._refmask = np.zeros((a, n), dtype=bool)
        self._refmask[self._ref, np.arange(n)] = True
        # eq. 17 for the actions not taken: -λ for a', 0 otherwise. eq. 15: q_0 = the same.
        self._c_other = np.where(self._refmask, -config.lam, 0.0)
        self._q = self._c_other.copy()
        self._a = self._ref.copy()
        self._cols = np.arange(n, dtype=np.int64)
        self._action_index = np.arange(a, dtype=np.int64)[:, None]

    # -- read-only state ---------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of replicas N."""
        return self._n

    @property
    def action_names(self) -> tuple[str, ...]:
        """The ordered action set A (column order of ``q`` and ``lower_bounds``)."""
        return self._names

    @property
    def actions(self) -> np.ndarray:
        """Current action index of each replica, (N,) int (read-only)."""
        return _readonly(self._a)

    @property
    def reference(self) -> np.ndarray:
        """Reference action index of each replica, (N,) int (read-only)."""
        return _readonly(self._ref)

    @property
    def q(self) -> np.ndarray:
        """Action values, (N, A) (read-only view)."""
        return _readonly(self._q.T)

    @property
    def lower_bounds(self) -> np.ndarray:
        """Lower bounds C̄, (N, A) J/m (read-only view)."""
        return _readonly(self._lb.T)

    @property
    def config(self) -> RStarConfig:
        """The shared parameters."""
        return self._config

    # -- the step ----------------------------------------------------------------------
    def _greedy(self, costs: np.ndarray, valid: np.ndarray | None) -> np.ndarray:
        """Steps 1-5 of docs/algorithms.md for every replica; commits q and C̄ of valid replicas."""
        cfg = self._config
        i = self._a
        n = self._n
        flat = i * n + self._cols  # (a_t, replica) in the (A, N) layout
        q_flat = self._q.reshape(-1)
        lb_flat = self._lb.reshape(-1)
        # eq. 17 + 10: δ-tolerance deviation of the action taken.
        b = lb_flat[flat]
        dev = costs - b
        c_taken = np.where(np.abs(dev) > cfg.delta, dev, 0.0)
        # eq. 19-20: only lower the bound of the action taken.
        new_b = np.where(b > costs, b - cfg.rho * (b - costs), b)
        # eq. 11 for all actions, then the taken one with its own cost signal.
        q_new = self._c_other - self._q
        q_new *= cfg.alpha
        q_new += self._q
        qi = q_flat[flat]
        q_new.reshape(-1)[flat] = qi + cfg.alpha * (c_taken - qi)
        if valid is None:
            self._q = q_new
            lb_flat[flat] = new_b
            lb = self._lb
        else:
            np.copyto(self._q, q_new, where=valid)
            lb = self._lb.copy()
            lb.reshape(-1)[flat] = new_b
            lb_flat[flat] = np.where(valid, new_b, b)
        # eq. 18: active set; eq. 16: argmin q, ties -> lower C̄, then a_t, then order of A.
        active = lb <= costs
        active |= self._refmask
        qm = np.where(active, q_new, np.inf)
        cand = qm == qm.min(axis=0)
        lbc = np.where(cand, lb, np.inf)
        cand = lbc == lbc.min(axis=0)
        keep = cand.reshape(-1)[flat]
        first = np.where(cand, self._action_index, len(self._names)).min(axis=0)
        return np.where(keep, i, first)

    def update(self, costs: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
        """Advance every valid replica by one step; return the next actions (N,) int.

        Args:
            costs: measured cost of each replica's step just taken, (N,) J/m.
            valid: (N,) bool; False = dropout (no learning, action kept). None = all valid.

        Raises:
            CostError: a bad shape or a bad cost of a valid replica; nothing is changed.
        """
        c, v = check_costs(costs, valid, self._n)
        nxt = self._greedy(c, v)
        self._a = nxt if v is None else np.where(v, nxt, self._a)
        return self.actions


class BatchedEpsilonRStar(BatchedRStar):
    """ε-R* for N replicas: as :class:`BatchedRStar`, then eq. 5 per replica.

    Args:
        n, lower_bounds, reference, config, actions: as :class:`BatchedRStar`.
        epsilon: exploration probability in [0, 1].
        rngs: one seeded generator per replica (replica n matches a scalar
            ``EpsilonRStar`` given ``rngs[n]``'s twin).
        buffer_steps: see :class:`UniformStream`.
    """

    def __init__(
        self,
        n: int,
        lower_bounds: Mapping[str, object],
        reference: str | Sequence[str],
        config: RStarConfig,
        epsilon: float,
        rngs: Sequence[np.random.Generator],
        actions: Sequence[str] | None = None,
        buffer_steps: int | None = None,
    ) -> None:
        super().__init__(n, lower_bounds, reference, config, actions)
        self._epsilon = check_epsilon(epsilon)
        if len(rngs) != n:
            raise ConfigError(f"rngs must hold {n} generators (one per replica), got {len(rngs)}")
        self._stream = UniformStream(rngs, per_step=2, buffer_steps=buffer_steps)
        self._explored = np.zeros(n, dtype=bool)

    @property
    def explored(self) -> np.ndarray:
        """Whether each replica's last action came from the uniform draw (read-only)."""
        return _readonly(self._explored)

    def update(self, costs: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
        """As :meth:`BatchedRStar.update`, with the ε draw of eq. 5 per valid replica."""
        c, v = check_costs(costs, valid, self._n)
        nxt = self._greedy(c, v)
        u = self._stream.draw(v)
        a = len(self._names)
        explore = u[0] < self._epsilon
        pick = np.minimum((u[1] * a).astype(np.int64), a - 1)
        nxt = np.where(explore, pick, nxt)
        if v is None:
            self._a = nxt
            self._explored = explore
        else:
            self._a = np.where(v, nxt, self._a)
            self._explored = np.where(v, explore, self._explored)
        return self.actions
