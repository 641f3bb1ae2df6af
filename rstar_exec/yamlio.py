"""The one door for input files: hostile-input-proof YAML reading with positions.

Every file the project reads from a user (sequences, dictionaries, graphs, scenarios,
campaigns, state) comes through :func:`load_file` or :func:`load_text`. The reader
builds plain Python data (dict, list, str, int, float, bool, None) straight from the
parser's event stream, so no YAML tag ever builds an object, and it refuses, with one
located diagnostic each:

- more bytes than a cap, text that is not UTF-8, more than one document, an empty file;
- anchors and aliases (cheap to load, huge once expanded), merge keys (``<<``), explicit
  tags of any kind;
- nesting deeper than a cap, more nodes than a cap, a scalar longer than a cap;
- duplicate keys (PyYAML silently keeps the last), keys that are not strings;
- NaN or infinite numbers, YAML 1.1 traps: ``yes/no/on/off`` booleans, base-60
  numbers such as ``1:30``, leading-zero octals, and numbers YAML 1.1 reads as text
  such as ``1.5e3`` or ``-.5`` (write ``true``/``false``, ``1.5e+3``, ``-0.5``, or quote).

It keeps the line and column of every value, so a checker can point at it:
:meth:`Document.locate` maps a pydantic error location back to a line.
"""

from __future__ import annotations

import math
import re
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import yaml

from rstar_exec.diagnostics import Diagnostic, Severity
from rstar_exec.errors import InputError
from rstar_exec.filedoor import FileDoorError, read_regular

try:  # libyaml's parser is ~10x faster; the pure-Python one behaves the same.
    _Loader: type = yaml.CSafeLoader
except AttributeError:  # pragma: no cover - depends on the PyYAML build
    _Loader = yaml.SafeLoader

Loc = tuple[Hashable, ...]


@dataclass(frozen=True, slots=True)
class Limits:
    """Caps applied to one input file."""

    max_bytes: int = 4 * 1024 * 1024
    max_depth: int = 32
    # The largest valid file measured: the 10,000-command benchmark sequence, 87,519
    # nodes. 150,000 leaves room and refuses a hostile file in about half a second.
    max_nodes: int = 150_000
    max_scalar_chars: int = 4096


DEFAULT_LIMITS = Limits()


@dataclass(slots=True)
class Document:
    """Plain data read from one YAML file, with the position of every value and key."""

    path: str
    data: Any
    positions: dict[Loc, tuple[int, int]] = field(default_factory=dict)
    key_positions: dict[Loc, tuple[int, int]] = field(default_factory=dict)

    def locate(self, loc: Sequence[Hashable]) -> tuple[int, int]:
        """Return the (line, column) of the deepest known value along ``loc``.

        Segments that are not data keys (a pydantic union tag, say) are skipped, so a
        pydantic ``ValidationError`` location maps to the nearest value in the file.
        """
        best = self.positions.get((), (1, 1))
        prefix: Loc = ()
        for seg in loc:
            candidate = (*prefix, seg)
            if candidate in self.positions:
                prefix = candidate
                best = self.positions[candidate]
        return best

    def locate_key(self, loc: Sequence[Hashable]) -> tuple[int, int]:
        """Return the position of the key ``loc`` itself, else of its nearest value."""
        key = tuple(loc)
        if key in self.key_positions:
            return self.key_positions[key]
        return self.locate(loc)

    def diagnostic(
        self,
        loc: Sequence[Hashable],
        rule: str,
        message: str,
        *,
        key: bool = False,
        severity: Severity = "error",
    ) -> Diagnostic:
        """Build a diagnostic located at ``loc`` (at the key itself when ``key``)."""
        line, col = self.locate_key(loc) if key else self.locate(loc)
        return Diagnostic(self.path, line, col, rule, message, severity)


