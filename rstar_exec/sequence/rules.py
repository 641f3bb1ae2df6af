"""Static rules that need only the sequence and its dictionary: pin and hazards."""

from __future__ import annotations

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.sequence.commands import ACK_FIELD
from rstar_exec.sequence.model import Sequence


def check_pin(sequence: Sequence, dictionary: Dictionary) -> list[Diagnostic]:
    """Report each part of the dictionary pin (name, version, sha256) that does not match."""
    doc, pin = sequence.document, sequence.pin
    out: list[Diagnostic] = []
    if pin.name != dictionary.name:
        out.append(doc.diagnostic(("dictionary", "name"), "dictionary-pin",
                                  f"written for dictionary '{pin.name}', checked against "
                                  f"'{dictionary.name}'"))
    if pin.version != dictionary.version:
        out.append(doc.diagnostic(("dictionary", "version"), "dictionary-pin",
                                  f"written for {pin.name} version {pin.version}, the "
                                  f"dictionary is version {dictionary.version}"))
    if pin.sha256 is not None and pin.sha256 != dictionary.sha256:
        out.append(doc.diagnostic(("dictionary", "sha256"), "dictionary-pin",
                                  f"pinned hash {pin.sha256[:12]}... differs from the "
                                  f"dictionary's {dictionary.sha256[:12]}... (its content "
                                  f"changed since the sequence was written)"))
    return out


def check_hazards(sequence: Sequence, dictionary: Dictionary) -> list[Diagnostic]:
    """Report every hazardous command that carries no ``ack_hazard`` reason."""
    doc = sequence.document
    out: list[Diagnostic] = []
    for cmd in sequence.commands:
        definition = dictionary.commands[cmd.name]
        if definition.hazardous and cmd.ack_hazard is None:
            out.append(doc.diagnostic(
                ("commands", cmd.index, "cmd"), "hazard-unacknowledged",
                f"{cmd.name} is hazardous ({definition.hazard_reason}); add "
                f"'{ACK_FIELD}: \"<why it is safe on this sol>\"' to the command"))
    return out


def check_after_stop(sequence: Sequence) -> list[Diagnostic]:
    """Report commands placed after a STOP: they would never run."""
    for cmd in sequence.commands:
        if cmd.name == "STOP" and cmd.index + 1 < len(sequence.document.data["commands"]):
            nxt = cmd.index + 1
            return [sequence.document.diagnostic(
                ("commands", nxt, "cmd"), "command-after-stop",
                f"command {nxt + 1} comes after the STOP at line {cmd.line} and would "
                f"never run")]
    return []
