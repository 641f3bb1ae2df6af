"""Located diagnostics: the one shape every checker reports in.

Text form: ``path:line:col: error[RULE]: message``; JSON form: a list of
``{path, line, column, rule, severity, message}``. Lines and columns are 1-based.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Literal

Severity = Literal["error", "warning"]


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
        where = f"{self.path}:{self.line}:{self.column}"
        return f"{where}: {self.severity}[{self.rule}]: {self.message}"

    def to_dict(self) -> dict[str, object]:
        """Return the JSON-ready mapping, keys in the documented order."""
        d = asdict(self)
        return {k: d[k] for k in ("path", "line", "column", "rule", "severity", "message")}


def format_text(diagnostics: Iterable[Diagnostic]) -> str:
    """Render diagnostics one per line."""
    return "\n".join(d.format() for d in diagnostics)


def format_json(diagnostics: Iterable[Diagnostic]) -> str:
    """Render diagnostics as a JSON list."""
    return json.dumps([d.to_dict() for d in diagnostics], indent=2)


def sort_key(d: Diagnostic) -> tuple[str, int, int, str]:
    """Order diagnostics by file, then position, then rule."""
    return (d.path, d.line, d.column, d.rule)