_AMBIGUOUS_BOOL = {"yes", "no", "on", "off", "y", "n"}
_INT_DEC = re.compile(r"^[-+]?(0|[1-9][0-9_]*)$")
_FLOAT_SPECIAL = re.compile(r"^[-+]?\.(inf|nan)$", re.IGNORECASE)
# 1e5, 1.5e3, -.5: numbers in YAML 1.2 and JSON, but strings to PyYAML's YAML 1.1
# resolver (its float needs a dot and a signed exponent, and no sign before a bare dot).
# Only reached for plain scalars the resolver left as text.
_NUMBER_LIKE = re.compile(r"^[-+]?(?=\.?[0-9])([0-9][0-9_]*)?(\.[0-9_]*)?([eE][-+]?[0-9]+)?$")
_resolver = yaml.resolver.Resolver()


def _fail(path: str, mark: Any, rule: str, message: str) -> InputError:
    line = (mark.line + 1) if mark is not None else 1
    col = (mark.column + 1) if mark is not None else 1
    return InputError([Diagnostic(path, line, col, rule, message)])


def _scalar(path: str, ev: yaml.ScalarEvent, limits: Limits) -> Any:
    value = ev.value
    if len(value) > limits.max_scalar_chars:
        raise _fail(
            path,
            ev.start_mark,
            "yaml-scalar-too-long",
            f"scalar of {len(value):,} characters exceeds the cap of {limits.max_scalar_chars:,}",
        )
    if ev.style is not None and ev.style != "":  # quoted or block scalar: always a string
        return value
    # types-PyYAML leaves Resolver.resolve unannotated; it returns the tag string.
    tag: str = _resolver.resolve(yaml.ScalarNode, value, (True, False))  # type: ignore[no-untyped-call]
    if tag.endswith(":null"):
        return None
    if tag.endswith(":bool"):
        if value.lower() in _AMBIGUOUS_BOOL:
            raise _fail(
                path,
                ev.start_mark,
                "yaml-ambiguous",
                f"'{value}' is a boolean in YAML 1.1; write true/false, or quote it "
                f"to mean the string",
            )
        return value.lower() == "true"
    if tag.endswith(":int"):
        text = value.replace("_", "")
        if ":" in text:
            raise _fail(
                path,
                ev.start_mark,
                "yaml-ambiguous",
                f"'{value}' is a base-60 number in YAML 1.1; quote it if it is text",
            )
        sign = -1 if text.startswith("-") else 1
        body = text.lstrip("+-")
        if body.startswith("0b"):
            return sign * int(body[2:], 2)
        if body.startswith("0x"):
            return sign * int(body[2:], 16)
        if body.startswith("0o"):
            return sign * int(body[2:], 8)
        if len(body) > 1 and body.startswith("0"):
            raise _fail(
                path,
                ev.start_mark,
                "yaml-ambiguous",
                f"'{value}' is an octal number in YAML 1.1; drop the leading 0 or quote it",
            )
        if not _INT_DEC.match(text):  # pragma: no cover - resolver and regex agree
            return value
        return int(text)
    if tag.endswith(":float"):
        text = value.replace("_", "")
        if ":" in text:
            raise _fail(
                path,
                ev.start_mark,
                "yaml-ambiguous",
                f"'{value}' is a base-60 number in YAML 1.1; quote it if it is text",
            )
        if _FLOAT_SPECIAL.match(text):
            raise _fail(path, ev.start_mark, "yaml-non-finite", f"'{value}' is not a finite number")
        number = float(text)
        if not math.isfinite(number):
            raise _fail(
                path, ev.start_mark, "yaml-non-finite", f"'{value}' overflows to an infinite number"
            )
        return number
    if _NUMBER_LIKE.match(value):
        try:
            number = float(value.replace("_", ""))
        except ValueError:  # pragma: no cover - the pattern only admits float syntax
            return value
        if not math.isfinite(number):
            raise _fail(path, ev.start_mark, "yaml-non-finite", f"'{value}' is not a finite number")
        raise _fail(
            path,
            ev.start_mark,
            "yaml-ambiguous",
            f"'{value}' looks like a number but YAML 1.1 reads it as text; write "
            f"{_yaml11_float(value)} for the number, or quote it for the text",
        )
    # timestamps and anything else implicit stay the text that was written
    return value


def _yaml11_float(value: str) -> str:
    """Spell a number the way YAML 1.1 reads it as one (a dot, a signed exponent)."""
    text = repr(float(value.replace("_", "")))
    mantissa, _, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    if exponent and exponent[0] not in "+-":
        exponent = "+" + exponent
    return f"{mantissa}e{exponent}" if exponent else mantissa


