"""GUARDED: R* (seed 002) restricted to the modes the terrain model permits (the pure rule).

R* chooses from its active set (eq. 18) ``I_t = {a : C̄_{t+1}(a) ≤ C} ∪ {a'}``. GUARDED
chooses from ``I_t ∩ P_{t+1}``, where ``P_{t+1}`` is the set of modes the terrain model's
gate permits for the next step (seed 001 §III-C: ``P(Q_c > 0) > 0.8``). Everything else is
R*'s, unchanged: the δ-tolerance cost (eq. 10, 17), the lower-bound learning (eq. 19-20),
the action values (eq. 11), the argmin and its tie-breaks (eq. 16, docs/algorithms.md).

The reference a' may itself be forbidden. Then the effective reference becomes the *guard
mode* ``g``: the permitted mode the model ranks first. R* goes there at once and latches on
it (``q(g) = −λ``, eq. 15 applied to ``g``; the latching pull of eq. 17 and the ``∪ {·}`` of
eq. 18 act on ``g`` instead of a'). ``g`` is kept while it stays permitted and a' is
forbidden (a latch, not a re-ranking every step); when a' is permitted again R* returns to
it and latches there again (``q(a') = −λ``). So the effective reference is always
permitted, hence ``I_t ∩ P_{t+1}`` is never empty while any mode is permitted. An empty
``P`` is not this rule's to resolve: the executive halts and calls the operator.

With every mode permitted the guard never engages and each step is R*'s step float for
float (tests/test_policy_guarded.py holds it against :class:`~rstar_exec.policy.RStar`).

The functions take and return frozen values (:class:`GuardedState`); the executive's
:class:`GuardedRStar` only holds the current value and exposes R*'s read-only interface.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from rstar_exec.errors import CostError
from rstar_exec.policy.config import RStarConfig
from rstar_exec.policy.rstar import RStar


@dataclass(frozen=True, slots=True)
class GuardedState:
    """R*'s state plus the guard.

    Attributes:
        q: q_t(a) per action, in the action order.
        lower_bounds: C̄_t(a) per action.
        action: index of a_t, the action of the next unit step.
        guard: index of the guard mode while a' is forbidden, else None.
    """

    q: tuple[float, ...]
    lower_bounds: tuple[float, ...]
    action: int
    guard: int | None = None


def initial(lower_bounds: Sequence[float], reference: int, lam: float) -> GuardedState:
    """Eq. 15: ``q_0(a') = −λ``, ``q_0(a) = 0`` otherwise; ``a_0 = a'``; no guard."""
    q = [0.0] * len(lower_bounds)
    q[reference] = -lam
    return GuardedState(tuple(q), tuple(float(b) for b in lower_bounds), reference)


def _first_permitted(permitted: Sequence[bool], rank: Sequence[int]) -> int:
    for j in rank:
        if permitted[j]:
            return j
    raise ValueError("no mode is permitted: the operator is called, not the guard")


def _guard_for(
    state: GuardedState, reference: int, permitted: Sequence[bool], rank: Sequence[int]
) -> tuple[int | None, bool]:
    """Return the guard of the next step and whether the latch moves (engage or release)."""
    if permitted[reference]:
        return None, state.guard is not None
    if state.guard is not None and permitted[state.guard]:
        return state.guard, False
    return _first_permitted(permitted, rank), True


def _latch(state: GuardedState, guard: int | None, reference: int, lam: float) -> GuardedState:
    """Go to the new effective reference and latch on it (eq. 15 applied to it)."""
    target = reference if guard is None else guard
    q = list(state.q)
    q[target] = -lam
    return replace(state, q=tuple(q), action=target, guard=guard)


def enter(
    state: GuardedState,
    reference: int,
    permitted: Sequence[bool],
    rank: Sequence[int],
    lam: float,
) -> GuardedState:
    """Apply the model's permitted set before a step with no new cost (a TRAVERSE's first).

    Args:
        state: the current state.
        reference: index of a'.
        permitted: per action, whether the model permits it now (at least one).
        rank: action indices, the model's preferred first.
        lam: λ.

    Raises:
        ValueError: nothing permitted.
    """
    guard, moves = _guard_for(state, reference, permitted, rank)
    if moves:
        return _latch(state, guard, reference, lam)
    if not permitted[state.action]:
        # the effective reference is permitted and is R*'s fallback (eq. 18's ∪ {·})
        target = reference if guard is None else guard
        return replace(state, action=target, guard=guard)
    return state


def step(  # noqa: PLR0913 - the rule's inputs, all values
    state: GuardedState,
    cost: float,
    permitted: Sequence[bool],
    rank: Sequence[int],
    reference: int,
    config: RStarConfig,
) -> GuardedState:
    """One GUARDED update: R*'s step (docs/algorithms.md) with ``I_t ∩ P_{t+1}``.

    Args:
        state: the state before the step whose cost ``cost`` was measured (``action`` = a_t).
        cost: C of that step, J/m (finite, >= 0).
        permitted: per action, whether the model permits it for the next step.
        rank: action indices, the model's preferred first (for the guard mode).
        reference: index of a'.
        config: α, δ, λ, ρ.

    Raises:
        CostError: a bad cost (nothing changes).
        ValueError: nothing permitted.
    """
    if not 0.0 <= cost < float("inf"):
        raise CostError(f"measured cost must be a finite number >= 0 J/m, got {cost!r}")
    i = state.action
    r = reference if state.guard is None else state.guard  # the reference in force at t
    alpha, delta, neg_lam = config.alpha, config.delta, -config.lam
    lb = list(state.lower_bounds)
    # eq. 17 + eq. 10, the same float operations as RStar.update
    b = lb[i]
    dev = cost - b
    c_taken = dev if (dev > delta or -dev > delta) else 0.0
    if b > cost:  # eq. 19-20: only the action taken, only downwards
        lb[i] = b - config.rho * (b - cost)
    q = [
        qj + alpha * ((c_taken if j == i else (neg_lam if j == r else 0.0)) - qj)  # eq. 11
        for j, qj in enumerate(state.q)
    ]
    learned = GuardedState(tuple(q), tuple(lb), i, state.guard)
    guard, moves = _guard_for(learned, reference, permitted, rank)
    if moves:
        return _latch(learned, guard, reference, config.lam)
    r_next = reference if guard is None else guard
    best, best_q, best_lb = -1, 0.0, 0.0
    for j, qj in enumerate(q):
        lbj = lb[j]
        # eq. 18 ∩ P: {a : C̄_{t+1}(a) <= C} ∪ {r}, permitted only
        if (lbj <= cost or j == r_next) and permitted[j]:
            # eq. 16 argmin; ties: lower C̄_{t+1}, then keep a_t, then order of A
            if (
                best < 0
                or qj < best_q
                or (qj == best_q and (lbj < best_lb or (lbj == best_lb and j == i)))
            ):
                best, best_q, best_lb = j, qj, lbj
    return GuardedState(tuple(q), tuple(lb), best, guard)


class GuardedRStar:
    """The executive's holder of a :class:`GuardedState`, with R*'s read-only interface.

    Args:
        rstar: a fresh R* (a TRAVERSE's): its bounds, reference, parameters and action
            order are taken, already validated, and its q values (eq. 15).
    """

    def __init__(self, rstar: RStar) -> None:
        self.actions = rstar.actions
        self.config = rstar.config
        self._r = self.actions.index(rstar.reference)
        self.state = GuardedState(
            tuple(rstar.q.values()), tuple(rstar.lower_bounds.values()), self._r
        )

    @property
    def reference(self) -> str:
        """The commanded mode a'."""
        return self.actions[self._r]

    @property
    def action(self) -> str:
        """a_t, the mode of the next unit step."""
        return self.actions[self.state.action]

    @property
    def guard(self) -> str | None:
        """The guard mode while a' is forbidden, else None."""
        g = self.state.guard
        return None if g is None else self.actions[g]

    @property
    def q(self) -> dict[str, float]:
        """q_t(a) per mode (a copy)."""
        return dict(zip(self.actions, self.state.q, strict=True))

    @property
    def lower_bounds(self) -> dict[str, float]:
        """C̄_t(a) per mode (a copy)."""
        return dict(zip(self.actions, self.state.lower_bounds, strict=True))

    def enter(self, permitted: Sequence[bool], rank: Sequence[int]) -> str:
        """Apply :func:`enter`; return the mode of the next step."""
        self.state = enter(self.state, self._r, permitted, rank, self.config.lam)
        return self.action

    def update(self, cost: float, permitted: Sequence[bool], rank: Sequence[int]) -> str:
        """Apply :func:`step`; return a_{t+1}."""
        self.state = step(self.state, cost, permitted, rank, self._r, self.config)
        return self.action
