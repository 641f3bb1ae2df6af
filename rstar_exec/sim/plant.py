"""The Plant protocol: what the executive drives, whatever the robot is made of.

A plant executes one feasibility-graph edge (a primitive) at a time and reports what it
measured. Both the surrogate (fast stochastic energy model) and the PyBullet robot
implement it, and both read the same scenario file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph.model import Primitive
    from rstar_exec.sim.observation import Observation


@dataclass(frozen=True, slots=True)
class Outcome:
    """What one primitive did, as measured.

    Attributes:
        distance_m: progress along the commanded heading, signed (slip can make it
            negative); NaN when the odometry gave no measurement.
        energy_j: electrical energy spent; NaN when power was not measured.
        duration_s: time the primitive took.
        telemetry: channel name -> value (NaN allowed), for the telemetry file.
        fault: None, or a fault code (``locked-wheel``, ``joint-tracking``, ...).
        observation: what the robot sensed (``observation.py``); None from a plant
            that cannot see (the surrogate).
    """

    distance_m: float
    energy_j: float
    duration_s: float
    telemetry: Mapping[str, float] = field(default_factory=dict)
    fault: str | None = None
    observation: Observation | None = None


@runtime_checkable
class Plant(Protocol):
    """A robot, real or simulated, that executes feasibility-graph edges."""

    posture: str

    def execute(self, primitive: Primitive) -> Outcome:
        """Run one primitive from the current posture and report what was measured."""
        ...