SKIPPED = "; no other check ran on this file"
"""Said after every refusal of the door: a file that is not read hides its other problems."""


def _skipped(exc: InputError) -> InputError:
    return InputError(
        [
            Diagnostic(d.path, d.line, d.column, d.rule, d.message + SKIPPED, d.severity)
            for d in exc.diagnostics
        ]
    )


def load_text(
    text: str | bytes,
    path: str = "<string>",
    limits: Limits = DEFAULT_LIMITS,
    *,
    expect_mapping: bool = True,
) -> Document:
    """Read one YAML document from text, refusing hostile input with a located error.

    Every refusal's message ends in :data:`SKIPPED`.

    Args:
        text: the document, as text or UTF-8 bytes.
        path: the name diagnostics carry.
        limits: caps on size, depth, node count and scalar length.
        expect_mapping: refuse a document whose top level is not a mapping.

    Returns:
        The plain data and the positions of its values.

    Raises:
        InputError: with exactly one diagnostic, for the first problem found.
    """
    try:
        return _load_text(text, path, limits, expect_mapping)
    except InputError as exc:
        raise _skipped(exc) from None


def _load_text(text: str | bytes, path: str, limits: Limits, expect_mapping: bool) -> Document:
    if isinstance(text, bytes):
        if len(text) > limits.max_bytes:
            raise _too_large(path, len(text), limits)
        try:
            text = text.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise InputError(
                [Diagnostic(path, 1, 1, "yaml-encoding", f"not UTF-8 text (byte {exc.start})")]
            ) from None
    elif len(text.encode("utf-8", "surrogatepass")) > limits.max_bytes:
        raise _too_large(path, len(text.encode("utf-8", "surrogatepass")), limits)
    if not text.strip():
        raise InputError([Diagnostic(path, 1, 1, "yaml-empty", "the file is empty")])
    try:
        return _build(text, path, limits, expect_mapping)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "malformed YAML"
        if mark is not None and 0 <= mark.index < len(text) and text[mark.index] == "\t":
            problem = "found a tab character"
        if "nesting depth" in problem:
            # libyaml's scanner reads ahead and hits its own depth limit (1000) before the
            # parser hands over the event that would trip our cap: same refusal, same rule.
            raise _fail(
                path, mark, "yaml-too-deep", f"nesting deeper than {limits.max_depth} levels"
            ) from None
        words = syntax_words(f"{problem} ({exc.context or ''})", text, mark)
        raise _fail(path, mark, "yaml-syntax", words) from None
    except yaml.YAMLError as exc:
        raise InputError(
            [Diagnostic(path, 1, 1, "yaml-syntax", syntax_words(str(exc), text, None))]
        ) from None
    except RecursionError:  # pragma: no cover - the depth cap fires first
        raise InputError([Diagnostic(path, 1, 1, "yaml-too-deep", "nesting too deep")]) from None


# The parser's problems, said in plain words (libyaml's phrasing, then PyYAML's).
_SYNTAX_WORDS: tuple[tuple[str, str], ...] = (
    ("tab character", "tab characters are not allowed for indentation in YAML; use spaces"),
    ("expected ',' or ']'", "a '[' list is not closed: a ',' or ']' is missing"),
    ("expected ',' or '}'", "a '{' mapping is not closed: a ',' or '}' is missing"),
    (
        "mapping values are not allowed",
        "a ':' where no new key can start: a value cannot hold 'key: value' on the same "
        "line, nor be followed by a more indented key; fix the indentation or quote the text",
    ),
    ("end of stream", "the file ends inside a quoted string or an open bracket"),
    ("expected '-' indicator", "a list entry ('- ...') is expected at this indentation"),
    ("expected key", "a 'key: value' line is expected here; check the indentation"),
    (
        "expected <document start>",
        "unexpected text after the data ended; check the indentation and the brackets",
    ),
    ("expected <block end>", "unexpected text at this indentation; check the indentation"),
    ("could not find expected ':'", "a key without its ':' (write 'key: value')"),
    ("expected ':'", "a key without its ':' (write 'key: value')"),
    (
        "escape",
        "an unknown escape sequence in a double-quoted string; write '\\\\' for a "
        "backslash, or use single quotes",
    ),
    ("duplicate %yaml", "the %YAML directive is given twice"),
    ("directive", "a '%' directive YAML does not know, or in the wrong place"),
    ("unacceptable character", "a control character, which YAML text cannot hold"),
    ("special characters are not allowed", "a control character, which YAML text cannot hold"),
    ("anchor", "a malformed anchor or alias ('&' or '*' must be followed by a name)"),
    ("alias", "a malformed anchor or alias ('&' or '*' must be followed by a name)"),
    ("tag", "a malformed tag ('!')"),
    ("simple key", "a key longer than 1024 characters or spread over lines"),
    ("block scalar", "a malformed '|' or '>' text block header"),
    ("indentation", "wrong indentation"),
)


