"""R* (p-R*, seed 002 Algorithm 1) and ε-R*, scalar form: the code that runs on board.

The exact update and every tie-break are those of ``docs/algorithms.md``. The
per-step path (:meth:`RStar.update`) uses plain floats and lists only: no numpy, no
validation of the configuration (done once at construction), no allocation beyond the
returned name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple, Self

import numpy as np

from rstar_exec.errors import ConfigError, CostError, StateError
from rstar_exec.policy.config import (
    RStarConfig,
    check_epsilon,
    check_lower_bounds,
    check_reference,
)
from rstar_exec.policy.generator_state import (
    check_generator,
    generator_from_snapshot,
    generator_snapshot,
)
from rstar_exec.policy.views import ActionView

_INF = math.inf
SNAPSHOT_VERSION = 1
_RSTAR_KEYS = frozenset(
    {"policy", "version", "actions", "reference", "config", "q", "lower_bounds", "action"}
)
_EPSILON_RSTAR_KEYS = _RSTAR_KEYS | {"epsilon", "rng", "explored"}


class StepInfo(NamedTuple):
    """What one update did, for the executive's events (EVRs); immutable.

    Attributes:
        action: the next action a_{t+1}.
        previous_action: the action a_t whose cost was just measured.
        cost: the measured cost C (J/m).
        switched: ``action != previous_action``.
        latch_released: the reference was taken and is now left.
        returned_to_reference: a deviation ended: the reference is taken again.
        previous_bound: C̄_t(a_t) when eq. 19 lowered it, else ``None``.
        new_bound: C̄_{t+1}(a_t) (equal to C̄_t(a_t) when not lowered).
        explored: ε-R* only: the next action came from the uniform draw of eq. 5.
    """

    action: str
    previous_action: str
    cost: float
    switched: bool
    latch_released: bool
    returned_to_reference: bool
    previous_bound: float | None
    new_bound: float
    explored: bool = False


def _cost_error(cost: object) -> CostError:
    return CostError(
        f"measured cost must be a finite number >= 0 J/m, got {cost!r}; "
        "the policy state is unchanged"
    )


class RStar:
    """p-R*: action latching, δ-tolerance cost, online lower bounds (seed 002).

    Args:
        lower_bounds: mode -> C̄_0(a) in J/m (finite, > 0); its order is the action
            order A unless ``actions`` is given.
        reference: the commanded mode a' (one of the actions).
        config: α, δ, λ, ρ.
        actions: optional explicit action order (must name the same modes).

    Raises:
        ConfigError: a bad bound, reference or action list.
    """

    __slots__ = (
        "_actions",
        "_index",
        "_config",
        "_alpha",
        "_delta",
        "_neg_lam",
        "_rho",
        "_r",
        "_i",
        "_q",
        "_lb",
        "_n",
        "_last_explored",
    )

    def __init__(
        self,
        lower_bounds: Mapping[str, float],
        reference: str,
        config: RStarConfig,
        actions: Sequence[str] | None = None,
    ) -> None:
        if not isinstance(config, RStarConfig):
            raise ConfigError(f"config must be an RStarConfig, got {config!r}")
        acts, bounds = check_lower_bounds(lower_bounds, actions)
        self._actions = acts
        self._index = {a: k for k, a in enumerate(acts)}
        self._n = len(acts)
        self._config = config
        self._alpha = config.alpha
        self._delta = config.delta
        self._neg_lam = -config.lam
        self._rho = config.rho
        self._r = check_reference(reference, acts)
        self._lb = bounds
        # eq. 15: q_0(a') = -λ, q_0(a) = 0 otherwise; a_0 = a'.
        self._q = [0.0] * self._n
        self._q[self._r] = self._neg_lam
        self._i = self._r
        self._last_explored = False

    # -- read-only state ---------------------------------------------------------------
    @property
    def action(self) -> str:
        """The action a_t for the next unit step."""
        return self._actions[self._i]

    @property
    def actions(self) -> tuple[str, ...]:
        """The ordered action set A."""
        return self._actions

    @property
    def reference(self) -> str:
        """The commanded (reference) action a'."""
        return self._actions[self._r]

    @property
    def config(self) -> RStarConfig:
        """The parameters α, δ, λ, ρ."""
        return self._config

    @property
    def q(self) -> Mapping[str, float]:
        """Live read-only view action -> q_t(a) (cost-deviation units, lower is better)."""
        return ActionView(self._index, self._q)

    @property
    def lower_bounds(self) -> Mapping[str, float]:
        """Live read-only view action -> C̄_t(a) (J/m)."""
        return ActionView(self._index, self._lb)

    # -- the step ----------------------------------------------------------------------
    def update(self, cost: float, state: Sequence[float] | None = None) -> str:
        """Take the measured cost C of the step just done with ``action``; return a_{t+1}.

        Args:
            cost: energy / max(ξ, ξ_min) of the unit step just taken, J/m.
            state: ignored (hook for state-based policies).

        Raises:
            CostError: ``cost`` is NaN, infinite or negative; nothing is changed.
        """
        # Written as one comparison chain so that NaN (all comparisons false) is refused.
        if not 0.0 <= cost < _INF:
            raise _cost_error(cost)
        i = self._i
        r = self._r
        q = self._q
        lb = self._lb
        alpha = self._alpha
        delta = self._delta
        # eq. 17 + eq. 10: δ-tolerance deviation of the action taken.
        b = lb[i]
        dev = cost - b
        c_taken = dev if (dev > delta or -dev > delta) else 0.0
        # eq. 19-20: only lower the bound of the action taken, never raise it.
        if b > cost:
            lb[i] = b - self._rho * (b - cost)
        neg_lam = self._neg_lam
        best = -1
        best_q = 0.0
        best_lb = 0.0
        for j in range(self._n):
            qj = q[j]
            # eq. 17: -λ for the reference when not taken, 0 for the others.
            cj = c_taken if j == i else (neg_lam if j == r else 0.0)
            qj = qj + alpha * (cj - qj)  # eq. 11
            q[j] = qj
            lbj = lb[j]
            # eq. 18: active set {a : C̄_{t+1}(a) <= C} ∪ {a'}.
            if lbj <= cost or j == r:
                # eq. 16 argmin; ties: lower C̄_{t+1}, then keep a_t, then order of A.
                if (
                    best < 0
                    or qj < best_q
                    or (qj == best_q and (lbj < best_lb or (lbj == best_lb and j == i)))
                ):
                    best = j
                    best_q = qj
                    best_lb = lbj
        self._i = best
        return self._actions[best]

    def step(self, cost: float, state: Sequence[float] | None = None) -> StepInfo:
        """Do :meth:`update` and report what it did (for events); same errors."""
        prev = self._i
        prev_bound = self._lb[prev]
        action = self.update(cost, state)
        new_bound = self._lb[prev]
        r = self._r
        return StepInfo(
            action=action,
            previous_action=self._actions[prev],
            cost=float(cost),
            switched=self._i != prev,
            latch_released=prev == r and self._i != r,
            returned_to_reference=prev != r and self._i == r,
            previous_bound=prev_bound if new_bound != prev_bound else None,
            new_bound=new_bound,
            explored=self._last_explored,
        )

    def retarget(self, reference: str, config: RStarConfig | None = None) -> RStar:
        """Return a fresh R* for a new TRAVERSE: current bounds kept, q re-initialised."""
        return RStar(self.lower_bounds, reference, config or self._config, self._actions)

    # -- persistence -------------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """Return the complete state as plain JSON types (floats round-trip exactly)."""
        return {
            "policy": "rstar",
            "version": SNAPSHOT_VERSION,
            "actions": list(self._actions),
            "reference": self.reference,
            "config": self._config.to_dict(),
            "q": list(self._q),
            "lower_bounds": list(self._lb),
            "action": self.action,
        }

    @classmethod
    def from_snapshot(cls, snap: Mapping[str, Any]) -> RStar:
        """Rebuild a policy from :meth:`snapshot` output.

        Raises:
            StateError: a malformed snapshot (wrong policy, version, shapes or values).
        """
        return cls._restore_common(snap, "rstar", _RSTAR_KEYS)

    @classmethod
    def _restore_common(
        cls, snap: Mapping[str, Any], name: str, keys: frozenset[str], **extra: Any
    ) -> Self:
        if not isinstance(snap, Mapping) or snap.get("policy") != name:
            raise StateError(f"not a {name} snapshot: {str(snap)[:80]}")
        unknown = sorted(set(map(str, snap)) - keys)
        if unknown:
            raise StateError(f"{name} snapshot has unknown keys: {', '.join(unknown)}")
        if snap.get("version") != SNAPSHOT_VERSION:
            raise StateError(
                f"{name} snapshot version {snap.get('version')!r} is not {SNAPSHOT_VERSION}"
            )
        try:
            acts = snap["actions"]
            cfg = snap["config"]
            if not isinstance(cfg, Mapping) or set(cfg) != {"alpha", "delta", "lam", "rho"}:
                raise StateError(f"{name} snapshot config must hold alpha, delta, lam, rho")
            q, lb = snap["q"], snap["lower_bounds"]
            if not (
                isinstance(acts, list)
                and isinstance(q, list)
                and isinstance(lb, list)
                and len(q) == len(acts) == len(lb)
            ):
                raise StateError(
                    f"{name} snapshot: actions, q and lower_bounds must be lists of one length"
                )
            agent = cls(
                dict(zip(acts, lb, strict=True)),
                snap["reference"],
                RStarConfig(**cfg),
                actions=acts,
                **extra,
            )
            if not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in q
            ):
                raise StateError(f"{name} snapshot: q values must be finite numbers")
            if snap["action"] not in agent._index:
                raise StateError(f"{name} snapshot: action {snap['action']!r} is not an action")
        except KeyError as exc:
            raise StateError(f"{name} snapshot lacks {exc}") from None
        except (ConfigError, TypeError) as exc:
            raise StateError(f"{name} snapshot refused: {exc}") from None
        agent._q[:] = [float(v) for v in q]
        agent._i = agent._index[snap["action"]]
        return agent

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(action={self.action!r}, reference={self.reference!r}, "
            f"q={dict(self.q)!r}, lower_bounds={dict(self.lower_bounds)!r})"
        )


