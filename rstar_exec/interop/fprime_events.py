"""A sol's event log (``events.jsonl``) in the text form F Prime's GDS logs events.

fprime-gds's ``DataLogger`` writes one line per event to ``event.log`` with
``EventData.get_str``: ``<time>: <name> <severity> : <text>`` by default, and
``<time>,<raw time>,<name>,<id>,<severity>,<text>`` in its verbose CSV mode. Our event
times count seconds from the sequence start, which F Prime writes as time base
``TB_NONE`` (no clock): the readable time is ``TB_NONE: <s>.<us>s, context=0`` and the
raw one ``(0(0)-<s>:<us>)``. Names are qualified as in the dictionary export.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.errors import InputError
from rstar_exec.filedoor import FileDoorError, read_regular
from rstar_exec.interop.fprime_types import wire_dictionary

MAX_EVENTS_BYTES = 64 * 1024 * 1024  # a sol writes a few thousand events
MAX_LINE_CHARS = 64 * 1024
FORMATS = ("fprime", "fprime-csv")


def _times(time_s: float) -> tuple[str, str]:
    micros = round(time_s * 1_000_000)
    secs, usecs = divmod(micros, 1_000_000)
    return f"TB_NONE: {secs}.{usecs:06d}s, context=0", f"(0(0)-{secs}:{usecs})"


def _record(path: str, number: int, line: str, dictionary: Dictionary) -> dict[str, Any]:
    def bad(message: str) -> InputError:
        return InputError([Diagnostic(path, number, 1, "events-record", message)])

    if len(line) > MAX_LINE_CHARS:
        raise bad(f"line of {len(line):,} characters exceeds the cap of {MAX_LINE_CHARS:,}")
    try:
        record = json.loads(line)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise bad(f"not JSON: {exc}") from None
    if not isinstance(record, dict):
        raise bad("an event record is a JSON object")
    name, time_s, message = record.get("event"), record.get("time_s"), record.get("message")
    if not isinstance(name, str) or name not in dictionary.events:
        raise bad(f"event {name!r} is not in dictionary {dictionary.name}")
    if (
        isinstance(time_s, bool)
        or not isinstance(time_s, int | float)
        or not (math.isfinite(time_s) and 0 <= time_s <= 1e9)
    ):
        raise bad(f"time_s {time_s!r} is not a time in seconds")
    if not isinstance(message, str):
        raise bad("message is not a string")
    return record


def read_event_lines(path: str | Path, dictionary: Dictionary) -> Iterator[dict[str, Any]]:
    """Yield each record of an ``events.jsonl``, checked (bounded read, located errors).

    Raises:
        InputError: the file cannot be read or a record is not one of ours.
    """
    name = str(path)
    try:
        # The one file door: regular files only, non-blocking (a FIFO never hangs).
        raw = read_regular(path, MAX_EVENTS_BYTES)
    except FileDoorError as exc:
        rule = "events-too-large" if exc.reason == "too-large" else "file-unreadable"
        raise InputError([Diagnostic(name, 1, 1, rule, exc.message)]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            [Diagnostic(name, 1, 1, "events-encoding", f"not UTF-8 (byte {exc.start})")]
        ) from None
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip():
            yield _record(name, number, line, dictionary)


def to_fprime_log(path: str | Path, dictionary: Dictionary, fmt: str = "fprime") -> str:
    """Return the events of ``path`` as F Prime GDS ``event.log`` lines.

    Raises:
        InputError: see :func:`read_event_lines`.
    """
    wd = wire_dictionary(dictionary)
    lines = []
    for record in read_event_lines(path, dictionary):
        event = dictionary.events[record["event"]]
        readable, raw = _times(float(record["time_s"]))
        severity = f"EventSeverity.{event.severity}"  # how the GDS prints its enum
        name = wd.qualified(event.name)
        text = record["message"]
        if fmt == "fprime-csv":
            lines.append(f"{readable},{raw},{name},{event.id},{severity},{text}")
        else:
            lines.append(f"{readable}: {name} {severity} : {text}")
    return "".join(line + "\n" for line in lines)
