"""Feasibility and resource flight rules: track the posture, add up energy and time.

The checker walks the sequence the way the executive will run it nominally: it starts
in ``start_posture`` (default: the graph's safe posture); GOTO_POSTURE moves along the
graph's cheapest transitions; a command with a precondition posture first moves there;
a TRAVERSE (or manual SET_DISTANCE_GOAL) first moves to its mode's posture, then takes
``ceil(distance / unit)`` unit primitives of that mode. Every figure comes from the
graph's primitives (their one home): mobility energy and duration per unit step, and
the energy and duration of each transition path. WAIT and IMU_CALIBRATE add their
``duration_s``. R*'s deviations are not predicted: the estimate is nominal.

The output a sol writes is bounded the same way: one telemetry row per primitive, so
the nominal unit steps and transitions give the rows and bytes; and each TRAVERSE can
take at most the executive's backstop cap of unit steps (``max_unit_steps``: 20 x
nominal + 20 x the no-progress window in steps + 100), which bounds the worst case
whatever the plant reports, even with the no-progress rule switched off. Two rules
hold them under the dictionary's constants: ``unit-steps-budget`` (nominal unit steps,
``max_sol_unit_steps``) and ``output-budget`` (worst-case telemetry and events,
``max_sol_output_bytes``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.errors import GraphError
from rstar_exec.executive.decisions import max_unit_steps
from rstar_exec.feasibility_graph import FeasibilityGraph, GraphPath
from rstar_exec.sequence.model import Sequence, SequenceCommand


@dataclass(frozen=True, slots=True)
class Estimate:
    """Nominal resources of a sequence, and where the robot is assumed to start."""

    start_posture: str
    energy_j: float
    duration_s: float
    end_posture: str
    unit_steps: int = 0  # nominal
    telemetry_rows: int = 0  # nominal: unit steps and transitions
    output_bytes: int = 0  # nominal telemetry.csv and events.jsonl
    worst_output_bytes: int = 0  # every TRAVERSE at its backstop cap


# Measured on surrogate sols (sequences/, telemetry.csv 115 B a row with small figures):
# rows of a long sol carry longer numbers; events.jsonl is ~280 B a line, a few a command.
TELEMETRY_ROW_BYTES = 160
EVENT_BYTES_PER_COMMAND = 1_000


def output_bytes(rows: int, commands: int) -> int:
    """Return the projected bytes of telemetry.csv and events.jsonl."""
    return rows * TELEMETRY_ROW_BYTES + commands * EVENT_BYTES_PER_COMMAND


@dataclass(slots=True)
class _Walk:
    """Mutable state of one walk through the sequence (local to :func:`track`)."""

    sequence: Sequence
    graph: FeasibilityGraph
    posture: str
    energy_j: float = 0.0
    duration_s: float = 0.0
    energy_over_at: SequenceCommand | None = None
    duration_over_at: SequenceCommand | None = None
    unit_steps: int = 0
    worst_unit_steps: int = 0
    transitions: int = 0
    commands: int = 0
    steps_over_at: SequenceCommand | None = None
    output_over_at: SequenceCommand | None = None
    no_progress_time_s: float = 0.0
    paths: dict[tuple[str, str], GraphPath | None] = field(default_factory=dict)

    def move(self, target: str) -> bool:
        """Follow the cheapest transitions to ``target``; False if it cannot be reached."""
        if target not in self.graph.postures:
            return False
        key = (self.posture, target)
        if key not in self.paths:  # a 10,000-command sequence asks the same few pairs
            try:
                self.paths[key] = self.graph.shortest_path(*key, weight="energy")
            except GraphError:
                self.paths[key] = None
        path = self.paths[key]
        if path is None:
            return False
        self.energy_j += path.energy_j
        self.duration_s += path.duration_s
        self.transitions += len(path.primitives)
        self.posture = target
        return True


def _at(walk: _Walk, cmd: SequenceCommand, rule: str, message: str) -> Diagnostic:
    return walk.sequence.document.diagnostic(("commands", cmd.index, "cmd"), rule, message)


def _goto(walk: _Walk, cmd: SequenceCommand) -> Diagnostic | None:
    target = cmd.args.get("posture")
    if not isinstance(target, str):  # a dictionary whose GOTO_POSTURE takes other args
        return None
    before = walk.posture
    if walk.move(target):
        return None
    why = (
        "is not a posture of the graph"
        if target not in walk.graph.postures
        else f"cannot be reached from {before}"
    )
    return _at(walk, cmd, "posture-unreachable", f"GOTO_POSTURE {target}: {target} {why}")


def _mobility(walk: _Walk, cmd: SequenceCommand) -> Diagnostic | None:
    mode, distance = cmd.args.get("mode"), cmd.args.get("distance_m")
    if not isinstance(mode, str) or not isinstance(distance, int | float):
        return None  # a dictionary whose mnemonic takes other args: nothing to walk
    try:
        primitive = walk.graph.mobility_primitive(mode)
        stance = walk.graph.mode_posture(mode)
    except GraphError:
        return _at(
            walk,
            cmd,
            "mode-unreachable",
            f"{cmd.name} in {mode}: the graph has no mobility primitive for {mode}",
        )
    before = walk.posture
    if not walk.move(stance):
        return _at(
            walk,
            cmd,
            "mode-unreachable",
            f"{cmd.name} in {mode}: its posture {stance} cannot be reached from {before}",
        )
    # The executive takes whole unit steps until the goal is met (docs/algorithms.md, Algorithm 1).
    steps = math.ceil(distance / primitive.distance_m - 1e-9)
    walk.energy_j += steps * primitive.energy_j
    walk.duration_s += steps * primitive.duration_s
    walk.unit_steps += steps
    walk.worst_unit_steps += max_unit_steps(
        distance, primitive.distance_m, walk.no_progress_time_s, primitive.duration_s
    )
    return None


def _wait(walk: _Walk, cmd: SequenceCommand) -> Diagnostic | None:
    duration = cmd.args.get("duration_s")
    if isinstance(duration, int | float) and not isinstance(duration, bool):
        walk.duration_s += float(duration)
    return None


# Closed dispatch: the commands that move the robot or take time, by mnemonic. Each
# effect reads its arguments defensively: a custom dictionary may reuse a mnemonic.
EFFECTS: dict[str, Callable[[_Walk, SequenceCommand], Diagnostic | None]] = {
    "GOTO_POSTURE": _goto,
    "TRAVERSE": _mobility,
    "SET_DISTANCE_GOAL": _mobility,
    "WAIT": _wait,
    "IMU_CALIBRATE": _wait,
}


def _preconditions(walk: _Walk, cmd: SequenceCommand, dictionary: Dictionary) -> Diagnostic | None:
    # The dictionary allows one precondition posture; the executive goes there first.
    for pre in dictionary.commands[cmd.name].preconditions:
        before = walk.posture
        if not walk.move(pre.posture):
            why = (
                "which is not in the graph"
                if pre.posture not in walk.graph.postures
                else f"which cannot be reached from {before}"
            )
            return _at(
                walk,
                cmd,
                "precondition-unreachable",
                f"{cmd.name} needs posture {pre.posture}, {why}",
            )
    return None


def track(
    sequence: Sequence,
    dictionary: Dictionary,
    graph: FeasibilityGraph,
    energy_budget_j: float,
    duration_budget_s: float,
) -> tuple[list[Diagnostic], Estimate]:
    """Walk the sequence through the graph, reporting feasibility and budget rules.

    Args:
        sequence: a sequence whose commands all passed the type checks.
        dictionary: its dictionary (for preconditions).
        graph: the feasibility graph.
        energy_budget_j: the sol's energy budget.
        duration_budget_s: the sol's duration budget.

    Returns:
        The diagnostics and the nominal estimate.
    """
    doc = sequence.document
    start = sequence.start_posture or graph.safe_posture
    if start not in graph.postures:
        diag = doc.diagnostic(
            ("start_posture",),
            "start-posture-unknown",
            f"start posture {start} is not a posture of the graph; "
            f"known: {', '.join(graph.postures)}",
        )
        return [diag], Estimate(start, 0.0, 0.0, start)
    walk = _Walk(sequence, graph, start, no_progress_time_s=dictionary.constants.no_progress_time_s)
    limits = dictionary.constants
    out: list[Diagnostic] = []
    for cmd in sequence.commands:
        walk.commands += 1
        problem = _preconditions(walk, cmd, dictionary)
        effect = EFFECTS.get(cmd.name)
        if problem is None and effect is not None:
            problem = effect(walk, cmd)
        if problem is not None:
            out.append(problem)
        if walk.energy_over_at is None and walk.energy_j > energy_budget_j:
            walk.energy_over_at = cmd
        if walk.duration_over_at is None and walk.duration_s > duration_budget_s:
            walk.duration_over_at = cmd
        if walk.steps_over_at is None and walk.unit_steps > limits.max_sol_unit_steps:
            walk.steps_over_at = cmd
        if walk.output_over_at is None and _worst_bytes(walk) > limits.max_sol_output_bytes:
            walk.output_over_at = cmd
        if cmd.name == "STOP":
            break
    if sequence.commands and not graph.reachable(walk.posture, graph.safe_posture):
        last = sequence.commands[-1]
        out.append(
            _at(
                walk,
                last,
                "unsafe-end",
                f"the sequence ends in {walk.posture}, from which the safe posture "
                f"{graph.safe_posture} cannot be reached",
            )
        )
    out.extend(_budget_diagnostics(walk, energy_budget_j, duration_budget_s))
    out.extend(_output_diagnostics(walk, dictionary))
    rows = walk.unit_steps + walk.transitions
    return out, Estimate(
        start,
        walk.energy_j,
        walk.duration_s,
        walk.posture,
        walk.unit_steps,
        rows,
        output_bytes(rows, walk.commands),
        _worst_bytes(walk),
    )


def _worst_bytes(walk: _Walk) -> int:
    return output_bytes(walk.worst_unit_steps + walk.transitions, walk.commands)


def _output_diagnostics(walk: _Walk, dictionary: Dictionary) -> list[Diagnostic]:
    c = dictionary.constants
    out: list[Diagnostic] = []
    if walk.steps_over_at is not None:
        out.append(
            _at(
                walk,
                walk.steps_over_at,
                "unit-steps-budget",
                f"the sol takes {walk.unit_steps:,} unit steps nominally, over the "
                f"dictionary's max_sol_unit_steps of {c.max_sol_unit_steps:,} (first "
                f"exceeded at this command); split it over several sols",
            )
        )
    if walk.output_over_at is not None:
        out.append(
            _at(
                walk,
                walk.output_over_at,
                "output-budget",
                f"the sol could write {_mb(_worst_bytes(walk))} of telemetry and events "
                f"({walk.worst_unit_steps:,} unit steps if every TRAVERSE ran to the "
                f"executive's step cap), over the dictionary's max_sol_output_bytes of "
                f"{_mb(c.max_sol_output_bytes)} (first exceeded at this command); split "
                f"it over several sols",
            )
        )
    return out


def _mb(n: int) -> str:
    return f"{n / 1e6:,.1f} MB"


def _budget_diagnostics(
    walk: _Walk, energy_budget_j: float, duration_budget_s: float
) -> list[Diagnostic]:
    out: list[Diagnostic] = []
    stated = walk.sequence.budgets
    if walk.energy_over_at is not None:
        source = "the sequence's" if stated.energy_j is not None else "the dictionary's default"
        out.append(
            _at(
                walk,
                walk.energy_over_at,
                "energy-budget",
                f"estimated energy {walk.energy_j:,.0f} J exceeds {source} sol budget "
                f"of {energy_budget_j:,.0f} J (first exceeded at this command)",
            )
        )
    if walk.duration_over_at is not None:
        source = "the sequence's" if stated.duration_s is not None else "the dictionary's default"
        out.append(
            _at(
                walk,
                walk.duration_over_at,
                "duration-budget",
                f"estimated duration {walk.duration_s:,.0f} s exceeds {source} sol "
                f"budget of {duration_budget_s:,.0f} s (first exceeded at this command)",
            )
        )
    return out
