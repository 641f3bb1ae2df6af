"""The telemetry file: one CSV row per primitive executed, flushed per row.

Columns: bookkeeping (``sol, command, attempt, step, primitive, kind``; ``command`` counts
from 1, the sequence's first command), then the executive's channels (``time_s,
odometer_m, energy_j, mode, posture, cost_j_per_m``, where ``odometer_m`` is the sol's
odometer, the distance travelled since the sol started, as in every output file,
``q_<MODE>`` and ``lb_<MODE>`` per mode, where ``lb`` is the learned lower bound C̄),
then any other dictionary-declared channel the plant reports. ``attempt`` counts
resumes: rows of a command cut short by a kill stay in the file under the earlier
attempt number, and the re-run writes new rows.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

BOOKKEEPING = ("sol", "command", "attempt", "step", "primitive", "kind")
CORE = ("time_s", "odometer_m", "energy_j", "mode", "posture", "cost_j_per_m")


def columns(modes: Sequence[str], declared: Iterable[str] = ()) -> tuple[str, ...]:
    """Return the telemetry header for ``modes`` plus extra declared channels."""
    per_mode = tuple(f"q_{m}" for m in modes) + tuple(f"lb_{m}" for m in modes)
    fixed = BOOKKEEPING + CORE + per_mode
    extra = tuple(sorted(c for c in declared if c not in fixed))
    return fixed + extra


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(round(value, 9))
    return str(value)


class TelemetryWriter:
    """Append rows to ``telemetry.csv``; header written once, torn last row cut.

    The path's own symlink is never followed. When a write fails (disk full, ...) the
    first failure raises :class:`~rstar_exec.errors.OutputError` (the executive answers
    it with a fault and a safe stop); later rows are counted in ``dropped``, not written.
    """

    def __init__(
        self, path: Path | None, header: Sequence[str], *, exclusive: bool = False
    ) -> None:
        """Open (append) ``path``; ``None`` keeps rows in memory (``rows``) instead.

        ``exclusive`` creates the file and refuses an existing name (a fresh sol).
        """
        from rstar_exec.filedoor import create_exclusive, open_append, probe

        self.header = tuple(header)
        self.rows: list[dict[str, Any]] = []
        self._fh: Any = None
        self.path = path
        self.failed: str | None = None
        self.dropped = 0
        if path is None:
            return
        if exclusive or probe(path) == "missing":
            fd, fresh = create_exclusive(path), True
        else:
            fd = open_append(path)
            size = os.fstat(fd).st_size
            fresh = size == 0
            if not fresh:
                keep = _last_newline(fd, size)
                if keep != size:
                    os.ftruncate(fd, keep)
        self._fh = os.fdopen(fd, "a", encoding="utf-8", newline="")
        self._csv = csv.writer(self._fh, lineterminator="\n")
        if fresh:
            self._guarded(lambda: self._csv.writerow(self.header))

    def _guarded(self, write: Callable[[], object]) -> None:
        from rstar_exec.errors import OutputError

        if self._fh is None:
            self.dropped += 1
            return
        try:
            write()
            self._fh.flush()
        except OSError as exc:
            self.failed = f"{exc.strerror or exc}"
            fh, self._fh = self._fh, None
            try:
                fh.close()
            except OSError:
                pass  # being reported
            raise OutputError(f"cannot write telemetry {self.path}: {self.failed}") from None

    def write(self, row: Mapping[str, Any]) -> None:
        """Write one row (unknown keys are a bug: the header is closed)."""
        unknown = set(row) - set(self.header)
        if unknown:
            raise KeyError(f"undeclared telemetry channels {sorted(unknown)}")
        if self.path is None:
            self.rows.append(dict(row))  # in-memory mode only: a long sol must not grow RAM
        else:
            cells = [_cell(row.get(c)) for c in self.header]
            self._guarded(lambda: self._csv.writerow(cells))

    def close(self) -> None:
        """Flush and close."""
        if self._fh is not None:
            self._guarded(lambda: None)
            if self._fh is not None:
                self._fh.close()
                self._fh = None


def _last_newline(fd: int, size: int) -> int:
    """Return the length of the file up to its last newline (reading backwards in blocks)."""
    end = size
    while end > 0:
        start = max(0, end - (1 << 16))
        block = os.pread(fd, end - start, start)
        at = block.rfind(b"\n")
        if at >= 0:
            return start + at + 1
        end = start
    return 0


def read_telemetry(path: Path) -> list[dict[str, str]]:
    """Read a telemetry file back as rows of strings."""
    with path.open(encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))
