"""The expert's plan as an uplinkable manual sequence (seed 000's manual control, flown).

Like the shipped ``sol-0004-multimode-manual``: per run of one mode a ``GOTO_POSTURE`` to
the mode's stance and articulation on, then one ``SET_DISTANCE_GOAL`` for the whole run
(nothing decided on board), articulation off at the run's end; ``STOWED`` and a
``DOWNLINK`` at the end. The operator does not command a robot into ground no mode can
cross: the sequence stops before the first impassable piece and says so in its header.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.learn.expert import ExpertPlan, Piece


def manual_sequence_text(
    plan: ExpertPlan,
    graph: FeasibilityGraph,
    *,
    sol: int,
    dictionary: tuple[str, int],
    name: str | None = None,
) -> str:
    """Return the YAML text of the plan's manual sequence (deterministic)."""
    name = name or f"manual-{plan.scenario}"
    stop = plan.impassable_from()
    pieces = [p for p in plan.pieces if stop is None or p.start_m < stop - 1e-9]
    header = [
        f"# Manual control of {plan.scenario}, written by `rstar learn manual-sequence` from",
        "# the expert's plan (rstar_exec/learn/expert.py, thresholds in",
        "# rstar_exec/learn/data/expert.yaml, capabilities from the measured table",
        "# rstar_exec/sim/data/capability.yaml): one SET_DISTANCE_GOAL per run of a mode.",
    ]
    if stop is not None:
        header.append(
            f"# No mode is permitted from {stop:.2f} m on (impassable): the sequence stops there."
        )
    lines = [
        *header,
        f"sequence: {name}",
        f"sol: {sol}",
        f"dictionary: {{name: {dictionary[0]}, version: {dictionary[1]}}}",
        f"description: Expert manual control of {plan.scenario} "
        f"({sum(p.end_m - p.start_m for p in pieces):.2f} m).",
        "commands:",
    ]
    for mode, length_m in _runs(pieces):
        lines += [
            "  - cmd: GOTO_POSTURE",
            f"    args: {{posture: {graph.mode_posture(mode)}}}",
            "  - cmd: SET_ARTICULATION",
            "    args: {enabled: true}",
            "  - cmd: SET_DISTANCE_GOAL",
            f"    args: {{mode: {mode}, distance_m: {round(length_m, 6)}}}",
            "  - cmd: SET_ARTICULATION",
            "    args: {enabled: false}",
        ]
    lines += [
        "  - cmd: GOTO_POSTURE",
        f"    args: {{posture: {graph.safe_posture}}}",
        "  - cmd: DOWNLINK",
    ]
    return "\n".join(lines) + "\n"


def _runs(pieces: list[Piece]) -> list[tuple[str, float]]:
    """Merge consecutive pieces of one mode: (mode, length) per run, in course order.

    One goal per run, not per piece: a goal ends at the first unit step at or past it, so a
    goal per 0.2 m piece overshoots each piece by up to a step (a 0.096 m DRIVE step makes
    0.29 m of a 0.2 m goal), and the sequence would end far past the plan's last piece.
    """
    runs: list[tuple[str, float]] = []
    for p in pieces:
        length = p.end_m - p.start_m
        if runs and runs[-1][0] == p.mode:
            runs[-1] = (p.mode, runs[-1][1] + length)
        else:
            runs.append((p.mode, length))
    return runs
