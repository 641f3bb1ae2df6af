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
from collections.abc import Iterable, Mapping, Sequence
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
    """Append rows to ``telemetry.csv``; header written once, torn last row cut."""

    def __init__(self, path: Path | None, header: Sequence[str]) -> None:
        """Open (append) ``path``; ``None`` keeps rows in memory (``rows``) instead."""
        self.header = tuple(header)
        self.rows: list[dict[str, Any]] = []
        self._fh = None
        if path is None:
            return
        fresh = not path.exists() or path.stat().st_size == 0
        if not fresh:
            data = path.read_bytes()
            keep = data.rfind(b"\n") + 1
            if keep != len(data):
                with path.open("r+b") as fh:
                    fh.truncate(keep)
        self._fh = path.open("a", encoding="utf-8", newline="")
        self._csv = csv.writer(self._fh, lineterminator="\n")
        if fresh:
            self._csv.writerow(self.header)
            self._fh.flush()

    def write(self, row: Mapping[str, Any]) -> None:
        """Write one row (unknown keys are a bug: the header is closed)."""
        unknown = set(row) - set(self.header)
        if unknown:
            raise KeyError(f"undeclared telemetry channels {sorted(unknown)}")
        if self._fh is None:
            self.rows.append(dict(row))  # in-memory mode only: a long sol must not grow RAM
        else:
            self._csv.writerow([_cell(row.get(c)) for c in self.header])
            self._fh.flush()

    def close(self) -> None:
        """Flush and close."""
        if self._fh is not None:
            self._fh.flush()
            self._fh.close()
            self._fh = None


def read_telemetry(path: Path) -> list[dict[str, str]]:
    """Read a telemetry file back as rows of strings."""
    with path.open(encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))
