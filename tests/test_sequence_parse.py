"""Type rules of the sequence checker: every problem reported, each at its line and column."""

from __future__ import annotations

import pytest

from rstar_exec.dictionary import load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import check_document, parse_sequence
from rstar_exec.sequence.parse import did_you_mean
from rstar_exec.yamlio import load_text

HEAD = "sequence: t\nsol: 5\ndictionary: {name: robosimian, version: 1}\n"


@pytest.fixture(scope="module")
def d():
    return load_dictionary()


def _diags(text: str, d):
    return check_document(load_text(text, "s.yaml"), d, load_graph()).diagnostics


def test_every_problem_is_reported_with_its_position(d) -> None:
    text = (
        HEAD
        + """commands:
  - cmd: TRAVRSE
  - cmd: TRAVERSE
    args: {distance_m: 300.0, mode: drive, speed: 1}
  - cmd: WAIT
    args: {duration_s: false}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: WALK}
  - cmd: FAULT_PROTECTION
    args: {enabled: false}
"""
    )
    got = [(x.line, x.column, x.rule) for x in _diags(text, d)]
    assert got == [
        (5, 10, "unknown-command"),  # 'TRAVRSE' value
        (7, 24, "out-of-range"),  # 300.0
        (7, 37, "not-in-enum"),  # drive
        (7, 44, "unknown-argument"),  # the key 'speed'
        (9, 24, "argument-type"),  # false
        (11, 11, "missing-argument"),  # the args mapping of SET_DISTANCE_GOAL
        (12, 10, "hazard-unacknowledged"),
    ]


def test_messages_help(d) -> None:
    text = (
        HEAD
        + """commands:
  - {cmd: traverse, args: {distance_m: 1.0, mode: DRIVE}}
  - {cmd: TRAVERSE, args: {distance: 1.0, mode: DRVE}}
  - {cmd: GOTO_POSTURE, args: {posture: 3}}
"""
    )
    msgs = {x.rule: x.message for x in _diags(text, d)}
    assert msgs["unknown-command"] == "unknown command 'traverse'; did you mean 'TRAVERSE'?"
    assert "did you mean 'distance_m'?" in msgs["unknown-argument"]
    assert "did you mean 'DRIVE'?" in msgs["not-in-enum"]
    # a number where a name belongs is a type error, not a wrong name
    assert msgs["argument-type"].startswith("GOTO_POSTURE.posture = 3 (int)")


def test_header_rules(d) -> None:
    text = """sequence: Not_A_Name
sol: 1.5
dictionary: {name: robosimian, version: 1, hash: abc}
budgets: {energy_j: -4.0}
comands: []
"""
    got = sorted((x.rule, x.line) for x in _diags(text, d))
    assert got == [
        ("field-invalid", 1),
        ("field-invalid", 2),
        ("field-invalid", 4),
        ("missing-field", 1),
        ("unknown-field", 3),
        ("unknown-field", 5),
    ]
    unknown = [x for x in _diags(text, d) if x.line == 5][0]
    assert "did you mean 'commands'?" in unknown.message


def test_entry_shapes(d) -> None:
    text = (
        HEAD
        + """commands:
  - STOP
  - {args: {}}
  - {cmd: TRAVERSE, args: [1.0, DRIVE]}
  - {cmd: STOP, note: hi}
  - {cmd: STOP, ack_hazard: "not hazardous at all"}
  - {cmd: FAULT_PROTECTION, args: {enabled: true}, ack_hazard: ok}
"""
    )
    got = [(x.line, x.rule) for x in _diags(text, d)]
    assert got == [
        (5, "command-shape"),
        (6, "missing-field"),
        (7, "command-shape"),
        (8, "unknown-field"),
        (9, "unknown-field"),
        (10, "hazard-unacknowledged"),
    ]


def test_int_bounds_and_strings(d) -> None:
    text = (
        HEAD
        + """commands:
  - {cmd: DOWNLINK, args: {priority: 10}}
  - {cmd: DOWNLINK, args: {priority: 2.0}}
  - {cmd: DOWNLINK, args: {label: "%s"}}
  - {cmd: DOWNLINK, args: {label: 12}}
"""
        % ("x" * 81)
    )
    assert [(x.line, x.rule) for x in _diags(text, d)] == [
        (5, "out-of-range"),
        (6, "argument-type"),
        (7, "out-of-range"),
        (8, "argument-type"),
    ]


def test_too_many_commands(d) -> None:
    consts = d.constants.model_copy(update={"max_sequence_commands": 3})
    small = d.model_copy(update={"constants": consts})
    text = HEAD + "commands:\n" + "  - cmd: STOP\n" * 4
    seq, diags = parse_sequence(load_text(text, "s.yaml"), small)
    assert seq is None and [(x.rule, x.line) for x in diags] == [("too-many-commands", 5)]


def test_pin(d) -> None:
    text = (
        "sequence: t\nsol: 1\ndictionary: {name: other, version: 2, sha256: '"
        + "a" * 64
        + "'}\ncommands:\n  - cmd: STOP\n"
    )
    got = [(x.rule, x.column) for x in _diags(text, d)]
    assert got == [("dictionary-pin", 20), ("dictionary-pin", 36), ("dictionary-pin", 47)]
    good = (
        text.replace("other", "robosimian")
        .replace("version: 2", "version: 1")
        .replace("a" * 64, d.sha256)
    )
    assert _diags(good, d) == ()


def test_did_you_mean() -> None:
    assert did_you_mean("WIAT", ["WAIT", "STOP"]) == "; did you mean 'WAIT'?"
    assert did_you_mean("wait", ["WAIT", "STOP"]) == "; did you mean 'WAIT'?"
    assert did_you_mean("XYZZY", ["WAIT", "STOP"]) == ""
