"""The command dictionary: the shipped one, meta-tests over it, and bad dictionaries."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from rstar_exec.dictionary import (
    DEFAULT_DICTIONARY_PATH,
    canonical_json,
    load_dictionary,
    load_dictionary_text,
    sha256_of,
)
from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import EFFECTS

D = load_dictionary()
SHIPPED_TEXT = DEFAULT_DICTIONARY_PATH.read_text(encoding="utf-8")
MODES = ("DRIVE", "INCHWORM", "SCULL", "WALK")
EVENTS = (
    "SEQUENCE_STARTED CMD_DISPATCHED CMD_COMPLETED CMD_FAILED MODE_SWITCH LATCH_RELEASE "
    "RETURN_TO_REFERENCE LOWER_BOUND_UPDATE POSTURE_REACHED FAULT SAFE_STOP "
    "SEQUENCE_COMPLETE STATE_LOADED STATE_REFUSED RESUMED PARAMS_SET DOWNLINK"
).split()


def test_identity() -> None:
    assert (D.name, D.version) == ("robosimian", 1)
    assert len(D.sha256) == 64 and D.sha256 == sha256_of(D)
    assert load_dictionary() is D  # the shipped one is read once


def test_contract_commands() -> None:
    for name in (
        "TRAVERSE",
        "GOTO_POSTURE",
        "RSTAR_SET_PARAMS",
        "RSTAR_SET_LOWER_BOUND",
        "WAIT",
        "STOP",
        "DOWNLINK",
        "SET_ARTICULATION",
        "SET_CONTROLLER_GAINS",
        "SET_DISTANCE_GOAL",
    ):
        assert D.command(name).name == name
    assert D.modes == MODES
    assert set(D.command("TRAVERSE").args) == {"distance_m", "mode"}
    assert set(D.command("RSTAR_SET_PARAMS").args) == {"alpha", "delta", "lambda", "rho"}
    assert not any(a.required for a in D.command("RSTAR_SET_PARAMS").args.values())
    assert D.command("RSTAR_SET_LOWER_BOUND").args["value_j_per_m"].units == "J/m"
    with pytest.raises(KeyError):
        D.command("NOPE")


def test_every_numeric_argument_is_bounded_and_every_category_known() -> None:
    for cmd in D.commands.values():
        assert cmd.category in {"mobility", "posture", "rstar", "system", "manual"}
        for arg in cmd.args.values():
            if arg.type in ("int", "float"):
                assert arg.min is not None and arg.max is not None and arg.min <= arg.max
            if arg.type == "string":
                assert arg.max_length is not None


def test_every_mode_enum_is_the_same_list() -> None:
    for cmd in D.commands.values():
        if "mode" in cmd.args:
            assert cmd.args["mode"].values == MODES, cmd.name


def test_events_and_telemetry() -> None:
    assert set(EVENTS) <= set(D.events)
    assert len({e.id for e in D.events.values()}) == len(D.events)
    for ch in ("time_s", "odometer_m", "energy_j", "mode", "posture", "cost_j_per_m"):
        assert ch in D.telemetry
    for mode in MODES:
        assert f"q_{mode}" in D.telemetry and f"lb_{mode}" in D.telemetry
    ev = D.events["MODE_SWITCH"]
    assert ev.fields == ("from_mode", "to_mode", "odometer_m", "traverse_m")
    assert (
        ev.render(from_mode="DRIVE", to_mode="INCHWORM", odometer_m=1.23456, traverse_m=1.1)
        == "mode DRIVE -> INCHWORM at odometer 1.235 m (1.100 m into the command)"
    )


def test_constants() -> None:
    c = D.constants
    assert 0 < c.alpha <= 1 and c.delta > 0 and c.lam > 0 and 0 < c.rho < 1
    assert c.xi_min_m > 0 and c.sol_energy_budget_j > 0 and c.sol_duration_budget_s > 0
    with pytest.raises((AttributeError, TypeError, ValueError)):
        c.alpha = 0.5  # type: ignore[misc]  # frozen


def test_postures_and_modes_exist_in_the_shipped_graph() -> None:
    graph = load_graph()
    assert set(D.postures) == set(graph.postures)
    assert graph.modes == D.modes
    for cmd in D.commands.values():
        for pre in cmd.preconditions:
            assert pre.posture in graph.postures


def test_effects_dispatch_names_dictionary_commands() -> None:
    # closed dispatch: every key is a mnemonic of the shipped dictionary
    assert set(EFFECTS) <= set(D.commands)


def test_sha256_ignores_formatting_and_tracks_content() -> None:
    data = yaml.safe_load(SHIPPED_TEXT)
    reordered = {k: data[k] for k in reversed(list(data))}
    again = load_dictionary_text(yaml.safe_dump(reordered, sort_keys=True, width=200))
    assert again.sha256 == D.sha256
    data["commands"]["TRAVERSE"]["args"]["distance_m"]["max"] = 99.0
    changed = load_dictionary_text(yaml.safe_dump(data))
    assert changed.sha256 != D.sha256
    assert canonical_json(D) == canonical_json(again)
    assert '"sha256"' not in canonical_json(D)


def _edit(old: str, new: str) -> str:
    assert old in SHIPPED_TEXT
    return SHIPPED_TEXT.replace(old, new, 1)


def _line_of(text: str, needle: str, nth: int = 1) -> int:
    count = 0
    for i, line in enumerate(text.splitlines(), 1):
        if needle in line:
            count += 1
            if count == nth:
                return i
    raise AssertionError(needle)


@pytest.mark.parametrize(
    ("old", "new", "rule", "needle", "message"),
    [
        (
            "opcode: 0x0502",
            "opcode: 0x0501",
            "dictionary-duplicate",
            "opcode: 0x0501",
            "opcode 0x0501 used by both SET_DISTANCE_GOAL and SET_ARTICULATION",
        ),
        (
            "kp: {type: float, min: 0.0, max: 2000.0",
            "kp: {type: float, min: 0.0",
            "dictionary-schema",
            "kp: {type: float",
            "needs both min and max",
        ),
        (
            "{type: int, min: 1, max: 9, required: false, default: 5}",
            "{type: int, min: 1, max: 9, required: false, default: 50}",
            "dictionary-schema",
            "priority:",
            "default 50 is not a valid int",
        ),
        (
            "enabled: {type: bool}",
            "enabled: {type: bool, min: 0, max: 1}",
            "dictionary-schema",
            "enabled: {type: bool",
            "cannot have min/max",
        ),
        (
            "category: mobility",
            "category: flying",
            "dictionary-schema",
            "category: flying",
            "is not one of mobility, posture",
        ),
        (
            "hazard_reason: discards",
            "hazard_note: discards",
            "dictionary-schema",
            "hazard_note",
            "unknown field",
        ),
        (
            "label: {type: string, max_length: 80,",
            "label: {type: string,",
            "dictionary-schema",
            "label: {type: string",
            "needs max_length",
        ),
        (
            "RESUMED:             {id: 0x0042",
            "RESUMED:             {id: 0x0041",
            "dictionary-duplicate",
            "id: 0x0041",
            "id 0x0041 used by both",
        ),
        (
            'format: "posture {posture} reached"',
            'format: "posture {posture.__class__} reached"',
            "dictionary-schema",
            "posture {posture.__class__}",
            "must be a plain name",
        ),
        ("  rho: 0.05 ", "  rho: 1.5 ", "dictionary-schema", "rho: 1.5", "less than 1"),
    ],
)
def test_bad_dictionary_is_located(
    old: str, new: str, rule: str, needle: str, message: str
) -> None:
    text = _edit(old, new)
    with pytest.raises(InputError) as exc:
        load_dictionary_text(text, "d.yaml")
    diags = exc.value.diagnostics
    assert [d.rule for d in diags] == [rule]
    nth = 2 if rule == "dictionary-duplicate" else 1
    assert diags[0].line == _line_of(text, needle, nth)
    assert message in diags[0].message


def test_every_problem_of_a_dictionary_is_reported() -> None:
    text = _edit("opcode: 0x0101", "opcode: -1")
    text = text.replace("kd: {type: float, min: 0.0, max: 200.0", "kd: {type: float", 1)
    text = text.replace("version: 1", "version: 0", 1)
    with pytest.raises(InputError) as exc:
        load_dictionary_text(text, "d.yaml")
    assert len(exc.value.diagnostics) == 3


def test_duplicate_command_is_a_duplicate_key(tmp_path: Path) -> None:
    text = SHIPPED_TEXT.replace("  STOP:\n", "  WAIT:\n", 1)
    path = tmp_path / "d.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as exc:
        load_dictionary(path)
    assert [d.rule for d in exc.value.diagnostics] == ["yaml-duplicate-key"]


def test_sha256_cannot_be_written() -> None:
    with pytest.raises(InputError) as exc:
        load_dictionary_text(SHIPPED_TEXT + "sha256: deadbeef\n")
    assert "computed" in exc.value.diagnostics[0].message


def test_one_precondition_posture_at_most() -> None:
    text = _edit(
        "      - {posture: STOWED, description: the body must rest still on the sled}",
        "      - {posture: STOWED}\n      - {posture: CROUCH}",
    )
    with pytest.raises(InputError) as exc:
        load_dictionary_text(text, "d.yaml")
    (d,) = exc.value.diagnostics
    assert d.rule == "dictionary-schema" and "preconditions" in d.message
    assert d.line == _line_of(text, "- {posture: STOWED}")
