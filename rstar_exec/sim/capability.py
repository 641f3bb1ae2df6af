"""What each mobility mode can get over: the capability table and the obstacles it judges.

One home for three things both plants and the capability sweep share:

- **the outcome of meeting an obstacle**, defined spatially (:class:`TraverseRule`): *over*
  = the body centre passed the obstacle's far edge plus the stance's rear-wheel offset plus
  a margin (every wheel is past it) within a step budget; *stuck* = the plant's ``stuck``
  fault, or progress over the last ``stuck_steps`` unit steps below ``stuck_fraction`` of
  the unit distance per step, or the budget ran out short of the goal; *faulted* = any
  other plant fault (``fall``, ``tip-over``, ``joint-tracking``, ``implausible-motion``,
  or the guard's ``off-map``: slid sideways to the map's edge);
- **the obstacles of a terrain** (:func:`obstacles`): each feature of a scenario's
  ``terrain:`` section as the sizes the table is measured along (``AXES``), in metres along
  the traverse;
- **the table** (:class:`CapabilityTable`, file ``data/capability.yaml``, written by
  ``benchmarks/bench_mode_capability.py --write-table``): per mode and axis, the outcome
  measured on the PyBullet plant at each swept size.

The surrogate reads the table (:mod:`rstar_exec.sim.terrain`): a size up to the largest
measured over (below the first failure) is over, a larger one takes the outcome of the
next measured failure (:meth:`AxisFigure.verdict`; sizes between two measured ones were
not measured, so the table is conservative).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from rstar_exec.errors import InputError
from rstar_exec.schema_errors import located
from rstar_exec.sim import terrain_geometry as tg
from rstar_exec.yamlio import load_file

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph

CAPABILITY_YAML = Path(__file__).with_name("data") / "capability.yaml"

Axis = Literal["step-up", "step-down", "ramp", "side-slope", "log", "ditch", "rubble", "track-box"]
AXES: tuple[Axis, ...] = (
    "step-up",
    "step-down",
    "ramp",
    "side-slope",
    "log",
    "ditch",
    "rubble",
    "track-box",
)
"""The sizes an obstacle is measured along, with their units in :data:`AXIS_UNITS`."""

AXIS_UNITS: dict[str, str] = {
    "step-up": "m high",
    "step-down": "m deep",
    "ramp": "deg",
    "side-slope": "deg",
    "log": "m diameter",
    "ditch": "m wide (0.2 m deep)",
    "rubble": "rocks/m2 (5-25 cm)",
    "track-box": "m high (under one track)",
}

Beyond = Literal["stuck", "tip-over", "fall", "joint-tracking", "implausible-motion", "off-map"]
OUTCOMES = ("over", "stuck", "faulted")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Cell(_Strict):
    """One measured size along an axis and what the mode did there."""

    size: Annotated[float, Field(ge=0.0, le=100.0, allow_inf_nan=False)]
    outcome: Literal["over"] | Beyond


class AxisFigure(_Strict):
    """What one mode did along one axis at each measured size (ascending sizes)."""

    cells: tuple[Cell, ...] = Field(max_length=50, strict=False)
    """Empty: not measured yet (a partial sweep); the surrogate then lets the mode over,
    as it did before it read terrain, and the docs table says "(not run)"."""

    @property
    def max_over(self) -> float | None:
        """The largest size measured over below the first failure (None: none)."""
        best = None
        for c in self.cells:
            if c.outcome != "over":
                break
            best = c.size
        return best

    def verdict(self, size: float) -> str | None:
        """Return None (over) or the outcome code of meeting ``size``.

        Over up to :attr:`max_over`; above it, the outcome of the smallest failing cell at
        or above ``size`` (the next measured failure), else of the largest failing cell,
        else (every size was over: beyond the measured range) ``stuck``. Not measured
        (no cells): over.
        """
        if not self.cells:
            return None
        top = self.max_over
        if top is not None and size <= top + 1e-9:
            return None
        fails = [c for c in self.cells if c.outcome != "over"]
        for c in fails:
            if c.size >= size - 1e-9:
                return c.outcome
        return fails[-1].outcome if fails else "stuck"


ModeTable = dict[Axis, AxisFigure]


class CapabilityTable(_Strict):
    """The per-mode capability table (the sweep's figures)."""

    source: str = Field(default="", max_length=500)
    DRIVE: ModeTable
    INCHWORM: ModeTable
    SCULL: ModeTable
    WALK: ModeTable

    def figure(self, mode: str, axis: str) -> AxisFigure:
        """Return the figure of ``mode`` along ``axis``."""
        return getattr(self, mode)[axis]

    def verdict(self, mode: str, axis: str, size: float) -> str | None:
        """Return None (over) or the outcome code of meeting ``size`` along ``axis``."""
        return self.figure(mode, axis).verdict(size)


def load_capability(path: str | Path | None = None) -> CapabilityTable:
    """Load and validate the capability table (None: the shipped one), every problem located.

    Raises:
        InputError: located diagnostics (unknown modes or axes, a missing axis, bad sizes).
    """
    doc = load_file(CAPABILITY_YAML if path is None else path)
    try:
        table = CapabilityTable.model_validate(doc.data)
    except ValidationError as exc:
        raise InputError(located(doc, exc, "capability-schema", model=CapabilityTable)) from None
    missing = [f"{m}.{a}" for m in ("DRIVE", "INCHWORM", "SCULL", "WALK") for a in AXES]
    missing = [k for k in missing if k.split(".")[1] not in getattr(table, k.split(".")[0])]
    if missing:
        from rstar_exec.diagnostics import Diagnostic

        line, col = doc.locate(())
        raise InputError(
            [
                Diagnostic(
                    doc.path,
                    line,
                    col,
                    "capability-schema",
                    f"the table has no figure for {', '.join(missing)}",
                )
            ]
        )
    return table


@functools.cache
def load_default() -> CapabilityTable:
    """Return the shipped table, read and validated once per process."""
    return load_capability()


# -- the robot's footprint and the spatial rule ------------------------------------------


@dataclass(frozen=True, slots=True)
class Footprint:
    """Where a stance's wheels stand, in the body frame (from the graph's joint values)."""

    front_m: float  # the front wheels' leading edge ahead of the body centre
    rear_m: float  # the rear wheel centres behind it
    axle_front_m: float
    axle_rear_m: float
    track_half_m: float


def footprint(graph: FeasibilityGraph, mode: str) -> Footprint:
    """Return the footprint of ``mode``'s stance (forward kinematics, pure numpy)."""
    from rstar_exec.sim.pybullet.kinematics import wheel_centres
    from rstar_exec.sim.pybullet.model import WHEEL_RADIUS

    q = np.array(graph.postures[graph.mode_posture(mode)].joints)
    w = wheel_centres(q)
    front, rear = float(w[:, 0].max()), float(-w[:, 0].min())
    return Footprint(front + WHEEL_RADIUS, rear, front, rear, float(np.abs(w[:, 1]).mean()))


@dataclass(frozen=True, slots=True)
class TraverseRule:
    """The one definition of over / stuck / faulted (module docstring).

    Attributes:
        margin_m: past the far edge by the rear-wheel offset plus this.
        stuck_steps: the window of the windowed stuck rule.
        stuck_fraction: of the unit distance per step, averaged over the window (the
            physics ``stuck`` rule's fraction, applied to a window).
        budget_factor: the step budget is this times the nominal steps to the goal, plus
            ``stuck_steps`` (generous: a mode that keeps moving, however slowly, is not
            stuck until it has spent three times its nominal time).
    """

    margin_m: float = 0.05
    stuck_steps: int = 3
    stuck_fraction: float = 0.1
    budget_factor: float = 3.0

    def goal_m(self, far_m: float, foot: Footprint) -> float:
        """Return the body position that counts as over an obstacle ending at ``far_m``."""
        return far_m + foot.rear_m + self.margin_m

    def budget(self, goal_m: float, unit_m: float) -> int:
        """Return the step budget for reaching ``goal_m`` from 0 in unit steps."""
        return int(math.ceil(self.budget_factor * max(goal_m, 0.0) / unit_m)) + self.stuck_steps

    def stalled(self, gains: list[float], unit_m: float) -> bool:
        """Whether the last ``stuck_steps`` gains add up to too little."""
        if len(gains) < self.stuck_steps:
            return False
        window = gains[-self.stuck_steps :]
        return sum(window) < self.stuck_fraction * unit_m * self.stuck_steps


TRAVERSE_RULE = TraverseRule()


def outcome_of(code: str | None) -> str:
    """Return ``over`` / ``stuck`` / ``faulted`` for a fault code (None: over)."""
    if code is None:
        return "over"
    return "stuck" if code == "stuck" else "faulted"


# -- obstacles of a terrain --------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Obstacle:
    """One thing in the way, as the table measures it: an axis, a size, its x extent."""

    axis: Axis
    size: float
    near_m: float
    far_m: float


def _covers(y0: float, y1: float, track: float) -> tuple[bool, bool]:
    """Return (covers the right track, covers the left track) for a lateral extent."""
    return y0 <= -track <= y1, y0 <= track <= y1


def obstacles(terrain: tg.TerrainSpec | None, track_half_m: float = 0.53) -> tuple[Obstacle, ...]:
    """Return the obstacles of a terrain section, in the table's axes, sorted by near edge.

    A box across both tracks is a step up and a step down; under one track a ``track-box``;
    between the tracks nothing (the body straddles it). A mound is a ramp of its steepest
    flank (pi h / 2R). A ``dem`` file is not judged (no axis describes it).
    """
    out: list[Obstacle] = []
    if terrain is None:
        return ()
    hw = terrain.half_width_m
    for f in terrain.features:
        if isinstance(f, tg.Step):
            axis: Axis = "step-up" if f.height_m > 0 else "step-down"
            out.append(Obstacle(axis, abs(f.height_m), f.at_m, f.at_m))
        elif isinstance(f, tg.Box):
            right, left = _covers(f.y_m - f.width_m / 2, f.y_m + f.width_m / 2, track_half_m)
            end = f.at_m + f.length_m
            if right and left:
                out.append(Obstacle("step-up", f.height_m, f.at_m, f.at_m))
                out.append(Obstacle("step-down", f.height_m, end, end))
            elif right or left:
                out.append(Obstacle("track-box", f.height_m, f.at_m, end))
        elif isinstance(f, tg.Stairs):
            axis = "step-up" if f.rise_m > 0 else "step-down"
            out.append(Obstacle(axis, abs(f.rise_m), f.at_m, f.at_m + (f.count - 1) * f.run_m))
        elif isinstance(f, tg.Ramp):
            out.append(Obstacle("ramp", abs(f.angle_deg), f.at_m, f.at_m + f.length_m))
        elif isinstance(f, tg.SideSlope):
            out.append(Obstacle("side-slope", abs(f.angle_deg), f.at_m, f.at_m + f.length_m))
        elif isinstance(f, tg.Log):
            r = f.diameter_m / 2
            half, y = (hw, 0.0) if f.length_m is None else (f.length_m / 2, f.y_m)
            if any(_covers(y - half, y + half, track_half_m)):
                out.append(Obstacle("log", f.diameter_m, f.at_m - r, f.at_m + r))
        elif isinstance(f, tg.Ditch):
            out.append(Obstacle("ditch", f.width_m, f.at_m, f.at_m + f.width_m))
        elif isinstance(f, tg.Mound):
            flank = math.degrees(math.atan(math.pi * abs(f.height_m) / (2 * f.radius_m)))
            out.append(Obstacle("ramp", flank, f.at_m - f.radius_m, f.at_m + f.radius_m))
        elif isinstance(f, tg.Rubble):
            out.append(Obstacle("rubble", f.density_per_m2, f.at_m, f.at_m + f.length_m))
    return _merge_risers(sorted(out, key=lambda o: (o.near_m, o.far_m)))


def _merge_risers(obs: list[Obstacle]) -> tuple[Obstacle, ...]:
    """Add steps of one direction at the same x into one (stacked boxes end in one drop)."""
    out: list[Obstacle] = []
    for o in obs:
        last = out[-1] if out else None
        if (
            last is not None
            and o.axis == last.axis
            and o.axis in ("step-up", "step-down")
            and abs(o.near_m - last.near_m) < 1e-6
            and o.near_m == o.far_m
        ):
            out[-1] = Obstacle(o.axis, last.size + o.size, last.near_m, last.far_m)
        else:
            out.append(o)
    return tuple(out)


def body_height_profile(terrain: tg.TerrainSpec, foot: Footprint) -> tuple[np.ndarray, np.ndarray]:
    """Return (x, z): the mean ground height under the four wheels with the body at x.

    Sampled every map resolution over the map, each wheel's height linearly interpolated
    along x in the grid row nearest its track (a ramp's rise comes out exact); the
    surrogate charges the rise of this height over a step as climb energy.
    """
    hmap = terrain.height_map()
    ny, nx = hmap.heights.shape
    grid_x = hmap.x_min + hmap.resolution * np.arange(nx)
    xs = np.arange(terrain.x_min_m + foot.axle_rear_m, terrain.x_max_m - foot.axle_front_m, 0.02)
    z = np.zeros_like(xs)
    for dx in (foot.axle_front_m, -foot.axle_rear_m):
        for y in (foot.track_half_m, -foot.track_half_m):
            j = min(max(int(round((y - hmap.y_min) / hmap.resolution)), 0), ny - 1)
            z += np.interp(xs + dx, grid_x, hmap.heights[j])
    return xs, z / 4.0