def syntax_words(problem: str, text: str, mark: Any) -> str:
    """Say a parser problem in plain words (never the library's phrasing)."""
    low = problem.lower()
    if "cannot start any token" in low:
        ch = text[mark.index] if mark is not None and 0 <= mark.index < len(text) else "?"
        return (
            f"not valid YAML: '{ch}' cannot start a value (YAML reserves it); put the "
            f"value in quotes"
        )
    for needle, words in _SYNTAX_WORDS:
        if needle in low:
            return f"not valid YAML: {words}"
    return "not valid YAML: the text cannot be read as YAML here"


def _too_large(path: str, size: int, limits: Limits) -> InputError:
    return InputError(
        [
            Diagnostic(
                path,
                1,
                1,
                "yaml-too-large",
                f"file of {size:,} bytes exceeds the cap of {limits.max_bytes:,} bytes",
            )
        ]
    )


def load_file(
    path: str | Path, limits: Limits = DEFAULT_LIMITS, *, expect_mapping: bool = True
) -> Document:
    """Read one YAML file through :func:`load_text`, never more than the byte cap."""
    try:
        return _load_file(path, limits, expect_mapping)
    except InputError as exc:
        raise _skipped(exc) from None


def _load_file(path: str | Path, limits: Limits, expect_mapping: bool) -> Document:
    name = str(path)
    try:
        # Regular files only, opened non-blocking: a FIFO or /dev/zero is refused at once.
        raw = read_regular(path, limits.max_bytes)
    except FileDoorError as exc:
        rule = "yaml-too-large" if exc.reason == "too-large" else "file-unreadable"
        raise InputError([Diagnostic(name, 1, 1, rule, exc.message)]) from None
    return _load_text(raw, name, limits, expect_mapping)


