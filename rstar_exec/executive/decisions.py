"""The executive's decisions as pure functions of values (the functional core).

Nothing here reads a file, a clock or a random generator: each function takes values and
returns values, or effects as data (:class:`Emit`, an event to write) that the shell in
:mod:`rstar_exec.executive.runner` carries out. Fault protection's rules live in
:mod:`rstar_exec.executive.faults`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from rstar_exec.executive.eventlog import Event


@dataclass(frozen=True, slots=True)
class Emit:
    """An event to write: name and arguments."""

    event: Event
    args: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class PolicyView:
    """What the executive reads of R* around one update (plain values, copied)."""

    action: str
    q: Mapping[str, float]
    lower_bounds: Mapping[str, float]


def unit_cost(energy_j: float, distance_m: float, xi_min_m: float) -> float:
    """Return the measured cost of a unit step, ``C = energy / max(ξ, ξ_min)`` (J/m).

    A step that made no progress, or went backwards, is charged over ``ξ_min`` so the cost
    stays finite and positive (docs/algorithms.md, "The loop around it").
    """
    return energy_j / max(distance_m, xi_min_m)


def policy_effects(
    before: PolicyView,
    after: PolicyView,
    *,
    reference: str,
    cost: float,
    odometer_m: float,
    traverse_m: float,
    selector: str = "RSTAR",
    gate: dict[str, Any] | None = None,
) -> tuple[Emit, ...]:
    """Return the events one R* update caused.

    Args:
        before: the policy just before ``update`` (its ``action`` is the step taken, a_t).
        after: the policy just after (its ``action`` is a_{t+1}).
        reference: the commanded mode a' (latched, eq. 15).
        cost: the measured cost C fed to the update.
        odometer_m: the sol's odometer (metres since the sol started), for the record.
        traverse_m: metres travelled in this command so far, for the record.
        selector: who chose (``RSTAR``, or ``GUARDED``: R* inside the model's permitted set).
        gate: GUARDED: the terrain model's gate on what the step sensed, the decision's
            other half (``{"p_positive": {mode: P}, "mean": {mode: Q̄}}``), put in the
            ``MODE_SWITCH`` it causes.

    Returns:
        ``LOWER_BOUND_UPDATE`` when C̄(a_t) dropped (eq. 19-20 only lower it), then, when
        a_{t+1} != a_t, ``MODE_SWITCH`` with the q values and bounds that caused it, and
        ``LATCH_RELEASE`` (leaving a') or ``RETURN_TO_REFERENCE`` (coming back to a').
    """
    out: list[Emit] = []
    taken, nxt = before.action, after.action
    old_lb, new_lb = before.lower_bounds[taken], after.lower_bounds[taken]
    if new_lb < old_lb:
        out.append(
            Emit(
                Event.LOWER_BOUND_UPDATE,
                {
                    "mode": taken,
                    "old": old_lb,
                    "new": new_lb,
                    "cost_j_per_m": cost,
                    "odometer_m": odometer_m,
                    "traverse_m": traverse_m,
                },
            )
        )
    if nxt != taken:
        out.append(
            Emit(
                Event.MODE_SWITCH,
                {
                    "from_mode": taken,
                    "to_mode": nxt,
                    "selector": selector,
                    "reference": reference,
                    "cost_j_per_m": cost,
                    "odometer_m": odometer_m,
                    "traverse_m": traverse_m,
                    "q": dict(after.q),
                    "lower_bounds": dict(after.lower_bounds),
                    **({"gate": gate} if gate is not None else {}),
                },
            )
        )
        if taken == reference:
            out.append(
                Emit(
                    Event.LATCH_RELEASE,
                    {
                        "mode": reference,
                        "to_mode": nxt,
                        "q_reference": after.q[reference],
                        "q_to": after.q[nxt],
                        "odometer_m": odometer_m,
                        "traverse_m": traverse_m,
                    },
                )
            )
        elif nxt == reference:
            out.append(
                Emit(
                    Event.RETURN_TO_REFERENCE,
                    {
                        "mode": reference,
                        "from_mode": taken,
                        "q_reference": after.q[reference],
                        "odometer_m": odometer_m,
                        "traverse_m": traverse_m,
                    },
                )
            )
    return tuple(out)


GOAL_TOLERANCE_M = 1e-6
"""Ten unit steps of 0.1 m sum to 0.9999999999999999 in floating point: that is 1 m."""


def traverse_done(distance_m: float, goal_m: float) -> bool:
    """Algorithm 1's loop condition: stop once ``d >= Δ`` (to a micrometre)."""
    return distance_m >= goal_m - GOAL_TOLERANCE_M


def max_unit_steps(
    goal_m: float, unit_m: float, no_progress_time_s: float, unit_duration_s: float
) -> int:
    """Return a hard cap on the unit steps of one TRAVERSE (a backstop, never the rule).

    The no-progress rule stops a stuck robot first; this cap only guarantees that the
    loop terminates whatever a plant reports.
    """
    nominal = math.ceil(goal_m / max(unit_m, 1e-6))
    stall = math.ceil(no_progress_time_s / max(unit_duration_s, 1e-6))
    return 20 * nominal + 20 * stall + 100


def progress_rate(distance_m: float, commands: int) -> float | None:
    """Return commands per metre (None when nothing was travelled)."""
    return commands / distance_m if distance_m > 1e-9 else None
