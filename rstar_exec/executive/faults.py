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
    "io-failure",
    "terminated",
    "implausible-motion",
    "tip-over",
    "stuck",
    "fall",
    "transition-drift",  # the plant's in-primitive guards (sim/pybullet/transition_guard.py)
    "off-map",
    "selector-product",
    "selector-no-senses",
    "operator-call",  # not answered by a safe stop: the robot halts in place (runner.halt)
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


def _number(x: object) -> float | None:
    """Return ``x`` as a float if it is a finite number, else None."""
    return float(x) if _finite(x) else None  # type: ignore[arg-type]


_PLANT_NAMED: tuple[FaultKind, ...] = ("tip-over", "stuck", "fall", "implausible-motion")
GUARD_KINDS: tuple[FaultKind, ...] = ("transition-drift", "off-map")
"""Faults the PyBullet plant's guards raise inside a primitive, having stopped it where it
was (limbs held, brakes on): the ground no longer holds the robot where the graph expects
(a transition sliding sideways off its anchor, a wheel at the terrain map's edge), so the
safe stop holds it there too and commands no posture change."""


def check_outcome(outcome: Any, primitive: str) -> Fault | None:
    """Check one plant outcome: a fault code, or a missing / non-finite / impossible value.

    Args:
        outcome: the plant's ``Outcome`` (anything with its attributes).
        primitive: name of the primitive that produced it, for the record.
    """
    code = getattr(outcome, "fault", None)
    if code in GUARD_KINDS:
        guard: FaultKind = code
        tel = getattr(outcome, "telemetry", None) or {}
        at = _number(tel.get("guard_trip_s"))
        when = f" {at:.2f} s into it" if at is not None else ""
        return Fault(
            guard,
            f"{primitive} stopped{when} by the plant's '{code}' guard (limbs held, brakes on)",
            {"code": str(code), "primitive": primitive, "trip_s": at},
        )
    if code in _PLANT_NAMED:
        # a plant that judges terrain without an observation (the surrogate's capability
        # table) names the physics fault itself: the same fault as PyBullet's senses give
        kind: FaultKind = code
        return Fault(
            kind,
            f"{primitive} reported '{code}' (the plant's capability table)",
            {"code": str(code), "primitive": primitive},
        )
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


@dataclass(frozen=True, slots=True)
class MotionLimits:
    """The plant-limits table: how far and how fast any primitive can move the body.

    One home for the plausibility rule's figures; the derivation of each is in the
    physics notes (docs: "Implausible motion") and summarised here.

    Attributes:
        forward_units: a mobility step gains at most this many of its unit distances.
            Fastest legitimate gain measured inside the scenario limits: a drive step
            rolling 1.99 units down a -10 deg slope (the wheels' voltage loop droops
            under the downhill load); 2.5 leaves a quarter of margin.
        slide_mps: a mobility step loses at most this speed times its graph duration.
            Worst legitimate slide measured inside the limits: a walk step dragged
            back 0.62 m in 10 s by a 350 N rope (0.062 m/s); 0.1 m/s leaves 60 %.
        transition_factor: a posture transition moves the body at most this many times
            the largest change of a wheel centre between its two postures (torso frame):
            with one wheel pair held the body moves by about that change (measured
            0.5x to 1.05x on firm ground, up to 1.1x at -10 deg).
        transition_floor_m: added to every transition's and step's displacement bound
            (a transition between near-identical postures still settles a little).
        body_speed_mps: the torso's centre of mass never moves faster than this between
            two physics ticks. The fastest commanded wheel-centre speed in the graph is
            0.37 m/s (the walk's swing), the fastest body speed measured inside the
            limits 0.63 m/s (a walk step on +10 deg); thrown bodies reached 4 to 60 m/s.
        walk_stride_m: a WALK step gains at most this (when it is more than
            ``forward_units`` of its unit). The crawl is the one gait whose footholds
            are not its unit apart: on shaped ground it lengthens a leg's step over an
            edge zone up to ``footing.WALK_MAX_STEP_M`` = 0.32 m (a test holds the two
            equal), and each stride ends with the body over the mean of its four
            footholds, so an honest stride gains at most 0.32 m (all four feet on
            their longest step). Measured (benchmarks/probe_walk_step.py, 0.2 m step,
            edges 0.85-1.1 m, 2026-12-22): the largest honest gain 0.255 m, the stride
            on which the front feet step 0.25-0.32 m onto the top (0.25 m, the
            ``forward_units`` bound, faulted it); level strides 0.08-0.13 m.
    """

    forward_units: float = 2.5
    slide_mps: float = 0.1
    transition_factor: float = 2.0
    transition_floor_m: float = 0.05
    body_speed_mps: float = 1.0
    walk_stride_m: float = 0.32


