"""Drive one mode's unit primitive at an obstacle until it is over, stuck or faulted.

The judge of the capability sweep and of the two-plant agreement test: it applies the
executive's own fault rules to each outcome, in the runner's order (physics, outcome,
plausibility), and the spatial rule of :class:`~rstar_exec.sim.capability.TraverseRule`.
Any plant (``Plant`` protocol) with a ``position_m``: the true body position.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rstar_exec.executive.faults import (
    check_motion,
    check_outcome,
    check_physics,
    motion_bound,
)
from rstar_exec.sim.capability import TRAVERSE_RULE, TraverseRule, outcome_of


@dataclass(frozen=True, slots=True)
class Traverse:
    """How one single-mode traverse ended.

    Attributes:
        outcome: ``over``, ``stuck`` or ``faulted``.
        code: None (over), ``stuck`` or the fault kind (``fall``, ``tip-over``, ...).
        reached_m: the true body position at the end.
        energy_j: energy of all steps run (the faulted one included).
        time_s: their duration.
        steps: unit steps run.
    """

    outcome: str
    code: str | None
    reached_m: float
    energy_j: float
    time_s: float
    steps: int


def step_fault(outcome: Any, primitive: Any) -> str | None:
    """Return the fault code the executive would raise for one outcome (None: nominal).

    A plant's own fault code (``primitive-fault``) is named by that code.
    """
    bound = motion_bound(
        "mobility", primitive.distance_m, primitive.duration_s, 0.0, mode=primitive.mode
    )
    fault = (
        check_physics(outcome, primitive)
        or check_outcome(outcome, primitive.name)
        or check_motion(outcome, primitive.name, bound)
    )
    if fault is None:
        return None
    if fault.kind == "primitive-fault":
        return str(fault.details.get("code", fault.kind))
    return fault.kind


def traverse(
    plant: Any, primitive: Any, goal_m: float, rule: TraverseRule = TRAVERSE_RULE
) -> Traverse:
    """Run ``primitive`` on ``plant`` until the body passes ``goal_m``, sticks or faults.

    Args:
        plant: the plant, placed in the primitive's stance.
        primitive: a mobility primitive (its unit distance sizes the budget).
        goal_m: the true body position that counts as over.
        rule: the spatial rule.
    """
    unit = primitive.distance_m
    gains: list[float] = []
    energy = time = 0.0
    code: str | None = None
    budget = rule.budget(goal_m - plant.position_m, unit)
    while plant.position_m < goal_m:
        if len(gains) >= budget or rule.stalled(gains, unit):
            code = "stuck"
            break
        before = plant.position_m
        out = plant.execute(primitive)
        energy += out.energy_j
        time += out.duration_s
        gains.append(plant.position_m - before)
        code = step_fault(out, primitive)
        if code is not None:
            break
    return Traverse(outcome_of(code), code, plant.position_m, energy, time, len(gains))
