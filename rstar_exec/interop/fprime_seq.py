"""A validated sequence as F Prime's text ``.seq`` and the companion a ``.bin`` needs.

``fprime-seqgen --dictionary <our export> F.seq F.bin`` compiles the text. Each command
is one line ``R00:00:00 <deployment>.<component>.<MNEMONIC> arg, arg, ...``: a relative
time tag of zero (our executive runs commands back to back, WAIT is a command), the
arguments in dictionary order with every default written out. What F Prime's format has
no room for (sequence name, sol, budgets, start posture, hazard acknowledgements) goes
into ``;`` comments and into the companion ``F.bin.yaml`` that ``rstar uplink F.bin``
reads (:mod:`rstar_exec.interop.fprime_check`).
"""

from __future__ import annotations

from typing import Any

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.errors import InputError
from rstar_exec.interop.fprime_types import UNSET_F64, WireArg, wire_dictionary
from rstar_exec.sequence.model import Plan

COMPANION_VERSION = 1


def _literal(wire: WireArg, value: Any) -> str | None:
    """Return the .seq literal of one value, or None if F Prime's grammar cannot write it."""
    if value is None:
        return repr(UNSET_F64)
    if wire.fprime == "bool":
        return "true" if value else "false"
    if wire.enum is not None:
        # the grammar reads TRUE/FALSE (any case) as booleans, never as a member name
        return None if str(value).lower() in ("true", "false") else str(value)
    if wire.fprime == "string":
        text = str(value)
        # The grammar strips the quotes and unescapes nothing: a value holding both
        # quote kinds, a backslash, or a line break cannot be written as it is.
        if any(c in text for c in "\\\n\r") or not text.isprintable() and text:
            return None
        if len(text.encode("utf-8")) > (wire.arg.max_length or 0):
            return None
        if '"' not in text:
            return f'"{text}"'
        return f"'{text}'" if "'" not in text else None
    if wire.fprime == "F64":
        return repr(float(value))  # shortest text that parses back to the same double
    return str(int(value))


def _comment(text: str) -> str:
    return "; " + " ".join(text.split())


def to_seq(plan: Plan, dictionary: Dictionary) -> str:
    """Return ``plan`` as F Prime text sequence.

    Raises:
        InputError: a value the .seq grammar cannot carry, located at its YAML line.
    """
    wd = wire_dictionary(dictionary)
    lines = [
        _comment(f"{plan.sequence} (sol {plan.sol}) exported by rstar-exec from {plan.source}"),
        _comment(
            f"dictionary {plan.dictionary_name} v{plan.dictionary_version} "
            f"sha256 {plan.dictionary_sha256}"
        ),
        _comment(
            f"budgets {plan.energy_budget_j:g} J, {plan.duration_budget_s:g} s; start posture "
            f"{plan.start_posture}; these and any hazard acknowledgement live in the "
            f"companion <F>.bin.yaml"
        ),
    ]
    problems: list[Diagnostic] = []
    for cmd in plan.commands:
        values: list[str] = []
        for wire in wd.args[cmd.name]:
            text = _literal(wire, cmd.args.get(wire.name))
            if text is None:
                problems.append(
                    Diagnostic(
                        plan.source,
                        cmd.line,
                        1,
                        "fprime-unexpressible",
                        f"{cmd.name}.{wire.name} = {cmd.args.get(wire.name)!r} cannot be "
                        f"written in an F Prime .seq (a string with a backslash, a line "
                        f"break, both quote kinds, or more bytes than its size)",
                    )
                )
                text = "?"
            values.append(text)
        lines.append(_comment(f"record {cmd.index + 1}: YAML line {cmd.line}"))
        if cmd.ack_hazard is not None:
            lines.append(_comment(f"hazard acknowledged: {cmd.ack_hazard}"))
        tail = (" " + ", ".join(values)) if values else ""
        lines.append(f"R00:00:00 {wd.qualified(cmd.name)}{tail}")
    if problems:
        raise InputError(problems)
    return "\n".join(lines) + "\n"


def companion(plan: Plan, description: str = "") -> dict[str, Any]:
    """Return the companion document of ``plan``'s binary form (YAML-ready plain data)."""
    doc: dict[str, Any] = {
        "fprime_companion": COMPANION_VERSION,
        "sequence": plan.sequence,
        "sol": plan.sol,
        "dictionary": {
            "name": plan.dictionary_name,
            "version": plan.dictionary_version,
            "sha256": plan.dictionary_sha256,
        },
    }
    if description:
        doc["description"] = description
    doc["start_posture"] = plan.start_posture
    doc["budgets"] = {"energy_j": plan.energy_budget_j, "duration_s": plan.duration_budget_s}
    acks = [
        {"record": c.index + 1, "cmd": c.name, "reason": c.ack_hazard}
        for c in plan.commands
        if c.ack_hazard is not None
    ]
    if acks:
        doc["acks"] = acks
    return doc