MOTION_LIMITS = MotionLimits()


@dataclass(frozen=True, slots=True)
class MotionBound:
    """What one primitive can physically do to the body.

    Attributes:
        forward_m: the most it can gain along the heading.
        back_m: the most it can lose along the heading (a non-negative length).
        shift_m: the most the body's centre can move in 3-D over the primitive.
        speed_mps: the fastest the body's centre can move between two physics ticks.
    """

    forward_m: float
    back_m: float
    shift_m: float
    speed_mps: float


def motion_bound(
    kind: str,
    distance_m: float,
    duration_s: float,
    geometry_m: float,
    limits: MotionLimits = MOTION_LIMITS,
    mode: str | None = None,
) -> MotionBound:
    """Return the physical bound of one primitive from its graph figures.

    Args:
        kind: ``mobility`` or ``transition``.
        distance_m: the primitive's unit distance (0 for a transition).
        duration_s: its graph duration.
        geometry_m: the largest change of a wheel centre between its start and end
            postures, torso frame (0 for a mobility step, which returns to its posture).
        limits: the plant-limits table.
        mode: a mobility step's mode (``WALK``: the crawl's longest stride counts too).
    """
    if kind == "mobility":
        forward = limits.forward_units * distance_m
        if mode == "WALK":
            forward = max(forward, limits.walk_stride_m)
        back = limits.slide_mps * duration_s
        reach = max(forward, back) + limits.transition_floor_m
        return MotionBound(forward, back, reach, limits.body_speed_mps)
    reach = limits.transition_factor * geometry_m + limits.transition_floor_m
    return MotionBound(reach, reach, reach, limits.body_speed_mps)


def check_motion(outcome: Any, primitive: str, bound: MotionBound) -> Fault | None:
    """Apply the plausibility rule: no primitive moves the body further than it can.

    Checks the measured distance along the heading against ``[-back_m, forward_m]`` and,
    where the plant reports them (telemetry ``body_shift_m``, ``max_tick_jump_m`` and
    ``tick_s``), the body's 3-D displacement and its largest jump between two ticks.
    A value that is missing or not finite is left to :func:`check_outcome`.

    Returns:
        ``None``, or an ``implausible-motion`` fault naming every figure beyond its bound.
    """
    over: dict[str, dict[str, float]] = {}
    tel = getattr(outcome, "telemetry", None) or {}
    d = _number(getattr(outcome, "distance_m", None))
    if d is not None and not (-bound.back_m <= d <= bound.forward_m):
        over["distance_m"] = {"value": d, "min": -bound.back_m, "max": bound.forward_m}
    shift = _number(tel.get("body_shift_m"))
    if shift is not None and shift > bound.shift_m:
        over["body_shift_m"] = {"value": shift, "max": bound.shift_m}
    jump, tick = _number(tel.get("max_tick_jump_m")), _number(tel.get("tick_s"))
    if jump is not None and tick is not None and tick > 0.0 and jump > bound.speed_mps * tick:
        over["max_tick_jump_m"] = {"value": jump, "max": bound.speed_mps * tick}
    if not over:
        return None
    names = ", ".join(f"{k} {v['value']:.3g}" for k, v in over.items())
    return Fault(
        "implausible-motion",
        f"{primitive} moved the body further than it physically can ({names}): "
        f"the measurement is not believed",
        {"primitive": primitive, "beyond": over},
    )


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


def fault_from_exception(exc: BaseException, command: str) -> Fault:
    """Turn a failure that is not a rule's verdict into a fault (the robot still stops safely).

    An output that could not be written (:class:`~rstar_exec.errors.OutputError`, or an
    ``OSError`` from a writer) is an ``io-failure``; anything else is an ``internal-error``.
    """
    from rstar_exec.errors import OutputError

    kind: FaultKind = "io-failure" if isinstance(exc, (OutputError, OSError)) else "internal-error"
    return Fault(kind, f"{type(exc).__name__}: {exc}", {"command": command})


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
