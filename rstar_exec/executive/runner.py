"""The executive's imperative shell: runs a plan's commands on a plant, one primitive at a time.

It carries out what the functional core decides (:mod:`decisions`, :mod:`faults`) and
what the command handlers (:mod:`handlers`) ask: every primitive goes through
:meth:`Executive.run_primitive`, which executes it, checks the outcome, accounts for it,
writes its telemetry row and applies the budgets; any fault is answered by
:meth:`Executive.safe_stop`. Outcomes are values: a command returns ``None`` (done) or a
:class:`Fault`; nothing a plant or a plan can do raises out of :meth:`Executive.run`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from rstar_exec.executive.decisions import Emit
from rstar_exec.executive.eventlog import Event, EventLog
from rstar_exec.executive.faults import (
    PHYSICS_KINDS,
    Fault,
    check_budgets,
    check_outcome,
    check_physics,
)
from rstar_exec.executive.onboard import Onboard
from rstar_exec.executive.telemetry import TelemetryWriter


@dataclass(frozen=True, slots=True)
class Step:
    """One command of a validated plan, as the executive sees it."""

    index: int
    name: str
    args: Mapping[str, Any]
    line: int = 0


@dataclass(frozen=True, slots=True)
class SolResult:
    """How a sol ended."""

    status: Literal["completed", "stopped", "faulted"]
    next_index: int
    fault: Fault | None = None


@dataclass(frozen=True, slots=True)
class Budgets:
    """The sol's energy and time budgets and the no-progress rule's window."""

    energy_j: float
    time_s: float
    no_progress_distance_m: float
    no_progress_time_s: float
    xi_min_m: float


class Executive:
    """Runs one sol's plan on a plant, writing events and telemetry as it goes.

    Args:
        steps: the plan's commands.
        dictionary: the command dictionary (categories, events, constants).
        graph: the feasibility graph (postures, primitives, paths).
        plant: anything with ``posture`` and ``execute(primitive) -> Outcome``.
        onboard: the working memory (restored from a checkpoint when resuming).
        events, telemetry: the writers.
        budgets: budgets and fault-protection constants.
        sol, attempt: for the records.
        before_command: called with each command index before it runs (reseeds the
            plant's randomness from (seed, index)).
        after_command: called with the next index after each completed command (and
            with the terminal status at the end): writes the checkpoint.
        progress: receives a one-line progress text per unit step.
    """

    def __init__(
        self,
        *,
        steps: Sequence[Step],
        dictionary: Any,
        graph: Any,
        plant: Any,
        onboard: Onboard,
        events: EventLog,
        telemetry: TelemetryWriter,
        budgets: Budgets,
        sol: int = 0,
        attempt: int = 0,
        before_command: Callable[[int], None] | None = None,
        after_command: Callable[[int, str], None] | None = None,
        progress: Callable[[str], None] | None = None,
    ) -> None:
        self.steps = tuple(steps)
        self.dictionary = dictionary
        self.graph = graph
        self.plant = plant
        self.onboard = onboard
        self.events = events
        self.telemetry = telemetry
        self.budgets = budgets
        self.sol = sol
        self.attempt = attempt
        self._before = before_command
        self._after = after_command
        self._progress = progress
        self.cmd_index: int | None = None
        self.out_dir: Any = None  # where products go (DOWNLINK DEM); None: nowhere
        self.last_observation: Any = None  # the last Observation with a DEM
        self.cmd_name = ""
        self.step_no = 0
        self.stop_requested = False

    # -- events and telemetry ----------------------------------------------------------
    def emit(self, event: Event, **args: Any) -> None:
        """Write one event, stamped with the sol time and the current command."""
        self.events.emit(event, args, time_s=self.onboard.time_s, cmd_index=self.cmd_index)

    def apply(self, effects: Sequence[Emit]) -> None:
        """Carry out the core's effects (events to write)."""
        for eff in effects:
            self.emit(eff.event, **eff.args)

    def record(
        self,
        primitive: Any,
        outcome: Any,
        *,
        cost: float | None = None,
        q: Mapping[str, float] | None = None,
    ) -> None:
        """Write the telemetry row of one primitive."""
        ob = self.onboard
        row: dict[str, Any] = {
            "sol": self.sol,
            "cmd_index": self.cmd_index,
            "attempt": self.attempt,
            "step": self.step_no,
            "primitive": primitive.name,
            "kind": primitive.kind,
            "time_s": ob.time_s,
            "distance_m": ob.distance_m,
            "energy_j": ob.energy_j,
            "mode": ob.mode,
            "posture": self.plant.posture,
            "cost_j_per_m": cost,
        }
        for m in self.graph.modes:
            row[f"lb_{m}"] = ob.lower_bounds[m]
            row[f"q_{m}"] = None if q is None else q[m]
        header = set(self.telemetry.header)
        for name, value in getattr(outcome, "telemetry", {}).items():
            if name in header and name not in row:
                row[name] = value
        self.telemetry.write(row)
        self.step_no += 1
        if self._progress is not None:
            self._progress(
                f"sol {self.sol} cmd {(self.cmd_index or 0) + 1}/{len(self.steps)} "
                f"{self.cmd_name} d={ob.distance_m:.2f} m mode={ob.mode or '-'} "
                f"posture={self.plant.posture}"
            )

    # -- primitives ----------------------------------------------------------------------
    def run_primitive(self, primitive: Any, *, unit_step: bool = False) -> tuple[Any, Fault | None]:
        """Execute one graph edge, check and account for its outcome.

        Returns:
            (outcome, fault): the outcome (None if the plant raised) and the fault found
            by the measurement or budget rules, if any. Measured figures are added to
            the totals only when they are usable.
        """
        if self.plant.posture != primitive.from_posture:
            # An invariant: an edge only runs from its own start posture.
            return None, Fault(
                "no-path",
                f"{primitive.name} needs posture "
                f"{primitive.from_posture}, robot is in {self.plant.posture}",
                {"primitive": primitive.name},
            )
        try:
            outcome = self.plant.execute(primitive)
        except Exception as exc:  # noqa: BLE001 - a plant failure is a fault, not a crash
            return None, Fault(
                "plant-error",
                f"plant failed on {primitive.name}: {type(exc).__name__}: {exc}",
                {"primitive": primitive.name},
            )
        obs = getattr(outcome, "observation", None)
        if obs is not None and getattr(obs, "dem", None) is not None:
            self.last_observation = obs
        # the physics rules first: a tipped robot also fails its joint tracking
        fault = check_physics(outcome, primitive) or check_outcome(outcome, primitive.name)
        if fault is None or fault.kind in ("primitive-fault", *PHYSICS_KINDS):
            usable = all(
                isinstance(v, (int, float)) and math.isfinite(v)
                for v in (outcome.distance_m, outcome.energy_j, outcome.duration_s)
            )
            if usable:
                self.onboard.account(
                    primitive.mode if unit_step else None,
                    outcome.distance_m,
                    outcome.energy_j,
                    outcome.duration_s,
                    unit_step=unit_step,
                )
        if fault is None:
            b = self.budgets
            fault = check_budgets(self.onboard.energy_j, self.onboard.time_s, b.energy_j, b.time_s)
        return outcome, fault

    def run_path(self, primitives: Sequence[Any]) -> Fault | None:
        """Run posture transitions in order; a POSTURE_REACHED event at the end."""
        for prim in primitives:
            outcome, fault = self.run_primitive(prim)
            if outcome is not None:
                self.record(prim, outcome)
            if fault is not None:
                return fault
        if primitives:
            self.emit(
                Event.POSTURE_REACHED,
                posture=self.plant.posture,
                primitives=[p.name for p in primitives],
            )
        return None

    def goto_posture(self, posture: str) -> Fault | None:
        """Move to ``posture`` along the graph's cheapest transition path."""
        try:
            path = self.graph.shortest_path(self.plant.posture, posture)
        except Exception as exc:  # noqa: BLE001 - GraphError: no path is a fault
            return Fault(
                "no-path",
                f"no path from {self.plant.posture} to {posture}: {exc}",
                {"from": self.plant.posture, "to": posture},
            )
        fault = self.run_path(path.primitives)
        if fault is None:
            mode = self.graph.posture(posture).mode
            self.onboard.mode = mode
        return fault

    # -- fault response ------------------------------------------------------------------
    def safe_stop(self, fault: Fault) -> None:
        """Stop in the graph's safe posture (best effort, never raises) and record it."""
        target = self.graph.safe_posture
        reached = self.plant.posture == target
        problem = ""
        if not reached:
            try:
                path = self.graph.shortest_path(self.plant.posture, target)
            except Exception as exc:  # noqa: BLE001 - record, never raise, in a safe stop
                path, problem = None, f"no path to {target}: {exc}"
            if path is not None:
                for prim in path.primitives:
                    outcome, second = self.run_primitive(prim)
                    if outcome is not None:
                        self.record(prim, outcome)
                    if second is not None and second.kind not in ("energy-budget", "time-budget"):
                        # Budgets do not stop a safe stop; a broken primitive does.
                        problem = second.message
                        break
                reached = self.plant.posture == target
        self.onboard.mode = self.graph.posture(self.plant.posture).mode
        self.emit(
            Event.SAFE_STOP,
            posture=self.plant.posture,
            reason=fault.message,
            fault=fault.kind,
            reached_safe_posture=reached,
            safe_posture=target,
            problem=problem,
        )

    # -- the sol -------------------------------------------------------------------------
    def run(self, start_index: int = 0) -> SolResult:
        """Run the plan from ``start_index`` to its end, a STOP, or a fault."""
        from rstar_exec.executive.handlers import dispatch

        for step in self.steps[start_index:]:
            self.cmd_index, self.cmd_name = step.index, step.name
            if self._before is not None:
                self._before(step.index)
            self.emit(
                Event.CMD_DISPATCHED,
                index=step.index,
                cmd=step.name,
                line=step.line,
                args=dict(step.args),
            )
            try:
                fault = self._preconditions(step)
                if fault is None:
                    fault = dispatch(self, step)
            except Exception as exc:  # noqa: BLE001 - a bug must still leave the robot safe
                fault = Fault(
                    "internal-error", f"{type(exc).__name__}: {exc}", {"command": step.name}
                )
            if fault is not None:
                self.emit(
                    Event.FAULT,
                    code=fault.kind,
                    detail=fault.message,
                    kind=fault.kind,
                    details=fault.details,
                    posture=self.plant.posture,
                )
                self.onboard.failed += 1
                self.emit(
                    Event.CMD_FAILED,
                    index=step.index,
                    cmd=step.name,
                    reason=fault.message,
                    fault=fault.kind,
                    response="EXECUTION_ERROR",
                )
                self.safe_stop(fault)
                self.cmd_index = None
                return SolResult("faulted", step.index, fault)
            self.onboard.executed += 1
            self.emit(
                Event.CMD_COMPLETED,
                index=step.index,
                cmd=step.name,
                response="OK",
                distance_m=self.onboard.distance_m,
                energy_j=self.onboard.energy_j,
            )
            if self._after is not None:
                self._after(step.index + 1, "running")
            if self.stop_requested:
                self.cmd_index = None
                return SolResult("stopped", step.index + 1)
        self.cmd_index = None
        return SolResult("completed", len(self.steps))

    def _preconditions(self, step: Step) -> Fault | None:
        command = self.dictionary.commands[step.name]
        for pre in command.preconditions:
            if self.plant.posture != pre.posture:
                fault = self.goto_posture(pre.posture)
                if fault is not None:
                    return fault
        return None
