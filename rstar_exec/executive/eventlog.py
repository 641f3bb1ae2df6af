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
import sys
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
    SELECTOR_SET = "SELECTOR_SET"
    OPERATOR_CALL = "OPERATOR_CALL"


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


def _complete_lines(fd: int) -> int:
    """Count the complete records of an open log and cut a torn last line.

    A kill during a write can leave a partial last line; it was never a record (the
    record is the line with its newline), so it is removed before appending. The file
    is read in chunks: a long log costs no memory.
    """
    os.lseek(fd, 0, os.SEEK_SET)
    count, size, last_nl = 0, 0, 0
    while chunk := os.read(fd, 1 << 20):
        count += chunk.count(b"\n")
        at = chunk.rfind(b"\n")
        if at >= 0:
            last_nl = size + at + 1
        size += len(chunk)
    if last_nl != size:
        os.ftruncate(fd, last_nl)
    return count


def _open_log(path: Path, exclusive: bool) -> tuple[int, int]:
    """Open the log for append without following a symlink (create it when ``exclusive``).

    Returns:
        The descriptor and the number of complete records already in the file.
    """
    from rstar_exec.filedoor import create_exclusive, open_append, probe

    if exclusive or probe(path) == "missing":
        return create_exclusive(path), 0
    fd = open_append(path)
    return fd, _complete_lines(fd)


def _fallback(text: str) -> None:
    try:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()
    except (OSError, ValueError):  # stderr itself gone: nothing more can be kept
        pass


class EventLog:
    """Append-only ``events.jsonl`` writer (or, without a path, a list ``records``).

    When a write fails (disk full, file-size limit, I/O error) the first failure raises
    :class:`~rstar_exec.errors.OutputError` (the executive answers it with a fault and a
    safe stop) and every record from then on, the failed one included, goes to stderr
    as one JSON line: the log keeps what it could write, stderr the rest.
    """

    def __init__(
        self,
        path: Path | None,
        definitions: Mapping[str, EventDefLike],
        *,
        sol: int = 0,
        exclusive: bool = False,
    ) -> None:
        """Open (append) the log at ``path``; ``None`` keeps records in memory only.

        ``exclusive`` creates it and refuses an existing name (a fresh sol). The path's
        own symlink is never followed.
        """
        self._defs = definitions
        self.sol = sol
        self.records: list[dict[str, Any]] = []
        self._fd: int | None = None
        self.seq = 0
        self.path = path
        self.failed: str | None = None
        self._good = 0  # the file's length up to its last whole record
        if path is not None:
            self._fd, self.seq = _open_log(path, exclusive)

    def _fail(self, exc: OSError, line: str | None) -> None:
        from rstar_exec.errors import OutputError

        first = self.failed is None
        if first:
            self.failed = f"{exc.strerror or exc}"
            fd, self._fd = self._fd, None
            if fd is not None:
                try:
                    # Cut a record torn by the failed write: the log keeps whole records.
                    os.ftruncate(fd, self._good)
                except OSError:
                    pass  # the failure is being reported already
                os.close(fd)
            _fallback(f"rstar: cannot write {self.path} ({self.failed}); events follow on stderr")
        if line is not None:
            _fallback(line)
        if first:
            raise OutputError(f"cannot write the event log {self.path}: {self.failed}")

    def emit(
        self, event: Event, args: Mapping[str, Any], *, time_s: float, cmd_index: int | None
    ) -> dict[str, Any]:
        """Write one event record (unbuffered: it is in the file when this returns).

        Args:
            event: a declared event.
            args: its arguments (NaN and infinities become null).
            time_s: the sol time stamp.
            cmd_index: the 0-based index of the current command in the plan (None at sol
                level); the record carries it as ``command``, counted from 1 as people
                count (command 1 is the sequence's first).

        Raises:
            KeyError: the dictionary does not declare ``event`` (a bug in the executive).
            OutputError: the first time the file cannot be written (see the class).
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
        line = json.dumps(record, sort_keys=False, allow_nan=False)
        if self.path is None:
            self.records.append(record)  # in-memory mode only
        elif self._fd is None:
            _fallback(line)  # the log failed earlier: stderr keeps the record
        else:
            try:
                self._good = os.lseek(self._fd, 0, os.SEEK_END)
                data = (line + "\n").encode("utf-8")
                while data:
                    data = data[os.write(self._fd, data) :]
            except OSError as exc:
                self._fail(exc, line)
        return record

    def sync(self) -> None:
        """Force the log to stable storage (called before each checkpoint)."""
        if self._fd is not None:
            try:
                os.fsync(self._fd)
            except OSError as exc:
                self._good = os.lseek(self._fd, 0, os.SEEK_END)
                self._fail(exc, None)

    def close(self) -> None:
        """Sync and close (a failure here is reported once, like a write's)."""
        if self._fd is not None:
            self.sync()
            if self._fd is not None:
                os.close(self._fd)
                self._fd = None


def read_events(path: Path) -> list[dict[str, Any]]:
    """Read every complete record of an events file."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip():
            out.append(json.loads(line))
    return out
