"""Turn a pydantic ``ValidationError`` into located diagnostics of one input file.

Pydantic already collects every problem of a model; this module points each one at
the line of the YAML value it is about, through :meth:`Document.locate`.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from typing import Any

from pydantic import ValidationError

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.yamlio import Document

ErrorDict = dict[str, Any]
RuleFor = Callable[[ErrorDict], tuple[str, str]]


def _default_rule(err: ErrorDict) -> tuple[str, str]:
    return "schema", _message(err)


def _message(err: ErrorDict) -> str:
    loc = ".".join(str(p) for p in err.get("loc", ()))
    where = f"{loc}: " if loc else ""
    if err["type"] == "missing":
        return f"{where}required field is missing"
    if err["type"] == "extra_forbidden":
        return f"{where}unknown field"
    return f"{where}{err['msg']}"


def located(
    doc: Document,
    exc: ValidationError,
    *,
    prefix: Sequence[Hashable] = (),
    rule_for: RuleFor = _default_rule,
) -> list[Diagnostic]:
    """Return one diagnostic per pydantic error, located in ``doc``.

    Args:
        doc: the document the model was validated from.
        exc: the validation error.
        prefix: the location in ``doc`` of the data that was validated.
        rule_for: maps one pydantic error to ``(rule, message)``.
    """
    out: list[Diagnostic] = []
    for err in exc.errors(include_url=False):
        loc = (*prefix, *err.get("loc", ()))
        ctx = err.get("ctx") or {}
        if isinstance(ctx.get("where"), tuple):  # a validator named the exact value
            loc = (*prefix, *ctx["where"])
        rule, message = rule_for(err)
        # a missing or unknown key is best shown at the key (or its parent mapping)
        key = err["type"] == "extra_forbidden"
        out.append(doc.diagnostic(loc, rule, message, key=key))
    return out