class EpsilonRStar(RStar):
    """ε-R*: R* whose step 5 is eq. 5 — a uniform draw over A with probability ε.

    Consumes exactly two uniforms from ``rng`` per accepted update (``rng.random(2)``:
    the ε coin, then the index), so a batched form can replay the same stream.

    Args:
        lower_bounds, reference, config, actions: as :class:`RStar`.
        epsilon: exploration probability in [0, 1].
        rng: a seeded ``numpy.random.Generator`` (owned by this policy from now on).
    """

    __slots__ = ("_epsilon", "_rng")

    def __init__(
        self,
        lower_bounds: Mapping[str, float],
        reference: str,
        config: RStarConfig,
        epsilon: float,
        rng: np.random.Generator,
        actions: Sequence[str] | None = None,
    ) -> None:
        super().__init__(lower_bounds, reference, config, actions)
        self._epsilon = check_epsilon(epsilon)
        self._rng = check_generator(rng)

    @property
    def epsilon(self) -> float:
        """The exploration probability ε."""
        return self._epsilon

    def update(self, cost: float, state: Sequence[float] | None = None) -> str:
        """As :meth:`RStar.update`, then eq. 5: with probability ε a uniform action."""
        greedy = RStar.update(self, cost)
        u_coin, u_pick = self._rng.random(2).tolist()
        if u_coin < self._epsilon:
            self._i = min(int(u_pick * self._n), self._n - 1)
            self._last_explored = True
            return self._actions[self._i]
        self._last_explored = False
        return greedy

    def retarget(self, reference: str, config: RStarConfig | None = None) -> EpsilonRStar:
        """Return a fresh ε-R* for a new TRAVERSE sharing this one's generator and bounds."""
        return EpsilonRStar(
            self.lower_bounds,
            reference,
            config or self._config,
            self._epsilon,
            self._rng,
            self._actions,
        )

    def snapshot(self) -> dict[str, Any]:
        """Return the complete state, including the generator's, as JSON types."""
        snap = super().snapshot()
        snap["policy"] = "epsilon-rstar"
        snap["epsilon"] = self._epsilon
        snap["rng"] = generator_snapshot(self._rng)
        snap["explored"] = self._last_explored
        return snap

    @classmethod
    def from_snapshot(cls, snap: Mapping[str, Any]) -> EpsilonRStar:
        """Rebuild from :meth:`snapshot` output, generator state included."""
        if not isinstance(snap, Mapping) or "rng" not in snap or "epsilon" not in snap:
            raise StateError("epsilon-rstar snapshot lacks epsilon or rng")
        rng = generator_from_snapshot(snap["rng"])
        agent = cls._restore_common(
            snap, "epsilon-rstar", _EPSILON_RSTAR_KEYS, epsilon=snap["epsilon"], rng=rng
        )
        agent._last_explored = bool(snap.get("explored", False))
        return agent
