"""A readable text listing of a dictionary (``rstar dictionary show``)."""

from __future__ import annotations

from rstar_exec.dictionary.model import Dictionary


def render_text(dictionary: Dictionary) -> str:
    """Return the dictionary as aligned text: id, commands with arguments, events, channels."""
    lines = [
        f"dictionary {dictionary.name} version {dictionary.version}",
        f"sha256 {dictionary.sha256}",
        "",
    ]
    lines.append(f"commands ({len(dictionary.commands)}):")
    for cmd in dictionary.commands.values():
        flags = " HAZARDOUS: " + cmd.hazard_reason if cmd.hazardous else ""
        lines.append(f"  {cmd.opcode:#06x} {cmd.name:<22} [{cmd.category}]{flags}")
        for arg in cmd.args.values():
            opt = (
                ""
                if arg.required
                else " (optional)"
                if arg.default is None
                else f" (optional, default {arg.default!r})"
            )
            lines.append(f"      {arg.name:<16} {arg.describe()}{opt}")
        for pre in cmd.preconditions:
            lines.append(f"      needs posture {pre.posture}")
    lines.append("")
    lines.append(f"events ({len(dictionary.events)}):")
    for ev in sorted(dictionary.events.values(), key=lambda e: e.id):
        lines.append(f"  {ev.id:#06x} {ev.name:<20} {ev.severity:<12} {ev.format}")
    lines.append("")
    lines.append(f"telemetry ({len(dictionary.telemetry)}):")
    for ch in dictionary.telemetry.values():
        units = f" [{ch.units}]" if ch.units else ""
        lines.append(f"  {ch.name:<16} {ch.type}{units}")
    lines.append("")
    lines.append("constants:")
    for key, value in dictionary.constants.model_dump().items():
        lines.append(f"  {key:<24} {value}")
    return "\n".join(lines)
