"""The event log (EVRs): one JSON object per line, flushed per record, append-only.

Every event the executive can emit is a member of :class:`Event`, and the writer refuses
a name the dictionary does not declare (a bug, so it raises). A meta-test checks that
every member is declared and that the code emits nothing but members.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from enum import StrEnum
from pathlib import Path
from typing import Any, Protocol


class Event(StrEnum):
    """Events the executive emits (names as the dictionary declares them)."""

    SEQUENCE_STARTED = "SEQUENCE_STARTED"
    CMD_DISPATCHED = "CMD_DISPATCHED"
    CMD_COMPLETED = "CMD_COMPLETED"
    CMD_FAILED = "CMD_FAILED"
    MODE_SWITCH = "MODE_SWITCH"
    LATCH_RELEASE = "LATCH_RELEASE"
    RETURN_TO_REFERENCE = "RETURN_TO_REFERENCE"
    LOWER_BOUND_UPDATE = "LOWER_BOUND_UPDATE"
    POSTURE_REACHED = "POSTURE_REACHED"
    FAULT = "FAULT"
    SAFE_STOP = "SAFE_STOP"
    SEQUENCE_COMPLETE = "SEQUENCE_COMPLETE"
    STATE_LOADED = "STATE_LOADED"
    STATE_REFUSED = "STATE_REFUSED"
    RESUMED = "RESUMED"
    PARAMS_SET = "PARAMS_SET"
    DOWNLINK = "DOWNLINK"


class EventDefLike(Protocol):
    """What the writer needs of a dictionary event definition."""

    id: int
    severity: str
    format: str


_FIELD = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)(?::([^{}]{0,16}))?\}")


def render(fmt: str, args: Mapping[str, Any]) -> str:
    """Fill ``{name}`` / ``{name:spec}`` fields of a dictionary format string.

    Only plain names are substituted (no attribute or index access, unlike
    ``str.format``), so a format string from a file cannot reach into objects; a field
    that is missing or does not take the spec is left as written.
    """

    def one(m: re.Match[str]) -> str:
        if m.group(1) not in args:
            return m.group(0)
        value = args[m.group(1)]
        try:
            return format(value, m.group(2) or "")
        except (TypeError, ValueError):
            return str(value)

    return _FIELD.sub(one, fmt)


def _jsonable(value: Any) -> Any:
    """Make a value strict-JSON: NaN/inf become null (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def _complete_lines(path: Path) -> int:
    """Count the complete records of an existing log and cut a torn last line.

    A kill during a write can leave a partial last line; it was never a record (the
    record is the line with its newline), so it is removed before appending.
    """
    if not path.exists():
        return 0
    data = path.read_bytes()
    keep = data.rfind(b"\n") + 1
    if keep != len(data):
        with path.open("r+b") as fh:
            fh.truncate(keep)
    return data[:keep].count(b"\n")


class EventLog:
    """Append-only ``events.jsonl`` writer (or, without a path, a list ``records``)."""

    def __init__(
        self, path: Path | None, definitions: Mapping[str, EventDefLike], *, sol: int = 0
    ) -> None:
        """Open (append) the log at ``path``; ``None`` keeps records in memory only."""
        self._defs = definitions
        self.sol = sol
        self.records: list[dict[str, Any]] = []
        self._fh = None
        self.seq = 0
        if path is not None:
            self.seq = _complete_lines(path)
            self._fh = path.open("a", encoding="utf-8")

    def emit(
        self, event: Event, args: Mapping[str, Any], *, time_s: float, cmd_index: int | None
    ) -> dict[str, Any]:
        """Write one event record and flush it.

        Args:
            event: a declared event.
            args: its arguments (NaN and infinities become null).
            time_s: the sol time stamp.
            cmd_index: the 0-based index of the current command in the plan (None at sol
                level); the record carries it as ``command``, counted from 1 as people
                count (command 1 is the sequence's first).

        Raises:
            KeyError: the dictionary does not declare ``event`` (a bug in the executive).
        """
        definition = self._defs[event.value]
        clean = _jsonable(args)
        record = {
            "seq": self.seq,
            "event": event.value,
            "id": definition.id,
            "severity": definition.severity,
            "sol": self.sol,
            "command": None if cmd_index is None else cmd_index + 1,
            "time_s": round(float(time_s), 6),
            "args": clean,
            "message": render(definition.format, clean),
        }
        self.seq += 1
        if self._fh is None:
            self.records.append(record)  # in-memory mode only
        else:
            self._fh.write(json.dumps(record, sort_keys=False, allow_nan=False) + "\n")
            self._fh.flush()
        return record

    def sync(self) -> None:
        """Force the log to stable storage (called before each checkpoint)."""
        if self._fh is not None:
            self._fh.flush()
            os.fsync(self._fh.fileno())

    def close(self) -> None:
        """Flush, sync and close."""
        if self._fh is not None:
            self.sync()
            self._fh.close()
            self._fh = None


def read_events(path: Path) -> list[dict[str, Any]]:
    """Read every complete record of an events file."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip():
            out.append(json.loads(line))
    return out
