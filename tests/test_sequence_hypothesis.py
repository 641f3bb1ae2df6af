"""Property tests: valid sequences pass; each mutation fails with exactly its rule.

Random valid sequences from the dictionary pass; each mutation fails with exactly the
rule it breaks, at the mutated command.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.dictionary import ArgDef, load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import check_document
from rstar_exec.yamlio import load_text

DICT = load_dictionary()
GRAPH = load_graph()
NAMES = sorted(DICT.commands)
PLAIN_TEXT = st.text(st.characters(codec="ascii", categories=("L", "N", "Zs")), max_size=80)


def value_of(arg: ArgDef) -> st.SearchStrategy[Any]:
    """A valid value of one argument."""
    if arg.type == "float":
        return st.floats(arg.min, arg.max, allow_nan=False, allow_infinity=False)
    if arg.type == "int":
        return st.integers(int(arg.min), int(arg.max))
    if arg.type == "bool":
        return st.booleans()
    if arg.type == "enum":
        return st.sampled_from(arg.values)
    return PLAIN_TEXT.map(lambda s: s[: arg.max_length])


@st.composite
def command(draw: st.DrawFn, name: str | None = None) -> dict[str, Any]:
    name = name or draw(st.sampled_from([n for n in NAMES if n != "STOP"]))
    if name == "SELECTOR_SET":
        # LEARNED needs a real model file (tests/test_selector_set.py); RSTAR takes none
        return {"cmd": name, "args": {"selector": "RSTAR"}}
    cmd = DICT.commands[name]
    args = {}
    for arg in cmd.args.values():
        if arg.required or draw(st.booleans()):
            args[arg.name] = draw(value_of(arg))
    entry: dict[str, Any] = {"cmd": name}
    if args or draw(st.booleans()):
        entry["args"] = args
    if cmd.hazardous:
        entry["ack_hazard"] = "checked on the ground: " + draw(PLAIN_TEXT)
    return entry


@st.composite
def sequence(draw: st.DrawFn) -> dict[str, Any]:
    commands = draw(st.lists(command(), min_size=1, max_size=12))
    if draw(st.booleans()):
        commands.append({"cmd": "STOP"})
    return {
        "sequence": "gen",
        "sol": draw(st.integers(0, 100_000)),
        "dictionary": {"name": DICT.name, "version": DICT.version},
        # budgets at the cap: only the type and posture rules are under test here
        "budgets": {"energy_j": 1e9, "duration_s": 1e9},
        "commands": commands,
    }


def dump(data: dict[str, Any]) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=False)


def check(data: dict[str, Any]):
    return check_document(load_text(dump(data), "gen.yaml"), DICT, GRAPH)


@settings(max_examples=150)
@given(sequence())
def test_valid_sequences_pass_and_round_trip(data: dict[str, Any]) -> None:
    result = check(data)
    assert result.diagnostics == ()
    plan = result.plan
    assert [c.name for c in plan.commands] == [c["cmd"] for c in data["commands"]]
    for got, sent in zip(plan.commands, data["commands"], strict=True):
        for key, value in sent.get("args", {}).items():
            assert got.args[key] == value
        assert set(got.args) == set(DICT.commands[got.name].args)


def _numeric(entry: dict[str, Any]) -> list[ArgDef]:
    return [
        a
        for a in DICT.commands[entry["cmd"]].args.values()
        if a.type in ("int", "float") and a.name in entry.get("args", {})
    ]


MUTATIONS = [
    "unknown-command",
    "out-of-range",
    "argument-type",
    "not-in-enum",
    "missing-argument",
    "unknown-argument",
]


@st.composite
def mutated(draw: st.DrawFn) -> tuple[dict[str, Any], int, str]:
    """A valid sequence with one command broken in one way, and the rule it breaks."""
    data = draw(sequence())
    rule = draw(st.sampled_from(MUTATIONS))
    # pick (or insert) a command the mutation applies to
    fits = {
        "unknown-command": lambda e: True,
        "out-of-range": lambda e: bool(_numeric(e)),
        "argument-type": lambda e: bool(e.get("args")),
        "not-in-enum": lambda e: any(
            DICT.commands[e["cmd"]].args[k].type == "enum" for k in e.get("args", {})
        ),
        "missing-argument": lambda e: any(
            a.required for a in DICT.commands[e["cmd"]].args.values()
        ),
        "unknown-argument": lambda e: e["cmd"] != "STOP",
    }[rule]
    candidates = [i for i, e in enumerate(data["commands"]) if fits(e)]
    if not candidates:
        data["commands"].insert(0, draw(command("TRAVERSE")))
        candidates = [0]
    i = draw(st.sampled_from(candidates))
    entry = data["commands"][i]
    args = entry.setdefault("args", {})
    cmd = DICT.commands[entry["cmd"]]
    if rule == "unknown-command":
        entry["cmd"] = draw(
            st.from_regex(r"\A[A-Z][A-Z_]{2,15}\Z").filter(lambda n: n not in DICT.commands)
        )
    elif rule == "out-of-range":
        arg = draw(st.sampled_from(_numeric(entry)))
        if draw(st.booleans()):
            args[arg.name] = (
                int(arg.max) + draw(st.integers(1, 10**6))
                if arg.type == "int"
                else arg.max + draw(st.floats(1e-3, 1e6))
            )
        else:
            args[arg.name] = (
                int(arg.min) - draw(st.integers(1, 10**6))
                if arg.type == "int"
                else arg.min - draw(st.floats(1e-3, 1e6))
            )
    elif rule == "argument-type":
        name = draw(st.sampled_from(sorted(args)))
        kind = cmd.args[name].type
        wrong = {
            "float": st.sampled_from([True, False, "1.0", [1.0], {"v": 1}]),
            "int": st.sampled_from([True, 1.5, "3", [3]]),
            "bool": st.sampled_from([1, 0, "true", 1.0]),
            "enum": st.sampled_from([1, 2.5, True, ["DRIVE"]]),
            "string": st.sampled_from([1, 2.5, False, ["a"]]),
        }[kind]
        args[name] = draw(wrong)
    elif rule == "not-in-enum":
        name = draw(st.sampled_from([k for k in args if cmd.args[k].type == "enum"]))
        args[name] = draw(
            st.from_regex(r"\A[A-Z]{1,12}\Z").filter(lambda v: v not in cmd.args[name].values)
        )
    elif rule == "missing-argument":
        name = draw(st.sampled_from([a.name for a in cmd.args.values() if a.required]))
        args.pop(name, None)
    else:
        extra = draw(st.from_regex(r"\A[a-z]{1,12}\Z").filter(lambda n: n not in cmd.args))
        args[extra] = draw(st.one_of(st.integers(0, 9), st.booleans()))
    return data, i, rule


@settings(max_examples=300)
@given(mutated())
def test_each_mutation_fails_with_its_rule(case: tuple[dict[str, Any], int, str]) -> None:
    data, index, rule = case
    result = check(data)
    assert result.plan is None
    assert {d.rule for d in result.diagnostics} == {rule}
    # located at the mutated command: between its '- cmd' line and the next command's
    doc = load_text(dump(data), "gen.yaml")
    first = doc.locate(("commands", index))[0]
    nxt = doc.locate(("commands", index + 1))[0] if index + 1 < len(data["commands"]) else math.inf
    assert all(first <= d.line < nxt for d in result.diagnostics)


@pytest.mark.parametrize("name", NAMES)
def test_every_command_rejects_an_unknown_argument(name: str) -> None:
    # meta-test over the dictionary (python-control's kwargs_test idea)
    entry: dict[str, Any] = {"cmd": name, "args": {"not_an_arg": 1}}
    if DICT.commands[name].hazardous:
        entry["ack_hazard"] = "reviewed and safe today"
    for arg in DICT.commands[name].args.values():
        if arg.required:
            entry["args"][arg.name] = {
                "float": arg.min,
                "int": int(arg.min or 0),
                "bool": True,
                "enum": arg.values[0] if arg.values else "",
                "string": "",
            }[arg.type]
    data = {
        "sequence": "m",
        "sol": 1,
        "dictionary": {"name": "robosimian", "version": 1},
        "commands": [entry],
    }
    assert [d.rule for d in check(data).diagnostics] == ["unknown-argument"]


MOVES = st.one_of(
    st.builds(
        lambda p: {"cmd": "GOTO_POSTURE", "args": {"posture": p}}, st.sampled_from(DICT.postures)
    ),
    st.builds(
        lambda m, k: {"cmd": "TRAVERSE", "args": {"distance_m": round(0.1 * k, 1), "mode": m}},
        st.sampled_from(DICT.modes),
        st.integers(1, 30),
    ),
    st.builds(lambda t: {"cmd": "WAIT", "args": {"duration_s": float(t)}}, st.integers(0, 600)),
    # builds, not just: a shared dict would be dumped as a YAML alias (refused, rightly)
    st.builds(lambda: {"cmd": "IMU_CALIBRATE", "args": {"duration_s": 10.0}}),
)


def _plan(commands: list[dict[str, Any]], start: str | None = None):
    data = {
        "sequence": "add",
        "sol": 1,
        "dictionary": {"name": "robosimian", "version": 1},
        "budgets": {"energy_j": 1e9, "duration_s": 1e9},
        "commands": commands,
    }
    if start is not None:
        data["start_posture"] = start
    result = check(data)
    assert result.diagnostics == ()
    return result.plan


@settings(max_examples=100)
@given(st.lists(MOVES, min_size=1, max_size=8), st.lists(MOVES, min_size=1, max_size=8))
def test_estimate_is_additive_over_concatenation(a: list, b: list) -> None:
    # est(A + B) == est(A) + est(B started where A ends): the walk carries the posture
    whole, first = _plan(a + b), _plan(a)
    second = _plan(b, start=first.end_posture)
    assert whole.end_posture == second.end_posture
    assert whole.estimated_energy_j == pytest.approx(
        first.estimated_energy_j + second.estimated_energy_j
    )
    assert whole.estimated_duration_s == pytest.approx(
        first.estimated_duration_s + second.estimated_duration_s
    )


@settings(max_examples=50)
@given(st.lists(MOVES, min_size=1, max_size=8))
def test_budget_edge(commands: list) -> None:
    plan = _plan(commands)
    energy, duration = plan.estimated_energy_j, plan.estimated_duration_s
    data = {
        "sequence": "edge",
        "sol": 1,
        "dictionary": {"name": "robosimian", "version": 1},
        "budgets": {"energy_j": max(energy, 1e-3), "duration_s": max(duration, 1e-3)},
        "commands": commands,
    }
    assert check(data).ok  # a budget equal to the estimate is met
    if energy > 1e-3:
        data["budgets"]["energy_j"] = energy * (1 - 1e-9)
        assert {d.rule for d in check(data).diagnostics} == {"energy-budget"}


@settings(max_examples=100)
@given(sequence(), st.booleans(), st.booleans(), st.booleans())
def test_pin_reports_each_mismatched_part(data: dict, name: bool, version: bool, sha: bool) -> None:
    pin = data["dictionary"]
    if name:
        pin["name"] = "other"
    if version:
        pin["version"] = DICT.version + 1
    pin["sha256"] = ("f" * 64) if sha else DICT.sha256
    rules = [d.rule for d in check(data).diagnostics]
    assert rules == ["dictionary-pin"] * (name + version + sha)


@settings(max_examples=100)
@given(sequence(), st.data())
def test_every_unacknowledged_hazard_is_reported(data: dict, draw: st.DataObject) -> None:
    stripped = 0
    for entry in data["commands"]:
        if "ack_hazard" in entry and draw.draw(st.booleans()):
            del entry["ack_hazard"]
            stripped += 1
    diags = check(data).diagnostics
    assert [d.rule for d in diags] == ["hazard-unacknowledged"] * stripped
