"""Check an F Prime binary sequence exactly as its YAML twin: same checker, same Plan.

A ``.bin`` carries commands only. What else a sequence states comes from its companion
``F.bin.yaml`` (read through the YAML door)::

    fprime_companion: 1
    sequence: sol-0002-drive-rstar-params
    sol: 2
    dictionary: {name: robosimian, version: 1, sha256: <64 hex>}   # sha256 optional
    start_posture: STOWED                                          # optional
    budgets: {energy_j: 30000.0, duration_s: 1800.0}               # optional
    acks:                                                          # hazardous records
      - {record: 1, cmd: RSTAR_RESET_BOUNDS, reason: "why it is safe on this sol"}

Without a companion the name is the file's stem, the sol the number after ``sol-`` in
it, the pin the dictionary's name and version, and a hazardous record is refused. The
decoded records and the header become the same plain data a YAML file gives, in a
:class:`~rstar_exec.yamlio.Document` whose positions are byte offsets (line 1, column =
byte + 1, the binary file seen as one line), and go through
:func:`rstar_exec.sequence.check_document`: the dictionary's types and ranges, the pin,
the feasibility walk and the flight rules are the YAML's.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from rstar_exec.diagnostics import Diagnostic, sort_key
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph import FeasibilityGraph
from rstar_exec.interop.fprime_bin import Record, decode, read_capped
from rstar_exec.interop.fprime_types import DESCRIPTOR_RELATIVE, Unexpressible, wire_dictionary
from rstar_exec.schema_errors import located
from rstar_exec.sequence import CheckResult, check_document, check_file
from rstar_exec.sequence.commands import ACK_MIN_CHARS
from rstar_exec.sequence.model import Budgets, DictionaryPin, PostureName, SequenceName
from rstar_exec.yamlio import Document, load_file

BINARY_SUFFIX = ".bin"
COMPANION_SUFFIX = ".yaml"  # F.bin -> F.bin.yaml
_SOL_IN_NAME = re.compile(r"^sol-(\d{1,6})(?:[-_.]|$)")
# Header fields of the synthetic document are placed on "line 0", one column each, so a
# diagnostic about one of them can be pointed back at the companion (or the file).
_HEADER_SLOTS: tuple[tuple[str, ...], ...] = (
    ("dictionary",),
    ("dictionary", "name"),
    ("dictionary", "version"),
    ("dictionary", "sha256"),
    ("start_posture",),
    ("budgets",),
    ("sequence",),
    ("sol",),
)


class Ack(BaseModel):
    """An operator's acknowledgement of one hazardous record."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    record: Annotated[int, Field(ge=1, le=1_000_000)]
    cmd: Annotated[str, Field(min_length=1, max_length=64)]
    reason: Annotated[str, Field(min_length=ACK_MIN_CHARS, max_length=500)]


