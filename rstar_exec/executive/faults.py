"""Fault-protection rules as pure functions: an outcome and the running totals in, a fault out.

Each rule returns ``None`` (nominal) or a :class:`Fault` value naming the rule; the shell
responds to any fault the same way: stop in the safe posture through the graph, record
why, skip the rest of the sol (exit 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

FaultKind = Literal[
    "bad-measurement",
    "primitive-fault",
    "no-progress",
    "energy-budget",
    "time-budget",
    "plant-error",
    "no-path",
    "internal-error",
    "tip-over",
    "stuck",
    "fall",
]


@dataclass(frozen=True, slots=True)
class Fault:
    """Why the executive must stop: the rule that fired and its evidence."""

    kind: FaultKind
    message: str
    details: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class ProgressMark:
    """Where and when the robot last gained ``no_progress_distance_m``."""

    time_s: float
    distance_m: float


def _finite(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def check_outcome(outcome: Any, primitive: str) -> Fault | None:
    """Check one plant outcome: a fault code, or a missing / non-finite / impossible value.

    Args:
        outcome: the plant's ``Outcome`` (anything with its attributes).
        primitive: name of the primitive that produced it, for the record.
    """
    code = getattr(outcome, "fault", None)
    if code is not None:
        return Fault(
            "primitive-fault",
            f"{primitive} reported fault '{code}'",
            {"code": str(code), "primitive": primitive},
        )
    bad = {}
    for name in ("distance_m", "energy_j", "duration_s"):
        value = getattr(outcome, name, None)
        if not _finite(value):
            bad[name] = None if value is None else str(value)
    if not bad:
        if outcome.energy_j < 0.0:
            bad["energy_j"] = outcome.energy_j
        if outcome.duration_s <= 0.0:
            bad["duration_s"] = outcome.duration_s
    if bad:
        names = ", ".join(sorted(bad))
        return Fault(
            "bad-measurement",
            f"{primitive} returned an unusable {names}",
            {"primitive": primitive, "values": bad},
        )
    return None


def check_progress(
    mark: ProgressMark, time_s: float, distance_m: float, need_m: float, within_s: float
) -> tuple[ProgressMark, Fault | None]:
    """Apply the no-progress rule: gain ``need_m`` within every ``within_s`` of moving.

    Args:
        mark: the last time/distance at which enough progress was seen.
        time_s: elapsed traverse time now.
        distance_m: traverse distance now.
        need_m: the dictionary's ``no_progress_distance_m``.
        within_s: the dictionary's ``no_progress_time_s``.

    Returns:
        The new mark, and a ``no-progress`` fault if the window ran out.
    """
    if distance_m >= mark.distance_m + need_m:
        return ProgressMark(time_s, distance_m), None
    if time_s - mark.time_s > within_s:
        return mark, Fault(
            "no-progress",
            f"gained {distance_m - mark.distance_m:.3f} m in "
            f"{time_s - mark.time_s:.1f} s (need {need_m} m within {within_s} s)",
            {
                "since_s": mark.time_s,
                "at_distance_m": mark.distance_m,
                "distance_m": distance_m,
                "time_s": time_s,
            },
        )
    return mark, None


def check_budgets(
    energy_j: float, time_s: float, energy_budget_j: float, time_budget_s: float
) -> Fault | None:
    """Apply the sol's energy and time budgets (cumulative over the sol)."""
    if energy_j > energy_budget_j:
        return Fault(
            "energy-budget",
            f"sol energy {energy_j:.1f} J exceeds the budget {energy_budget_j:.1f} J",
            {"energy_j": energy_j, "budget_j": energy_budget_j},
        )
    if time_s > time_budget_s:
        return Fault(
            "time-budget",
            f"sol time {time_s:.1f} s exceeds the budget {time_budget_s:.1f} s",
            {"time_s": time_s, "budget_s": time_budget_s},
        )
    return None


# -- physics faults: read from the plant's Observation (sim/observation.py) -----------------


@dataclass(frozen=True, slots=True)
class PhysicsLimits:
    """Limits of the physics fault rules.

    Attributes:
        tilt_rad: tip-over beyond this pitch or roll (29 deg: well past the 20 deg
            ramps the gaits are asked to climb, short of where the body rolls over).
        stuck_fraction: a commanded unit step that gains less than this fraction of its
            unit distance (forward or back) is stuck.
        fall_margin_m: a fall when the body comes this far below its stance height
            above the ground under it.
    """

    tilt_rad: float = 0.5
    stuck_fraction: float = 0.1
    fall_margin_m: float = 0.2


PHYSICS_KINDS = ("tip-over", "stuck", "fall")


def check_physics(
    outcome: Any, primitive: Any, limits: PhysicsLimits = PhysicsLimits()
) -> Fault | None:
    """Apply the fall, tip-over and stuck rules (in that order) to one outcome's observation.

    A fall comes first: a robot that drops nose first into a ditch also tilts, and the
    drop is what happened.

    ``stuck`` applies on shaped terrain only (an observation with a DEM): on the plane
    scenarios a pulled step gaining little is slip, R*'s to answer by switching mode.

    Args:
        outcome: the plant's ``Outcome``; no observation, no physics faults.
        primitive: the graph primitive it ran (``name``, ``kind``, ``distance_m``).
        limits: the rules' limits.
    """
    obs = getattr(outcome, "observation", None)
    if obs is None or len(obs.trace) == 0:
        return None
    name = primitive.name
    low = float(obs.channel("body_height_m").min())
    stance = float(obs.stance_height_m)
    if math.isfinite(stance) and low < stance - limits.fall_margin_m:
        return Fault(
            "fall",
            f"{name}: body {low:.3f} m above the ground, its stance holds it at {stance:.3f} m",
            {"primitive": name, "body_height_m": low, "stance_height_m": stance},
        )
    pitch = float(abs(obs.channel("pitch_rad")).max())
    roll = float(abs(obs.channel("roll_rad")).max())
    if max(pitch, roll) > limits.tilt_rad:
        return Fault(
            "tip-over",
            f"{name}: body tilted to pitch {pitch:.3f} / roll {roll:.3f} rad "
            f"(limit {limits.tilt_rad} rad)",
            {"primitive": name, "pitch_rad": pitch, "roll_rad": roll},
        )
    gained = getattr(outcome, "distance_m", math.nan)
    unit = float(getattr(primitive, "distance_m", 0.0) or 0.0)
    if (
        obs.dem is not None
        and primitive.kind == "mobility"
        and unit > 0.0
        and _finite(gained)
        and abs(gained) < limits.stuck_fraction * unit
    ):
        return Fault(
            "stuck",
            f"{name}: gained {gained:.4f} m of a commanded {unit} m",
            {"primitive": name, "distance_m": gained, "unit_distance_m": unit},
        )
    return None
