"""Pydantic errors in plain words, located in the YAML file they came from.

Every file format (sequence header, dictionary, graph, scenario, campaign) is a pydantic
model read from a :class:`~rstar_exec.yamlio.Document`. Pydantic collects every problem
with a location and a type; this module turns each into one diagnostic at the line of the
value (or key) it is about, with a message in the project's words rather than the
library's: an unknown field names the fields that exist and the nearest one, an unknown
union tag names the tags, a regular-expression pattern is said in words.
"""

from __future__ import annotations

import difflib
import re
import types
import typing
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from typing import Any, Literal, TypeVar, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError
from pydantic_core import ErrorDetails

from rstar_exec.diagnostics import MAX_SHOWN, Diagnostic
from rstar_exec.yamlio import Document

ModelT = TypeVar("ModelT", bound=BaseModel)

ErrorDict = ErrorDetails
RuleFor = Callable[[ErrorDict], str]

_RANGE_WORDS = {
    "greater_than": "greater than {gt}",
    "greater_than_equal": "at least {ge}",
    "less_than": "less than {lt}",
    "less_than_equal": "at most {le}",
}
_TYPE_WORDS = {
    "int_type": "a whole number",
    "int_from_float": "a whole number",
    "int_parsing": "a whole number",
    "float_type": "a number",
    "float_parsing": "a number",
    "finite_number": "a finite number",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
    "string_type": "text",
    "dict_type": "a mapping of names to values",
    "model_type": "a mapping of fields",
    "model_attributes_type": "a mapping of fields",
    "list_type": "a list",
    "tuple_type": "a list",
    "union_tag_invalid_type": "a mapping",
}
# Hand-written words for patterns the generic reader below cannot say well.
_PATTERN_WORDS = {
    r"^[0-9a-f]{64}$": "64 lowercase hexadecimal digits (a sha256)",
    r"^[a-z][a-z0-9_]*(_[A-Z][A-Z0-9_]*)?$": (
        "lowercase letters, digits and '_', starting with a lowercase letter, "
        "optionally ending in '_' and a capitalised mode name"
    ),
}
_CLASS_WORDS = {"a-z": "lowercase letters", "A-Z": "capital letters", "0-9": "digits"}
_SIMPLE_PATTERN = re.compile(r"^\^\[([^\]]+)\]\[([^\]]+)\](?:\*|\{0,(\d+)\})\$$")


