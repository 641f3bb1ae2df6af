"""Located diagnostics: the one shape every checker reports in.

Text form: ``path:line:col: error[RULE]: message``; JSON form: a list of
``{path, line, column, rule, severity, message}``. Lines and columns are 1-based; line 0
means the problem has no place in a file (a name given on the command line that names
nothing): the text form is then ``rstar: error[RULE]: message``.

At most :data:`MAX_SHOWN` diagnostics are printed, then one line saying how many more
there are: a hostile file must not turn into megabytes of output.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Literal

Severity = Literal["error", "warning"]
MAX_SHOWN = 100
"""Diagnostics printed at most per report; the rest are counted."""


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One problem found in one input file, with where it is."""

    path: str
    line: int
    column: int
    rule: str
    message: str
    severity: Severity = "error"

    def format(self) -> str:
        """Return the ``path:line:col: severity[RULE]: message`` form."""
        where = f"{self.path}:{self.line}:{self.column}" if self.line > 0 else self.path
        return f"{where}: {self.severity}[{self.rule}]: {self.message}"

    def to_dict(self) -> dict[str, object]:
        """Return the JSON-ready mapping, keys in the documented order."""
        d = asdict(self)
        return {k: d[k] for k in ("path", "line", "column", "rule", "severity", "message")}


def _more(n: int) -> str:
    return f"... and {n:,} more problem{'s' * (n != 1)} (the first {MAX_SHOWN} are shown)"


def format_text(diagnostics: Iterable[Diagnostic], limit: int = MAX_SHOWN) -> str:
    """Render diagnostics one per line, the first ``limit``, then a count of the rest."""
    items = list(diagnostics)
    lines = [d.format() for d in items[:limit]]
    if len(items) > limit:
        lines.append(_more(len(items) - limit))
    return "\n".join(lines)


def format_json(diagnostics: Iterable[Diagnostic], limit: int = MAX_SHOWN) -> str:
    """Render diagnostics as a JSON list, the first ``limit`` and one entry counting the rest."""
    items = list(diagnostics)
    out = [d.to_dict() for d in items[:limit]]
    if len(items) > limit:
        out.append(
            {
                "path": items[limit].path,
                "line": 0,
                "column": 0,
                "rule": "more-problems",
                "severity": "warning",
                "message": _more(len(items) - limit),
            }
        )
    return json.dumps(out, indent=2)


def sort_key(d: Diagnostic) -> tuple[str, int, int, str]:
    """Order diagnostics by file, then position, then rule."""
    return (d.path, d.line, d.column, d.rule)
