"""The YAML door: every refusal with its rule and position, scalar typing, positions."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.errors import InputError
from rstar_exec.yamlio import Limits, load_file, load_text


def refusal(text: str | bytes, **kw) -> tuple[str, int, int]:
    with pytest.raises(InputError) as exc:
        load_text(text, "f.yaml", **kw)
    (d,) = exc.value.diagnostics  # exactly one diagnostic, always
    return d.rule, d.line, d.column


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a: [1, 2\n", ("yaml-syntax", 2, 1)),
        ("", ("yaml-empty", 1, 1)),
        ("---\n", ("yaml-empty", 1, 1)),
        ("- 1\n", ("yaml-not-mapping", 1, 1)),
        ("a: !!str 3\n", ("yaml-tag", 1, 4)),
        ("a: !custom {x: 1}\n", ("yaml-tag", 1, 4)),
        ("a: &x 1\nb: *x\n", ("yaml-alias", 1, 4)),
        ("a: {<<: {b: 1}}\n", ("yaml-merge-key", 1, 5)),
        ("a: 1\nb: 2\na: 3\n", ("yaml-duplicate-key", 3, 1)),
        ("a: {b: 1, b: 2}\n", ("yaml-duplicate-key", 1, 11)),
        ("1: x\n", ("yaml-key-type", 1, 1)),
        ("~: x\n", ("yaml-key-type", 1, 1)),
        ("? [a]\n: x\n", ("yaml-key-type", 1, 3)),
        ("a: .nan\n", ("yaml-non-finite", 1, 4)),
        ("a: -.Inf\n", ("yaml-non-finite", 1, 4)),
        ("a: 1.0e+400\n", ("yaml-non-finite", 1, 4)),
        ("a: no\n", ("yaml-ambiguous", 1, 4)),
        ("a: On\n", ("yaml-ambiguous", 1, 4)),
        ("a: 1:30\n", ("yaml-ambiguous", 1, 4)),
        ("a: 017\n", ("yaml-ambiguous", 1, 4)),
        ("a: 2.5e3\n", ("yaml-ambiguous", 1, 4)),
        ("a: -.5\n", ("yaml-ambiguous", 1, 4)),
        ("a: 1e999\n", ("yaml-non-finite", 1, 4)),
        ("a: 1\n---\nb: 2\n", ("yaml-multi-document", 2, 1)),
        ("a: " + "[" * 33 + "]" * 33 + "\n", ("yaml-too-deep", 1, 35)),
        ("a: " + "[" * 2000 + "]" * 2000 + "\n", ("yaml-too-deep", 1, 1003)),
        ("a: '" + "x" * 4097 + "'\n", ("yaml-scalar-too-long", 1, 4)),
        (b"a: \xff\xfe\n", ("yaml-encoding", 1, 1)),
    ],
)
def test_refusals(text: str | bytes, expected: tuple[str, int, int]) -> None:
    assert refusal(text) == expected


def test_caps_are_configurable() -> None:
    small = Limits(max_bytes=100, max_depth=3, max_nodes=5, max_scalar_chars=4)
    assert refusal("a: " + "x" * 200, limits=small)[0] == "yaml-too-large"
    assert refusal(("a: " + "x" * 200).encode(), limits=small)[0] == "yaml-too-large"
    assert refusal("a: [[[1]]]\n", limits=small)[0] == "yaml-too-deep"
    assert refusal("a: [1, 2, 3, 4, 5]\n", limits=small)[0] == "yaml-too-many-nodes"
    assert refusal("a: hello\n", limits=small) == ("yaml-scalar-too-long", 1, 4)


def test_file_cap_reads_no_more_than_the_cap(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    big.write_bytes(b"a: '" + b"x" * (5 * 1024 * 1024) + b"'\n")
    with pytest.raises(InputError) as exc:
        load_file(big)
    assert exc.value.diagnostics[0].rule == "yaml-too-large"


def test_file_errors(tmp_path: Path) -> None:
    for path in (tmp_path, tmp_path / "missing.yaml"):
        with pytest.raises(InputError) as exc:
            load_file(path)
        assert exc.value.diagnostics[0].rule == "file-unreadable"


@pytest.mark.parametrize(
    ("scalar", "value"),
    [
        ("12", 12),
        ("+12", 12),
        ("-0", 0),
        ("1_000", 1000),
        ("0x1F", 31),
        ("0b101", 5),
        ("1.5", 1.5),
        (".5", 0.5),
        ("3.", 3.0),
        ("6.02e+23", 6.02e23),
        ("1.0e-5", 1e-5),
        ("true", True),
        ("False", False),
        ("null", None),
        ("~", None),
        ("", None),
        ("'no'", "no"),
        ('"1:30"', "1:30"),
        ("'1.5e3'", "1.5e3"),
        ("2024-01-01", "2024-01-01"),
        ("DRIVE", "DRIVE"),
        ("e5", "e5"),
        ("|\n  block\n", "block\n"),
    ],
)
def test_scalar_typing(scalar: str, value: object) -> None:
    got = load_text(f"a: {scalar}\n").data["a"]
    assert got == value and type(got) is type(value)


def test_positions_and_locate() -> None:
    doc = load_text("top: 1\nlist:\n  - {x: 1, y: [a, b]}\n  - z\n", "p.yaml")
    assert doc.locate(("top",)) == (1, 6)
    assert doc.locate(("list", 0)) == (3, 5)
    assert doc.locate(("list", 0, "y", 1)) == (3, 19)
    assert doc.locate(("list", 1)) == (4, 5)
    # unknown segments (a pydantic union tag, an absent key) fall back to the nearest value
    assert doc.locate(("list", 0, "TRAVERSE", "y")) == (3, 15)
    assert doc.locate(("nope",)) == (1, 1)
    assert doc.locate_key(("list", 0, "y")) == (3, 12)
    d = doc.diagnostic(("list", 1), "r", "m")
    assert d.format() == "p.yaml:4:5: error[r]: m"


def test_bom_and_explicit_document_markers() -> None:
    assert load_text("\ufeffa: 1\n".encode()).data == {"a": 1}
    assert load_text("---\na: 1\n...\n").data == {"a": 1}


def test_non_mapping_allowed_when_asked() -> None:
    assert load_text("- 1\n- 2\n", expect_mapping=False).data == [1, 2]


# strings PyYAML dumps plain but the door refuses as number-like (1e5, -.5): quote-worthy
_NUMBER_LIKE = re.compile(r"^[-+]?(?=\.?[0-9])([0-9][0-9_]*)?(\.[0-9_]*)?([eE][-+]?[0-9]+)?$")
keys = st.text(
    st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), min_size=1, max_size=12
).filter(lambda s: not _NUMBER_LIKE.match(s.strip()))
leaves = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=False, allow_infinity=False),
    # NEL and the Unicode line/paragraph separators are line breaks to YAML: left out
    st.text(
        st.characters(
            codec="utf-8", exclude_categories=("Cs", "Zl", "Zp"), exclude_characters="\x85"
        ),
        max_size=40,
    ).filter(lambda s: not _NUMBER_LIKE.match(s.strip())),
)
data = st.recursive(
    leaves,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(keys, inner, max_size=4)),
    max_leaves=20,
)


@settings(max_examples=200)
@given(st.dictionaries(keys, data, min_size=1, max_size=5))
def test_round_trip_of_plain_data(value: dict) -> None:
    # what PyYAML's safe dumper writes, the door reads back identically (types included)
    text = yaml.safe_dump(value, allow_unicode=True, sort_keys=False)
    got = load_text(text).data
    assert got == value
    assert repr(got) == repr(value)  # same types, same key order
    assert got == yaml.safe_load(text)  # and the same as PyYAML's own safe reader
