"""Read a sequence document against a dictionary's types, reporting every problem.

The header goes through :class:`SequenceHeader`; each command entry goes through the
dictionary's discriminated union (one generated model per mnemonic). Every pydantic
error becomes a diagnostic with a rule id and the line of the value it is about.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from pydantic import ValidationError

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.schema_errors import ErrorDict, Hints, did_you_mean, plain_message
from rstar_exec.sequence.commands import ACK_FIELD, ACK_MIN_CHARS, models_for
from rstar_exec.sequence.model import Sequence, SequenceCommand, SequenceHeader
from rstar_exec.yamlio import Document

_RANGE = {"greater_than_equal", "less_than_equal", "greater_than", "less_than"}
_SHAPE = {"model_type", "model_attributes_type", "dict_type", "union_tag_invalid_type"}


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _header_diagnostics(doc: Document, exc: ValidationError, hints: Hints) -> list[Diagnostic]:
    out: list[Diagnostic] = []
    for err in exc.errors(include_url=False):
        loc = tuple(err["loc"])
        dotted = ".".join(str(p) for p in loc)
        if err["type"] == "missing":
            out.append(
                doc.diagnostic(loc[:-1], "missing-field", f"required field '{dotted}' is missing")
            )
        elif err["type"] == "extra_forbidden":
            allowed = SequenceHeader.model_fields if len(loc) == 1 else ()
            out.append(
                doc.diagnostic(
                    loc,
                    "unknown-field",
                    f"unknown field '{dotted}'" + hints(str(loc[-1]), allowed),
                    key=True,
                )
            )
        else:
            out.append(doc.diagnostic(loc, "field-invalid", plain_message(err, doc.data)))
    return out


def _command_diagnostic(
    doc: Document,
    dictionary: Dictionary,
    index: int,
    entry: Any,
    err: ErrorDict,
    hints: Hints,
) -> Diagnostic:
    base = ("commands", index)
    loc = tuple(err["loc"])
    kind = err["type"]
    name = entry.get("cmd") if isinstance(entry, dict) else None
    if kind == "union_tag_invalid":
        hint = hints(str(name), dictionary.commands)
        return doc.diagnostic(
            (*base, "cmd"), "unknown-command", f"unknown command {_show(name)}{hint}"
        )
    if kind == "union_tag_not_found":
        return doc.diagnostic(base, "missing-field", "command entry has no 'cmd' field")
    if kind in _SHAPE and len(loc) <= 1:
        return doc.diagnostic(
            base, "command-shape", "a command entry must be a mapping with 'cmd' and 'args'"
        )
    # The tag is a known command name here: a missing or unknown one returned above.
    assert isinstance(name, str)
    command = dictionary.commands[name]
    rest = loc[1:]  # drop the union tag
    if not rest:  # pragma: no cover - pydantic always names a field below the tag
        return doc.diagnostic(base, "command-shape", f"{name}: {err['msg']}")
    if rest[0] != "args":
        field = str(rest[0])
        if field == ACK_FIELD and kind == "extra_forbidden":
            return doc.diagnostic(
                (*base, field),
                "unknown-field",
                f"{name} is not hazardous: remove '{ACK_FIELD}'",
                key=True,
            )
        if field == ACK_FIELD:
            return doc.diagnostic(
                (*base, field),
                "hazard-unacknowledged",
                f"{name}: '{ACK_FIELD}' must say why it is safe "
                f"(a string of at least {ACK_MIN_CHARS} characters)",
            )
        return doc.diagnostic(
            (*base, field),
            "unknown-field",
            f"unknown field '{field}' in a {name} entry" + hints(field, ("cmd", "args", ACK_FIELD)),
            key=True,
        )
    if len(rest) == 1:
        if kind == "missing":
            needed = ", ".join(a.name for a in command.args.values() if a.required)
            return doc.diagnostic(base, "missing-argument", f"{name} needs args: {needed}")
        return doc.diagnostic(
            (*base, "args"),
            "command-shape",
            f"{name}: 'args' must be a mapping of argument names to values",
        )
    arg_name = str(rest[1])
    where = (*base, "args", arg_name)
    arg = command.args.get(arg_name)
    value = err.get("input")
    if kind == "extra_forbidden" or arg is None:
        hint = hints(arg_name, command.args)
        known = ", ".join(command.args) or "none"
        return doc.diagnostic(
            where,
            "unknown-argument",
            f"{name} has no argument '{arg_name}'{hint} (arguments: {known})",
            key=True,
        )
    if kind == "missing":
        return doc.diagnostic(
            (*base, "args"),
            "missing-argument",
            f"{name} needs argument '{arg_name}' ({arg.describe()})",
        )
    if kind in _RANGE or kind == "string_too_long":
        return doc.diagnostic(
            where,
            "out-of-range",
            f"{name}.{arg_name} = {_show(value)} is out of range: {arg.describe()}",
        )
    if kind == "literal_error" and isinstance(value, str):
        hint = hints(str(value), arg.values)
        return doc.diagnostic(
            where,
            "not-in-enum",
            f"{name}.{arg_name} = {_show(value)} is not one of {', '.join(arg.values)}{hint}",
        )
    return doc.diagnostic(
        where,
        "argument-type",
        f"{name}.{arg_name} = {_show(value)} ({type(value).__name__}) is not "
        f"a valid {arg.describe()}",
    )


def parse_sequence(
    doc: Document, dictionary: Dictionary
) -> tuple[Sequence | None, list[Diagnostic]]:
    """Check a sequence document's header and every command against the dictionary.

    Returns:
        The sequence (``complete`` False when some entries failed; None when the header
        itself is unusable) and every diagnostic found.
    """
    diags: list[Diagnostic] = []
    data = doc.data
    header: SequenceHeader | None = None
    hints = Hints()
    try:
        header = SequenceHeader.model_validate(data)
    except ValidationError as exc:
        diags.extend(_header_diagnostics(doc, exc, hints))
    raw_commands = data.get("commands") if isinstance(data, dict) else None
    if not isinstance(raw_commands, list):
        return None, diags
    cap = dictionary.constants.max_sequence_commands
    if len(raw_commands) > cap:
        diags.append(
            doc.diagnostic(
                ("commands",),
                "too-many-commands",
                f"{len(raw_commands):,} commands exceed the dictionary's cap of {cap:,}",
            )
        )
        return None, diags
    commands, ok = _parse_commands(doc, dictionary, raw_commands, diags, hints)
    if header is None:
        return None, diags
    sequence = Sequence(
        path=doc.path,
        name=header.sequence,
        sol=header.sol,
        pin=header.dictionary,
        description=header.description,
        start_posture=header.start_posture,
        budgets=header.budgets,
        commands=tuple(commands),
        complete=ok,
        document=doc,
    )
    return sequence, diags


def _parse_commands(
    doc: Document, dictionary: Dictionary, raw: list[Any], diags: list[Diagnostic], hints: Hints
) -> tuple[list[SequenceCommand], bool]:
    models = models_for(dictionary)
    try:  # fast path: the whole list in one pydantic call
        instances = models.list_adapter.validate_python(raw)
    except ValidationError:
        instances = None
    commands: list[SequenceCommand] = []
    ok = True
    for index, entry in enumerate(raw):
        if instances is not None:
            instance = instances[index]
        else:
            try:
                instance = models.item_adapter.validate_python(entry)
            except ValidationError as exc:
                ok = False
                diags.extend(
                    _command_diagnostic(doc, dictionary, index, entry, err, hints)
                    for err in exc.errors(include_url=False)
                )
                continue
        # one serializer call: cmd, args by dictionary name with defaults, ack_hazard
        fields = instance.model_dump(by_alias=True)
        line, column = doc.locate(("commands", index))
        commands.append(
            SequenceCommand(
                index=index,
                line=line,
                column=column,
                name=fields["cmd"],
                args=MappingProxyType(fields["args"]),
                ack_hazard=fields.get(ACK_FIELD),
            )
        )
    return commands, ok


__all__ = ["did_you_mean", "parse_sequence"]