def _build(text: str, path: str, limits: Limits, expect_mapping: bool) -> Document:
    doc = Document(path=path, data=None)
    # Each frame: [container, loc, pending_key, key_mark, seen_keys]
    stack: list[list[Any]] = []
    nodes = 0
    documents = 0
    root: Any = None
    root_set = False

    def attach(value: Any, mark: Any) -> None:
        nonlocal root, root_set
        pos = (mark.line + 1, mark.column + 1)
        if not stack:
            root, root_set = value, True
            doc.positions[()] = pos
            return
        frame = stack[-1]
        container, loc = frame[0], frame[1]
        if isinstance(container, list):
            child_loc = (*loc, len(container))
            container.append(value)
            doc.positions[child_loc] = pos
            if isinstance(value, dict | list):
                return_loc[id(value)] = child_loc
            return
        if frame[2] is _NO_KEY:  # this scalar is a key
            if not isinstance(value, str):
                raise _fail(
                    path, mark, "yaml-key-type", f"mapping keys must be strings, got {value!r}"
                )
            if value in frame[4]:
                raise _fail(
                    path,
                    mark,
                    "yaml-duplicate-key",
                    f"duplicate key '{value}' (first at line {frame[4][value]})",
                )
            frame[4][value] = mark.line + 1
            frame[2] = value
            doc.key_positions[(*loc, value)] = pos
            return
        key = frame[2]
        child_loc = (*loc, key)
        container[key] = value
        doc.positions[child_loc] = pos
        frame[2] = _NO_KEY
        if isinstance(value, dict | list):
            return_loc[id(value)] = child_loc

    return_loc: dict[int, Loc] = {}

    def open_container(container: dict[str, Any] | list[Any], ev: Any) -> None:
        if stack and isinstance(stack[-1][0], dict) and stack[-1][2] is _NO_KEY:
            raise _fail(
                path,
                ev.start_mark,
                "yaml-key-type",
                "mapping keys must be strings, not a nested mapping or list",
            )
        if len(stack) >= limits.max_depth:
            raise _fail(
                path,
                ev.start_mark,
                "yaml-too-deep",
                f"nesting deeper than {limits.max_depth} levels",
            )
        attach(container, ev.start_mark)
        loc = return_loc.get(id(container), ()) if stack else ()
        stack.append([container, loc, _NO_KEY, None, {}])

    # Plain scalars repeat (keys, mnemonics, enum values): resolve each text once.
    plain: dict[str, Any] = {}
    for ev in yaml.parse(text, Loader=_Loader):
        kind = type(ev)  # exact event classes: one dict-free branch per kind, no isinstance
        if kind is _ScalarEvent or kind is _MappingStart or kind is _SequenceStart:
            # The exact-class tests do not narrow `ev` for mypy; cast only informs the checker.
            node = cast("yaml.ScalarEvent | yaml.CollectionStartEvent", ev)
            if node.anchor is not None:
                raise _fail(
                    path,
                    ev.start_mark,
                    "yaml-alias",
                    f"anchor '&{node.anchor}': anchors and aliases are not allowed",
                )
            nodes += 1
            if nodes > limits.max_nodes:
                raise _fail(
                    path,
                    ev.start_mark,
                    "yaml-too-many-nodes",
                    f"more than {limits.max_nodes:,} nodes",
                )
            if node.tag is not None:
                raise _fail(
                    path,
                    ev.start_mark,
                    "yaml-tag",
                    f"explicit tag '{node.tag}': YAML tags are not allowed",
                )
            if kind is _ScalarEvent:
                sev = cast("yaml.ScalarEvent", ev)
                is_plain = not sev.style
                if (
                    is_plain
                    and sev.value == "<<"
                    and stack
                    and type(stack[-1][0]) is dict
                    and stack[-1][2] is _NO_KEY
                ):
                    raise _fail(
                        path, ev.start_mark, "yaml-merge-key", "merge keys ('<<') are not allowed"
                    )
                if is_plain and sev.value in plain:
                    value = plain[sev.value]
                else:
                    value = _scalar(path, sev, limits)
                    if is_plain:
                        plain[sev.value] = value
                attach(value, ev.start_mark)
            elif kind is _MappingStart:
                open_container({}, ev)
            else:
                open_container([], ev)
        elif kind is _MappingEnd or kind is _SequenceEnd:
            stack.pop()
        elif kind is yaml.AliasEvent:
            raise _fail(
                path,
                ev.start_mark,
                "yaml-alias",
                f"alias '*{cast(yaml.AliasEvent, ev).anchor}': anchors and aliases are not allowed",
            )
        elif kind is yaml.DocumentStartEvent:
            documents += 1
            if documents > 1:
                raise _fail(
                    path,
                    ev.start_mark,
                    "yaml-multi-document",
                    "more than one YAML document in the file",
                )
    if not root_set or root is None:
        raise InputError([Diagnostic(path, 1, 1, "yaml-empty", "the file holds no data")])
    if expect_mapping and not isinstance(root, dict):
        found = "a list" if isinstance(root, list) else f"a {type(root).__name__}"
        raise InputError(
            [
                Diagnostic(
                    path,
                    *doc.positions.get((), (1, 1)),
                    "yaml-not-mapping",
                    f"the top level must be a mapping, not {found}",
                )
            ]
        )
    doc.data = root
    return doc


_ScalarEvent = yaml.ScalarEvent
_MappingStart = yaml.MappingStartEvent
_SequenceStart = yaml.SequenceStartEvent
_MappingEnd = yaml.MappingEndEvent
_SequenceEnd = yaml.SequenceEndEvent


class _NoKey:
    __slots__ = ()

    def __repr__(self) -> str:
        return "<no key>"


_NO_KEY = _NoKey()