def did_you_mean(word: object, choices: Iterable[str]) -> str:
    """Return ``"; did you mean 'X'?"`` for the closest choice, or ``""``.

    Closest: the same word in another case; then a choice the word starts or is part
    of (``WALK`` -> ``WALK_STANCE``), or that is part of the word; then the nearest by
    edit similarity.
    """
    options = [c for c in choices if isinstance(c, str)]
    text = str(word)
    if not options or not text:
        return ""
    by_upper = {c.upper(): c for c in options}
    if text.upper() in by_upper:
        return f"; did you mean '{by_upper[text.upper()]}'?"
    upper = text.upper()
    if len(upper) >= 3:
        # Rank: the word begins the choice, is inside it, or holds it; then the fewest
        # letters to add or drop.
        ranked = [
            (0 if c.upper().startswith(upper) else 1 if upper in c.upper() else 2, c)
            for c in options
            if upper in c.upper() or (len(c) >= 3 and c.upper() in upper)
        ]
        if ranked:
            best = min(ranked, key=lambda rc: (rc[0], abs(len(rc[1]) - len(text)), rc[1]))[1]
            return f"; did you mean '{best}'?"
    close = difflib.get_close_matches(text, options, n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


class Hints:
    """A :func:`did_you_mean` that stops suggesting after ``limit`` calls.

    Only the first :data:`~rstar_exec.diagnostics.MAX_SHOWN` diagnostics are printed; a
    hostile file with 70,000 unknown keys must not pay for 70,000 suggestions.
    """

    def __init__(self, limit: int = MAX_SHOWN) -> None:
        """Allow ``limit`` suggestions."""
        self.left = limit

    def __call__(self, word: object, choices: Iterable[str]) -> str:
        """Return :func:`did_you_mean`'s hint while the budget lasts, then ``""``."""
        if self.left <= 0:
            return ""
        self.left -= 1
        return did_you_mean(word, choices)


def describe_pattern(pattern: str) -> str:
    """Say in words what text a regular expression of a name field accepts."""
    if pattern in _PATTERN_WORDS:
        return _PATTERN_WORDS[pattern]
    m = _SIMPLE_PATTERN.match(pattern)
    if m is None:
        return "a name in the required form"
    first, rest, longest = m.groups()
    words = _class_words(rest)
    start = _class_words(first, joiner=" or ")
    start = start.replace("capital letters, lowercase letters", "letters")
    start = start.replace("lowercase letters", "a lowercase letter")
    start = start.replace("capital letters", "a capital letter").replace("digits", "a digit")
    start = start.replace("letters", "a letter")
    length = f" (at most {int(longest) + 1} characters)" if longest else ""
    return f"{words}, starting with {start}{length}"


def _class_words(chars: str, joiner: str = " and ") -> str:
    parts: list[str] = []
    extra: list[str] = []
    i = 0
    while i < len(chars):
        if chars[i : i + 2] == "\\w":
            parts.append("letters, digits, '_'")
            i += 2
        elif chars[i : i + 3] in _CLASS_WORDS:
            parts.append(_CLASS_WORDS[chars[i : i + 3]])
            i += 3
        else:
            extra.append(f"'{chars[i]}'")
            i += 1
    items = parts + extra
    if len(items) == 1:
        return items[0]
    return ", ".join(items[:-1]) + joiner + items[-1]


def data_path(data: Any, loc: Sequence[Hashable]) -> tuple[Hashable, ...]:
    """Return the segments of a pydantic location that are keys or indexes of ``data``.

    Pydantic puts union tags and member names into locations; they are not in the file.
    """
    out: list[Hashable] = []
    node = data
    for seg in loc:
        if isinstance(node, dict) and seg in node:
            node = node[seg]
            out.append(seg)
        elif isinstance(node, list) and isinstance(seg, int) and 0 <= seg < len(node):
            node = node[seg]
            out.append(seg)
        elif isinstance(node, dict | list):
            out.append(seg)  # a missing key: it is still the one the error is about
            node = None
    return tuple(out)


def show_path(path: Sequence[Hashable]) -> str:
    """Spell a data path the way a reader writes it: ``bounds[0].margin_j``."""
    text = ""
    for seg in path:
        text += f"[{seg}]" if isinstance(seg, int) else (f".{seg}" if text else str(seg))
    return text


def _unwrap(tp: Any) -> Any:
    while True:
        origin = get_origin(tp)
        if origin is typing.Annotated:
            tp = get_args(tp)[0]
        elif origin in (Union, types.UnionType):
            members = [a for a in get_args(tp) if a is not type(None)]
            if len(members) != 1:
                return tp
            tp = members[0]
        else:
            return tp


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _tag_member(members: Sequence[Any], seg: Hashable) -> Any | None:
    for member in members:
        inner = _unwrap(member)
        if getattr(inner, "__name__", None) == seg:
            return inner
        if _is_model(inner):
            for field in inner.model_fields.values():
                if get_origin(field.annotation) is Literal and seg in get_args(field.annotation):
                    return inner
    return None


def type_at(model: Any, loc: Sequence[Hashable]) -> Any | None:
    """Return the type the pydantic location ``loc`` of ``model`` names (None: unknown)."""
    tp: Any = model
    for seg in loc:
        tp = _unwrap(tp)
        origin = get_origin(tp)
        if origin in (Union, types.UnionType):
            member = _tag_member(get_args(tp), seg)
            if member is not None:
                tp = member
                continue
            return None
        if _is_model(tp):
            field = tp.model_fields.get(str(seg))
            if field is None:
                return None
            tp = field.annotation
        elif origin in (tuple, list) and isinstance(seg, int):
            tp = get_args(tp)[0]
        elif origin is dict:
            tp = get_args(tp)[1]
        else:
            return None
    return _unwrap(tp)


def fields_at(model: Any, loc: Sequence[Hashable]) -> tuple[str, ...]:
    """Return the field names of the model at ``loc`` (empty if it is not a model)."""
    tp = type_at(model, loc)
    return tuple(tp.model_fields) if tp is not None and _is_model(tp) else ()


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _num(x: Any) -> str:
    return f"{x:,}" if isinstance(x, int) and not isinstance(x, bool) else f"{x:g}"


def plain_message(
    err: ErrorDict,
    data: Any,
    model: type[BaseModel] | None = None,
    nouns: Mapping[str, str] | None = None,
    prefix: Sequence[Hashable] = (),
    hint: Callable[[object, Iterable[str]], str] = did_you_mean,
) -> str:
    """Say one pydantic error in plain words, naming where in the file it is.

    Args:
        err: one entry of ``ValidationError.errors()``.
        data: the whole document's data (to drop union tags from the location).
        model: the model validated (to name the fields and tags that exist).
        nouns: what a list's entries are called, by its field name (``slips`` -> ``slip``).
        prefix: the location in ``data`` of what ``model`` validated.
        hint: the did-you-mean to use (a :class:`Hints` to bound the work).
    """
    loc = tuple(err.get("loc", ()))
    kind = err["type"]
    ctx = err.get("ctx") or {}
    path = data_path(data, (*prefix, *loc))
    where = show_path(path)
    value = err.get("input")
    if kind == "extra_forbidden":
        parent, name = show_path(path[:-1]), path[-1] if path else "?"
        allowed = fields_at(model, loc[:-1]) if model is not None else ()
        inside = f" in {parent}" if parent else ""
        known = f" (fields: {', '.join(allowed)})" if allowed else ""
        return f"unknown field '{name}'{inside}{hint(str(name), allowed)}{known}"
    if kind == "missing":
        parent = show_path(path[:-1])
        return f"required field '{path[-1] if path else '?'}' is missing" + (
            f" in {parent}" if parent else ""
        )
    if kind in ("union_tag_invalid", "union_tag_not_found", "literal_error"):
        return _tag_message(kind, ctx, path, value, nouns or {}, hint)
    at = f"{where}: " if where else ""
    if kind in _RANGE_WORDS:
        limit = _RANGE_WORDS[kind].format(**{k: _num(v) for k, v in ctx.items()})
        return f"{at}must be {limit} (got {_show(value)})"
    if kind == "string_pattern_mismatch":
        return f"{at}{_show(value)} must be {describe_pattern(str(ctx.get('pattern', '')))}"
    if kind in ("string_too_short", "too_short"):
        least = ctx.get("min_length", 1)
        what = "character" if kind == "string_too_short" else "entry"
        return f"{at}needs at least {least} {what}{'s' * (least != 1)}"
    if kind in ("string_too_long", "too_long"):
        most = ctx.get("max_length", 0)
        what = "character" if kind == "string_too_long" else "entry"
        return f"{at}allows at most {most:,} {what}{'s' * (most != 1)}"
    if kind in _TYPE_WORDS:
        return f"{at}must be {_TYPE_WORDS[kind]}, not {_show(value)} ({type(value).__name__})"
    if kind in ("value_error", "assertion_error"):
        return at + str(err["msg"]).removeprefix("Value error, ").removeprefix("Assertion failed, ")
    # A custom error type (PydanticCustomError) carries the project's own words.
    if kind.startswith(("union_", "dict_", "list_", "string_", "int_", "float_", "bool_")):
        return f"{at}is not valid here ({kind.replace('_', ' ')}, got {_show(value)})"
    return at + str(err["msg"]).replace("Input should be", "must be")


def _tag_message(
    kind: str,
    ctx: Mapping[str, Any],
    path: Sequence[Hashable],
    value: Any,
    nouns: Mapping[str, str],
    hint: Callable[[object, Iterable[str]], str],
) -> str:
    if kind == "literal_error":
        raw = str(ctx.get("expected", ""))
        # strings come quoted ('a' or 'b'); numbers bare (2, or 1 or 2)
        expected = re.findall(r"'([^']*)'", raw) or re.split(r",\s*|\s+or\s+", raw)
        field = str(path[-1]) if path else "value"
        owner = next((str(s) for s in reversed(path[:-1]) if isinstance(s, str)), "")
        suggestion = hint(value, expected)
        choices = ", ".join(expected)
        if field == "kind":
            noun = nouns.get(owner, owner.removesuffix("s"))
            inside = show_path(path[:-1])
            return (
                f"unknown {noun} kind {_show(value)} in {inside}; expected one of "
                f"{choices}{suggestion}"
            )
        return f"{show_path(path)}: {_show(value)} is not one of {choices}{suggestion}"
    owner = next((str(s) for s in reversed(path) if isinstance(s, str)), "")
    noun = nouns.get(owner, owner.removesuffix("s"))
    tag = str(ctx.get("discriminator", "kind")).strip("'")
    where = show_path(path)
    if kind == "union_tag_not_found":
        return f"{where}: a {noun} entry needs a '{tag}' field"
    expected = re.findall(r"'([^']*)'", str(ctx.get("expected_tags", "")))
    got = ctx.get("tag", "?")
    return (
        f"unknown {noun} {tag} '{got}' in {where}; expected one of "
        f"{', '.join(expected)}{hint(got, expected)}"
    )


def _echo(err: ErrorDict) -> bool:
    """Tell whether ``err`` only echoes its items' errors (a list too short once they failed)."""
    ctx = err.get("ctx") or {}
    given = err.get("input")
    return (
        err["type"] == "too_short"
        and isinstance(given, list | tuple | dict)
        and len(given) >= int(ctx.get("min_length", 0))
    )


def located(
    doc: Document,
    exc: ValidationError,
    rule: str | RuleFor,
    *,
    model: type[BaseModel] | None = None,
    prefix: Sequence[Hashable] = (),
    nouns: Mapping[str, str] | None = None,
) -> list[Diagnostic]:
    """Return one plain-words diagnostic per pydantic error, located in ``doc``.

    Args:
        doc: the document the model was validated from.
        exc: the validation error.
        rule: the rule id of every diagnostic, or a function of the error giving it.
        model: the model that was validated (for the names of fields and tags).
        prefix: the location in ``doc`` of the data that was validated.
        nouns: what a list's entries are called, by field name, for tag messages.
    """
    out: list[Diagnostic] = []
    hints = Hints()
    for err in exc.errors(include_url=False):
        if _echo(err):
            continue
        loc = (*prefix, *err.get("loc", ()))
        ctx = err.get("ctx") or {}
        if isinstance(ctx.get("where"), tuple):  # a validator named the exact value
            loc = (*prefix, *ctx["where"])
        message = plain_message(err, doc.data, model, nouns, prefix, hints)
        # An unknown key is best shown at the key itself.
        key = err["type"] == "extra_forbidden"
        rule_id = rule if isinstance(rule, str) else rule(err)
        out.append(doc.diagnostic(loc, rule_id, message, key=key))
    return out


__all__ = [
    "Hints",
    "data_path",
    "describe_pattern",
    "did_you_mean",
    "fields_at",
    "located",
    "plain_message",
    "show_path",
    "type_at",
]


def load_section(path: Any, key: str, model: type[ModelT], rule: str) -> ModelT:
    """Read a YAML file holding one ``key:`` mapping and validate it as ``model``.

    The shape of the project's small config files (the reward weights, the expert's
    rules): one top-level key, a strict pydantic model under it.

    Raises:
        InputError: located diagnostics for every problem of the file (nothing loaded).
    """
    from rstar_exec.errors import InputError
    from rstar_exec.yamlio import load_file

    doc = load_file(path)
    if not isinstance(doc.data, dict) or set(doc.data) != {key}:
        raise InputError([doc.diagnostic((), "schema", f"the file must hold one '{key}:' mapping")])
    try:
        return model.model_validate(doc.data[key])
    except ValidationError as exc:
        raise InputError(located(doc, exc, rule, model=model, prefix=(key,))) from None
