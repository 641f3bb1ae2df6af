"""The graph checked against a command dictionary (issue 3: the two must agree).

Rules (located in the graph's source file):

- ``graph-dict-no-mobility`` (error): a mode a command accepts (TRAVERSE's ``mode`` and
  every other enum argument called ``mode``) has no mobility primitive in the graph.
- ``graph-dict-unknown-posture`` (error): a posture a command names (an enum argument
  called ``posture``, e.g. GOTO_POSTURE's, or a precondition) is not in the graph.
- ``graph-dict-mode-order`` (warning): the graph lists TRAVERSE's modes in another
  order; the dictionary's order is R*'s action order.
- ``graph-dict-extra-mode`` / ``graph-dict-unnamed-posture`` (warnings): a graph mode no
  command can ask for, a graph posture GOTO_POSTURE cannot name.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rstar_exec.diagnostics import Diagnostic, Severity
from rstar_exec.feasibility_graph.graph import FeasibilityGraph

if TYPE_CHECKING:
    from rstar_exec.dictionary import Dictionary


def _named(dictionary: Dictionary, arg_name: str) -> dict[str, list[str]]:
    """Return value -> the commands whose enum argument ``arg_name`` accepts it."""
    out: dict[str, list[str]] = {}
    for cmd in dictionary.commands.values():
        arg = cmd.args.get(arg_name)
        if arg is not None and arg.type == "enum":
            for value in arg.values:
                out.setdefault(value, []).append(cmd.name)
    return out


def check_against_dictionary(graph: FeasibilityGraph, dictionary: Dictionary) -> list[Diagnostic]:
    """Return every disagreement between ``graph`` and ``dictionary`` (empty if none)."""
    out: list[Diagnostic] = []

    def report(key: tuple[str, ...], rule: str, message: str, severity: Severity = "error") -> None:
        line, col = graph.locate(*key)
        out.append(
            Diagnostic(
                graph.source,
                line,
                col,
                rule,
                f"{message} (dictionary {dictionary.name} v{dictionary.version})",
                severity,
            )
        )

    mobility_modes = {p.mode for p in graph.primitives.values() if p.kind == "mobility"}
    modes = _named(dictionary, "mode")
    for mode, commands in modes.items():
        if mode not in mobility_modes:
            report(
                ("modes",),
                "graph-dict-no-mobility",
                f"mode {mode} (accepted by {', '.join(commands)}) has no mobility "
                f"primitive in graph {graph.name}",
            )
    traverse = tuple(dictionary.modes)
    common = [m for m in graph.modes if m in traverse]
    if common != [m for m in traverse if m in graph.modes]:
        report(
            ("modes",),
            "graph-dict-mode-order",
            f"graph modes {', '.join(graph.modes)} are not in TRAVERSE's order "
            f"{', '.join(traverse)} (R*'s action order)",
            "warning",
        )
    for mode in graph.modes:
        if mode not in modes:
            report(
                ("modes",),
                "graph-dict-extra-mode",
                f"graph mode {mode} is accepted by no command",
                "warning",
            )

    postures = _named(dictionary, "posture")
    for cmd in dictionary.commands.values():
        for pre in cmd.preconditions:
            postures.setdefault(pre.posture, []).append(f"{cmd.name} (precondition)")
    for posture, commands in postures.items():
        if posture not in graph.postures:
            report(
                ("modes",),
                "graph-dict-unknown-posture",
                f"posture {posture} (named by {', '.join(commands)}) is not in graph {graph.name}",
            )
    goto = set(dictionary.postures)
    if goto:
        for name in graph.postures:
            if name not in goto:
                report(
                    ("postures", name),
                    "graph-dict-unnamed-posture",
                    f"posture {name} cannot be named by GOTO_POSTURE",
                    "warning",
                )
    return out
