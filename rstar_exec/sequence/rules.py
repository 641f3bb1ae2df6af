"""Static rules that need only the sequence and its dictionary: pin and hazards.

:data:`RULES` lists every rule id the sequence checker reports (besides the YAML door's
``yaml-*`` and ``file-unreadable``), with what it means.
"""

from __future__ import annotations

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.sequence.commands import ACK_FIELD
from rstar_exec.sequence.model import Sequence

RULES: dict[str, str] = {
    "missing-field": "a required top-level or command field is absent (sol, cmd, ...)",
    "unknown-field": "a field the sequence format does not have (did-you-mean given)",
    "field-invalid": "a top-level field of the wrong type or out of its range",
    "too-many-commands": "more commands than the dictionary's max_sequence_commands",
    "command-shape": "a command entry (or its args) is not a mapping",
    "unknown-command": "a mnemonic the dictionary does not define (did-you-mean given)",
    "unknown-argument": "an argument the command does not take",
    "missing-argument": "a required argument is absent",
    "argument-type": "a value of the wrong type (a bool where a number belongs, ...)",
    "out-of-range": "a number outside the argument's [min, max], a string too long",
    "not-in-enum": "a name that is not one of the argument's values",
    "dictionary-pin": "the sequence's dictionary name, version or sha256 does not match",
    "hazard-unacknowledged": "a hazardous command without an ack_hazard reason",
    "command-after-stop": "a command after STOP, which would never run",
    "start-posture-unknown": "start_posture is not a posture of the graph",
    "posture-unreachable": "GOTO_POSTURE to a posture the graph cannot reach from here",
    "mode-unreachable": "a TRAVERSE whose mode's posture (or primitive) is out of reach",
    "precondition-unreachable": "a command whose precondition posture is out of reach",
    "unsafe-end": "the sequence ends where the safe posture cannot be reached",
    "energy-budget": "estimated energy exceeds the sol's energy budget",
    "duration-budget": "estimated duration exceeds the sol's duration budget",
    "unit-steps-budget": "nominal unit steps exceed the dictionary's max_sol_unit_steps",
    "output-budget": "worst-case telemetry and events exceed max_sol_output_bytes",
    "sequence-incomplete": "make_plan() on a sequence whose commands did not all type-check",
}


def check_pin(sequence: Sequence, dictionary: Dictionary) -> list[Diagnostic]:
    """Report each part of the dictionary pin (name, version, sha256) that does not match."""
    doc, pin = sequence.document, sequence.pin
    out: list[Diagnostic] = []
    if pin.name != dictionary.name:
        out.append(
            doc.diagnostic(
                ("dictionary", "name"),
                "dictionary-pin",
                f"written for dictionary '{pin.name}', checked against '{dictionary.name}'",
            )
        )
    if pin.version != dictionary.version:
        out.append(
            doc.diagnostic(
                ("dictionary", "version"),
                "dictionary-pin",
                f"written for {pin.name} version {pin.version}, the "
                f"dictionary is version {dictionary.version}",
            )
        )
    if pin.sha256 is not None and pin.sha256 != dictionary.sha256:
        out.append(
            doc.diagnostic(
                ("dictionary", "sha256"),
                "dictionary-pin",
                f"pinned hash {pin.sha256[:12]}... differs from the "
                f"dictionary's {dictionary.sha256[:12]}... (its content "
                f"changed since the sequence was written)",
            )
        )
    return out


def check_hazards(sequence: Sequence, dictionary: Dictionary) -> list[Diagnostic]:
    """Report every hazardous command that carries no ``ack_hazard`` reason."""
    doc = sequence.document
    out: list[Diagnostic] = []
    for cmd in sequence.commands:
        definition = dictionary.commands[cmd.name]
        if definition.hazardous and cmd.ack_hazard is None:
            out.append(
                doc.diagnostic(
                    ("commands", cmd.index, "cmd"),
                    "hazard-unacknowledged",
                    f"{cmd.name} is hazardous ({definition.hazard_reason}); add "
                    f"'{ACK_FIELD}: \"<why it is safe on this sol>\"' to the command",
                )
            )
    return out


def check_after_stop(sequence: Sequence) -> list[Diagnostic]:
    """Report commands placed after a STOP: they would never run."""
    for cmd in sequence.commands:
        if cmd.name == "STOP" and cmd.index + 1 < len(sequence.document.data["commands"]):
            nxt = cmd.index + 1
            return [
                sequence.document.diagnostic(
                    ("commands", nxt, "cmd"),
                    "command-after-stop",
                    f"command {nxt + 1} comes after the STOP at line {cmd.line} and would "
                    f"never run",
                )
            ]
    return []
