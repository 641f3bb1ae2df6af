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

import numpy as np

from rstar_exec.errors import OutputError
from rstar_exec.executive.decisions import Emit
from rstar_exec.executive.eventlog import Event, EventLog
from rstar_exec.executive.faults import (
    GUARD_KINDS,
    PHYSICS_KINDS,
    Fault,
    MotionBound,
    check_budgets,
    check_motion,
    check_outcome,
    check_physics,
    fault_from_exception,
    motion_bound,
)
from rstar_exec.executive.onboard import Onboard
from rstar_exec.executive.selection import RSTAR_DEFAULT
from rstar_exec.executive.state import CheckpointStatus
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

    status: Literal["completed", "stopped", "faulted", "halted"]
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
        progress: receives a one-line progress text when a command starts and after
            every primitive (command counted from 1, odometer, energy, mode, posture).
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
        after_command: Callable[[int, CheckpointStatus], None] | None = None,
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
        self.products_dir: Any = None  # the folder of SELECTOR_SET's model products
        self.selector: Any = RSTAR_DEFAULT  # the loaded selector (executive/selection.py)
        self.cmd_name = ""
        self.step_no = 0
        self.stop_requested = False
        # set by a SIGTERM/SIGINT (executive/signals.py): the primitive under way ends,
        # no further one starts, and the sol ends in a safe stop
        self.termination: str | None = None
        self._stopping = False
        self._bounds: dict[str, MotionBound] = {}

    def motion_bound(self, primitive: Any) -> MotionBound:
        """Return (and cache) what ``primitive`` can physically do, from the graph."""
        bound = self._bounds.get(primitive.name)
        if bound is None:
            from rstar_exec.sim.pybullet.kinematics import posture_shift_m

            geometry = 0.0
            if primitive.kind == "transition":
                postures = self.graph.postures
                geometry = posture_shift_m(
                    np.array(postures[primitive.from_posture].joints),
                    np.array(postures[primitive.to_posture].joints),
                )
            bound = motion_bound(
                primitive.kind,
                primitive.distance_m,
                primitive.duration_s,
                geometry,
                mode=getattr(primitive, "mode", None),
            )
            self._bounds[primitive.name] = bound
        return bound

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
        model: Any = None,
    ) -> None:
        """Write the telemetry row of one primitive.

        ``q`` is R*'s action values; ``model`` the terrain model's assessment that chose or
        permitted this step (``qm_*`` its mean Q, ``qp_*`` its P(Q > 0); LEARNED, GUARDED).
        """
        ob = self.onboard
        row: dict[str, Any] = {
            "sol": self.sol,
            "command": None if self.cmd_index is None else self.cmd_index + 1,
            "attempt": self.attempt,
            "step": self.step_no,
            "primitive": primitive.name,
            "kind": primitive.kind,
            "time_s": ob.time_s,
            "odometer_m": ob.distance_m,
            "energy_j": ob.energy_j,
            "mode": ob.mode,
            "posture": self.plant.posture,
            "cost_j_per_m": cost,
        }
        for k, m in enumerate(self.graph.modes):
            row[f"lb_{m}"] = ob.lower_bounds[m]
            row[f"q_{m}"] = None if q is None else q[m]
            row[f"qm_{m}"] = None if model is None else model.q[k]
            row[f"qp_{m}"] = None if model is None else model.gate.p_positive[k]
        header = set(self.telemetry.header)
        for name, value in getattr(outcome, "telemetry", {}).items():
            if name in header and name not in row:
                row[name] = value
        self.telemetry.write(row)
        self.step_no += 1
        self.show_progress()

    def show_progress(self) -> None:
        """Hand the progress display the current command, odometer, energy, mode, posture."""
        if self._progress is None:
            return
        ob = self.onboard
        number = "-" if self.cmd_index is None else str(self.cmd_index + 1)
        self._progress(
            f"sol {self.sol} command {number}/{len(self.steps)} {self.cmd_name}: "
            f"odometer {ob.distance_m:.2f} m, {ob.energy_j:,.0f} J, {ob.time_s:,.0f} s, "
            f"mode {ob.mode or '-'}, posture {self.plant.posture}"
        )

    # -- primitives ----------------------------------------------------------------------
    def run_primitive(self, primitive: Any, *, unit_step: bool = False) -> tuple[Any, Fault | None]:
        """Execute one graph edge, check and account for its outcome.

        Returns:
            (outcome, fault): the outcome (None if the plant raised) and the fault found
            by the measurement or budget rules, if any. Measured figures are added to
            the totals only when they are usable.
        """
        if self.termination is not None and not self._stopping:
            return None, Fault(
                "terminated",
                f"{self.termination} received: no further primitive, the sol ends in a safe stop",
                {"signal": self.termination, "primitive": primitive.name},
            )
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
        implausible = check_motion(outcome, primitive.name, self.motion_bound(primitive))
        if implausible is not None:
            # The body was thrown or slid beyond what the primitive can do: the time and
            # energy were spent, but the distance is not believed (not counted, and the
            # handler never feeds this step to R*).
            e, t = outcome.energy_j, outcome.duration_s
            if all(isinstance(v, (int, float)) and math.isfinite(v) for v in (e, t)):
                self.onboard.account(None, 0.0, max(e, 0.0), max(t, 0.0), unit_step=False)
            return outcome, implausible
        if fault is None or fault.kind in ("primitive-fault", *PHYSICS_KINDS, *GUARD_KINDS):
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
            self.show_progress()  # the display must not keep the mode left behind
        return fault

    # -- fault response ------------------------------------------------------------------
    def safe_stop(self, fault: Fault) -> None:
        """Stop in the graph's safe posture (best effort, never raises) and record it.

        When the way to the safe posture cannot even be computed (a posture the graph
        does not know, a bug), the robot is held where it is, brakes on: no primitive is
        commanded, and the SAFE_STOP event says so (``brakes_on``).
        """
        target = self.graph.safe_posture
        self._stopping = True  # a termination request stops commands, not the safe stop
        try:
            reached, problem = self._to_safe_posture(target, fault)
        except Exception as exc:  # noqa: BLE001 - a safe stop must never raise
            reached, problem = False, f"brakes-on stop in place: {type(exc).__name__}: {exc}"
        finally:
            self._stopping = False
        try:
            self.onboard.mode = self.graph.posture(self.plant.posture).mode
        except Exception:  # noqa: BLE001 - an unknown posture has no mode
            self.onboard.mode = None
        self.emit(
            Event.SAFE_STOP,
            posture=str(self.plant.posture),
            reason=fault.message,
            fault=fault.kind,
            reached_safe_posture=reached,
            safe_posture=target,
            problem=problem,
            brakes_on=problem.startswith("brakes-on"),
        )

    def _to_safe_posture(self, target: str, fault: Fault) -> tuple[bool, str]:
        if self.plant.posture == target:
            return True, ""
        if fault.kind == "implausible-motion" or fault.kind in GUARD_KINDS:
            # The ground does not hold the robot (or the map ends): articulating would throw
            # it further. The stop ends at once, the robot held where it is (the plant's
            # guard already stopped it, brakes on; no further command is sent).
            return False, (
                f"the ground does not hold the robot: no posture change tried, "
                f"held in {self.plant.posture}"
            )
        try:
            path = self.graph.shortest_path(self.plant.posture, target)
        except Exception as exc:  # noqa: BLE001 - record, never raise, in a safe stop
            return False, f"brakes-on stop in place: no path to {target}: {exc}"
        problem = ""
        for prim in path.primitives:
            outcome, second = self.run_primitive(prim)
            if outcome is not None:
                try:
                    self.record(prim, outcome)
                except OutputError:
                    pass  # telemetry is lost; the stop goes on
            if second is not None and second.kind not in ("energy-budget", "time-budget"):
                # Budgets do not stop a safe stop; a broken primitive does.
                problem = second.message
                if second.kind == "implausible-motion":
                    problem += f"; stopped there, held in {self.plant.posture}"
                break
        return self.plant.posture == target, problem

    def respond(
        self, index: int, name: str, fault: Fault, *, command_failed: bool = True
    ) -> SolResult:
        """The one answer to any fault: FAULT (and CMD_FAILED) events, then a safe stop.

        Args:
            index: the command that failed, or (``command_failed=False``) the next one,
                when the failure came after a completed command (its record or
                checkpoint could not be written).
            name: the command's mnemonic.
            fault: what happened.
            command_failed: count a failed command (False: none was in progress).
        """
        records = (
            (
                Event.FAULT,
                {
                    "code": fault.kind,
                    "detail": fault.message,
                    "kind": fault.kind,
                    "details": fault.details,
                    "posture": str(self.plant.posture),
                },
            ),
            (
                Event.CMD_FAILED,
                {
                    "command": index + 1,
                    "cmd": name,
                    "reason": fault.message,
                    "fault": fault.kind,
                    "response": "EXECUTION_ERROR",
                },
            ),
        )
        for event, args in records if command_failed else records[:1]:
            try:
                self.emit(event, **args)
            except OutputError:
                pass  # the log failed now: this record and the rest went to stderr
        if command_failed:
            self.onboard.failed += 1
        try:
            self.safe_stop(fault)
        except OutputError:
            pass  # the SAFE_STOP record went to stderr
        self.cmd_index = None
        return SolResult("faulted", index, fault)

    # -- the sol -------------------------------------------------------------------------
    def run(self, start_index: int = 0) -> SolResult:
        """Run the plan from ``start_index`` to its end, a STOP, or a fault.

        Nothing a command, a writer or a checkpoint does raises out of here (only a
        ``BaseException`` such as a simulated power loss): every failure is a fault
        answered by :meth:`respond`.
        """
        from rstar_exec.executive.handlers import dispatch

        for step in self.steps[start_index:]:
            self.cmd_index, self.cmd_name = step.index, step.name
            try:
                if self._before is not None:
                    self._before(step.index)
                self.show_progress()
                self.emit(
                    Event.CMD_DISPATCHED,
                    command=step.index + 1,
                    cmd=step.name,
                    line=step.line,
                    args=dict(step.args),
                )
                fault = self._preconditions(step)
                if fault is None:
                    fault = dispatch(self, step)
            except Exception as exc:  # noqa: BLE001 - a bug must still leave the robot safe
                fault = fault_from_exception(exc, step.name)
            if fault is not None and fault.kind == "operator-call":
                from rstar_exec.executive.operator_call import halt

                return halt(self, step.index, step.name, fault)
            if fault is not None:
                return self.respond(step.index, step.name, fault)
            self.onboard.executed += 1
            try:
                self.emit(
                    Event.CMD_COMPLETED,
                    command=step.index + 1,
                    cmd=step.name,
                    response="OK",
                    odometer_m=self.onboard.distance_m,
                    energy_j=self.onboard.energy_j,
                )
                if self._after is not None:
                    self._after(step.index + 1, "running")
            except Exception as exc:  # noqa: BLE001 - the command is done; its record is not
                fault = fault_from_exception(exc, step.name)
                return self.respond(step.index + 1, step.name, fault, command_failed=False)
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