class Companion(BaseModel):
    """What a binary sequence cannot carry: its header fields and hazard acknowledgements.

    The header fields repeat :class:`~rstar_exec.sequence.model.SequenceHeader`'s, type
    for type (a test holds them equal), so a companion accepts what a YAML header does.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    fprime_companion: Annotated[int, Field(ge=1, le=1)]
    sequence: SequenceName
    sol: Annotated[int, Field(ge=0, le=100_000)]
    dictionary: DictionaryPin
    description: Annotated[str, Field(max_length=2000)] = ""
    start_posture: PostureName | None = None
    budgets: Budgets = Field(default_factory=Budgets)
    acks: tuple[Ack, ...] = Field(default=(), strict=False, max_length=10_000)


def companion_path(path: str | Path) -> Path:
    """Return where the companion of a binary sequence is: ``F.bin`` -> ``F.bin.yaml``."""
    p = Path(path)
    return p.with_name(p.name + COMPANION_SUFFIX)


def is_binary(path: str | Path) -> bool:
    """Return whether ``path`` names an F Prime binary sequence (by its ``.bin`` suffix)."""
    return Path(path).suffix.lower() == BINARY_SUFFIX


def _read_companion(path: Path) -> tuple[Companion | None, Document | None, list[Diagnostic]]:
    if not path.exists():
        return None, None, []
    try:
        doc = load_file(path)
        return Companion.model_validate(doc.data), doc, []
    except InputError as exc:
        return None, None, list(exc.diagnostics)
    except ValidationError as exc:
        return None, None, located(doc, exc, "fprime-companion", model=Companion)


def _header_without_companion(path: Path, dictionary: Dictionary) -> dict[str, Any] | Diagnostic:
    stem = path.name[: -len(BINARY_SUFFIX)]
    match = _SOL_IN_NAME.match(stem)
    if match is None or not re.fullmatch(r"[a-z0-9][a-z0-9._-]{0,63}", stem):
        return Diagnostic(
            str(path),
            1,
            1,
            "fprime-companion",
            f"no companion {companion_path(path).name}, and the file's name does not say "
            f"the sequence and its sol (sol-<N>-<name>.bin): write the companion",
        )
    return {
        "sequence": stem,
        "sol": int(match.group(1)),
        "dictionary": {"name": dictionary.name, "version": dictionary.version},
    }


def _ack_diagnostics(
    comp: Companion, doc: Document, records: tuple[Record, ...], dictionary: Dictionary
) -> list[Diagnostic]:
    out: list[Diagnostic] = []
    seen: set[int] = set()
    for i, ack in enumerate(comp.acks):
        where = ("acks", i)
        if ack.record in seen:
            out.append(
                doc.diagnostic(where, "fprime-ack", f"record {ack.record} acknowledged twice")
            )
            continue
        seen.add(ack.record)
        if ack.record > len(records):
            out.append(
                doc.diagnostic(
                    where, "fprime-ack", f"record {ack.record}: the sequence has {len(records)}"
                )
            )
            continue
        rec = records[ack.record - 1]
        if rec.name != ack.cmd:
            out.append(
                doc.diagnostic(
                    (*where, "cmd"),
                    "fprime-ack",
                    f"record {ack.record} is {rec.name}, not {ack.cmd} (was the sequence edited?)",
                )
            )
        elif not dictionary.commands[rec.name].hazardous:
            out.append(
                doc.diagnostic(
                    where, "fprime-ack", f"record {ack.record} ({rec.name}) is not hazardous"
                )
            )
    return out


def _time_diagnostics(path: str, records: tuple[Record, ...]) -> list[Diagnostic]:
    out = []
    for rec in records:
        if rec.descriptor != DESCRIPTOR_RELATIVE or rec.seconds or rec.useconds:
            kind = "relative" if rec.descriptor == DESCRIPTOR_RELATIVE else "absolute"
            out.append(
                Diagnostic(
                    path,
                    1,
                    rec.offset + 1,
                    "fprime-time-tag",
                    f"record {rec.number} at byte {rec.offset}: {kind} time tag "
                    f"{rec.seconds}.{rec.useconds:06d} s; the executive runs commands back "
                    f"to back (R00:00:00): put a WAIT command before it instead",
                )
            )
    return out


def _document(
    path: str, header: dict[str, Any], records: tuple[Record, ...], acks: dict[int, str]
) -> Document:
    commands: list[dict[str, Any]] = []
    positions: dict[tuple[Any, ...], tuple[int, int]] = {(): (0, 0), ("commands",): (0, 0)}
    for col, slot in enumerate(_HEADER_SLOTS, start=1):
        positions[slot] = (0, col)
    for i, rec in enumerate(records):
        entry: dict[str, Any] = {"cmd": rec.name, "args": dict(rec.args)}
        if rec.number in acks:
            entry["ack_hazard"] = acks[rec.number]
        commands.append(entry)
        positions[("commands", i)] = (1, rec.offset + 1)
        positions[("commands", i, "cmd")] = (1, rec.offset + 1)
        positions[("commands", i, "args")] = (1, rec.offset + 1)
        for name, offset in rec.arg_offsets.items():
            positions[("commands", i, "args", name)] = (1, offset + 1)
    return Document(path, {**header, "commands": commands}, positions, {})


def _retarget(
    d: Diagnostic,
    path: str,
    records: tuple[Record, ...],
    comp_doc: Document | None,
    companion_file: Path,
) -> Diagnostic:
    """Say where a diagnostic of the synthetic document really is, record and byte."""
    if d.path != path:
        return d
    if d.line == 0:  # a header field: it came from the companion (or from the file name)
        if comp_doc is not None and 1 <= d.column <= len(_HEADER_SLOTS):
            line, col = comp_doc.locate(_HEADER_SLOTS[d.column - 1])
            return Diagnostic(str(companion_file), line, col, d.rule, d.message, d.severity)
        return Diagnostic(d.path, 1, 1, d.rule, f"header: {d.message}", d.severity)
    offset = d.column - 1
    rec = next((r for r in reversed(records) if r.offset <= offset), records[0])
    message = d.message
    if d.rule == "hazard-unacknowledged":
        message = (
            message.split("; add")[0] + f"; acknowledge it in {companion_file.name}: "
            f"acks: [{{record: {rec.number}, cmd: {rec.name}, reason: <why it is safe>}}]"
        )
    return Diagnostic(
        d.path, 1, d.column, d.rule, f"record {rec.number} at byte {offset}: {message}", d.severity
    )


def check_binary(
    path: str | Path,
    dictionary: Dictionary,
    graph: FeasibilityGraph,
    products: str | Path | None = None,
) -> CheckResult:
    """Decode and check an F Prime binary sequence; the plan is the one its YAML gives."""
    name = str(path)
    data, problem = read_capped(path)
    if problem is not None or data is None:
        return CheckResult(name, (problem,) if problem else (), None)
    try:
        wd = wire_dictionary(dictionary)
    except Unexpressible as exc:
        return CheckResult(name, (Diagnostic(name, 1, 1, "fprime-dictionary", str(exc)),), None)
    records, diags = decode(data, name, dictionary, wd)
    if diags:
        return CheckResult(name, diags, None)
    comp_file = companion_path(path)
    comp, comp_doc, comp_diags = _read_companion(comp_file)
    if comp_diags:
        return CheckResult(name, tuple(comp_diags), None)
    problems = _time_diagnostics(name, records)
    if comp is not None and comp_doc is not None:
        problems += _ack_diagnostics(comp, comp_doc, records, dictionary)
        header = comp.model_dump(exclude={"fprime_companion", "acks"}, exclude_none=True)
        header["budgets"] = comp.budgets.model_dump(exclude_none=True)
        header["dictionary"] = comp.dictionary.model_dump(exclude_none=True)
        acks = {a.record: a.reason for a in comp.acks}
    else:
        made = _header_without_companion(Path(path), dictionary)
        if isinstance(made, Diagnostic):
            return CheckResult(name, (made, *problems), None)
        header, acks = made, {}
    if problems:
        return CheckResult(name, tuple(sorted(problems, key=sort_key)), None)
    doc = _document(name, header, records, acks)
    result = check_document(doc, dictionary, graph, products)
    fixed = tuple(_retarget(d, name, records, comp_doc, comp_file) for d in result.diagnostics)
    return CheckResult(result.path, fixed, result.plan)


def check_path(
    path: str | Path,
    dictionary: Dictionary,
    graph: FeasibilityGraph,
    products: str | Path | None = None,
) -> CheckResult:
    """Check a sequence file of either form: F Prime binary (``.bin``) or our YAML.

    ``products``: the folder of the model products ``SELECTOR_SET`` names (default: the
    sequence file's folder).
    """
    if is_binary(path):
        return check_binary(path, dictionary, graph, products)
    return check_file(path, dictionary, graph, products)
