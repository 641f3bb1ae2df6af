"""The exported JSON Schemas checked with a real validator (jsonschema, draft 2020-12).

Every shipped sequence and the shipped dictionary pass; every bad sequence the schema can
express fails with a message that names the real problem; the rest are listed with why
only ``rstar validate`` can catch them.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from jsonschema import Draft202012Validator
from jsonschema.exceptions import best_match

from rstar_exec.dictionary import load_dictionary
from rstar_exec.dictionary.loader import DEFAULT_DICTIONARY_PATH, load_dictionary_text
from rstar_exec.dictionary.schema import dictionary_schema, sequence_schema
from rstar_exec.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
BAD = ROOT / "tests" / "bad_sequences"
D = load_dictionary()
SEQ = sequence_schema(D)
DICT = dictionary_schema()
LISTING = dictionary_schema(listing=True)
ALL = {"sequence": SEQ, "dictionary": DICT, "dictionary-listing": LISTING}

# Bad files the schema can express: what a validator's first message must say
# (json_path: message, as check-jsonschema prints it).
EXPRESSIBLE = {
    "argument-type": "$.commands[0].args.distance_m: True is not of type 'number'",
    "command-shape": "$.commands[0]: 'TRAVERSE 1.0 DRIVE' is not of type 'object'",
    "dictionary-pin": "$.dictionary.version: 1 was expected",
    "field-invalid": "$.sol: -3 is less than the minimum of 0",
    "hazard-unacknowledged": "$.commands[0]: 'ack_hazard' is a required property",
    "missing-argument": "$.commands[0].args: 'mode' is a required property",
    "missing-field": "$: 'sol' is a required property",
    "not-in-enum": "$.commands[0].args.mode: 'FLY' is not one of",
    "out-of-range": "$.commands[0].args.distance_m: 250.0 is greater than the maximum of 100.0",
    "unknown-argument": "$.commands[0].args: Additional properties are not allowed ('speed'",
    "unknown-command": "$.commands[0].cmd: 'TRAVRSE' is not one of ['TRAVERSE'",
    "unknown-field": "$: Additional properties are not allowed ('comands_note'",
}
# Bad files a JSON Schema cannot express; they pass it, and only `rstar validate` refuses them.
NOT_EXPRESSIBLE = {
    "command-after-stop": "order of commands: nothing may follow a STOP",
    "energy-budget": "budget: a sum over the plan's nominal estimate",
    "duration-budget": "budget: a sum over the plan's nominal estimate",
    "start-posture-unknown": "feasibility graph: the postures are the graph's",
    "posture-unreachable": "feasibility graph: a walk through its transitions",
    "mode-unreachable": "feasibility graph: a walk through its transitions",
    "precondition-unreachable": "feasibility graph: a walk through its transitions",
}
# YAML-level rules belong to the YAML door, before any data exists for a schema to see
# (aliases, tags, duplicate keys, NaN, multiple documents, size and depth caps).
YAML_LEVEL_PREFIX = "yaml-"


def _messages(schema: dict[str, Any], data: Any) -> list[str]:
    return [f"{e.json_path}: {e.message}" for e in Draft202012Validator(schema).iter_errors(data)]


def _first(schema: dict[str, Any], data: Any) -> str:
    err = best_match(Draft202012Validator(schema).iter_errors(data))
    return f"{err.json_path}: {err.message}"


@pytest.mark.parametrize("name", sorted(ALL))
def test_schema_is_valid_draft_2020_12_with_an_absolute_id(name: str) -> None:
    schema = ALL[name]
    Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["$id"].startswith("urn:rstar-exec:schema:")


def _walk(node: Any, path: str = "#") -> list[tuple[str, dict[str, Any]]]:
    found: list[tuple[str, dict[str, Any]]] = []
    if isinstance(node, dict):
        found.append((path, node))
        for key, value in node.items():
            found += _walk(value, f"{path}/{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            found += _walk(value, f"{path}/{i}")
    return found


@pytest.mark.parametrize("name", sorted(ALL))
def test_every_property_has_a_description_and_no_null_default(name: str) -> None:
    for path, node in _walk(ALL[name]):
        props = node.get("properties")
        if isinstance(props, dict) and not path.endswith("/if"):
            for key, prop in props.items():
                in_rule = "/allOf/" in path  # if/then/else fragments refine, not declare
                assert in_rule or prop.get("description"), f"{path}/properties/{key}"
        if "default" in node and path.split("/")[-2:-1] == ["properties"]:
            assert node["default"] is not None, f"{path}: default null"


@pytest.mark.parametrize("path", sorted((ROOT / "sequences").glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_sequence_passes(path: Path) -> None:
    assert _messages(SEQ, yaml.safe_load(path.read_text())) == []


def test_the_shipped_dictionary_file_passes() -> None:
    assert _messages(DICT, yaml.safe_load(DEFAULT_DICTIONARY_PATH.read_text())) == []


def test_dictionary_show_json_passes_the_listing_schema() -> None:
    out = subprocess.run(
        [str(Path(sys.executable).parent / "rstar"), "dictionary", "show", "--format", "json"],
        capture_output=True,
        text=True,
        check=True,
    )
    shown = json.loads(out.stdout)
    assert _messages(LISTING, shown) == []
    # ...and a file may not carry the computed hash (the loader refuses it too)
    assert _messages(DICT, shown) == [
        "$: Additional properties are not allowed ('sha256' was unexpected)"
    ]


def test_every_bad_sequence_is_classified() -> None:
    stems = {p.stem for p in BAD.glob("*.yaml")}
    yaml_level = {s for s in stems if s.startswith(YAML_LEVEL_PREFIX)}
    assert stems == set(EXPRESSIBLE) | set(NOT_EXPRESSIBLE) | yaml_level
    assert not set(EXPRESSIBLE) & set(NOT_EXPRESSIBLE)


@pytest.mark.parametrize("stem", sorted(EXPRESSIBLE))
def test_expressible_bad_sequence_fails_naming_the_problem(stem: str) -> None:
    data = yaml.safe_load((BAD / f"{stem}.yaml").read_text())
    assert _first(SEQ, data).startswith(EXPRESSIBLE[stem])
    # the other commands' definitions never speak up: one branch per cmd constant
    assert not any("was expected" in m and "version" not in m for m in _messages(SEQ, data))


@pytest.mark.parametrize("stem", sorted(NOT_EXPRESSIBLE))
def test_not_expressible_bad_sequence_passes_the_schema(stem: str) -> None:
    assert _messages(SEQ, yaml.safe_load((BAD / f"{stem}.yaml").read_text())) == []


def test_every_hazardous_command_requires_its_acknowledgement() -> None:
    hazardous = {n for n, c in D.commands.items() if c.hazardous}
    assert hazardous  # the shipped dictionary has some
    for name, cmd in D.commands.items():
        entry = SEQ["$defs"][name]
        assert ("ack_hazard" in entry["required"]) == cmd.hazardous, name
        base = {"sequence": "s", "sol": 1, "dictionary": {"name": "robosimian", "version": 1}}
        if cmd.hazardous and not any(a.required for a in cmd.args.values()):
            short = {**base, "commands": [{"cmd": name, "ack_hazard": "ok"}]}
            assert "is too short" in _first(SEQ, short)


def test_the_dictionary_pin_is_the_dictionarys() -> None:
    pin = SEQ["properties"]["dictionary"]["properties"]
    assert pin["name"]["const"] == D.name and pin["version"]["const"] == D.version
    assert SEQ["$id"] == f"urn:rstar-exec:schema:sequence:{D.name}:{D.version}"


def _shipped() -> dict[str, Any]:
    return yaml.safe_load(DEFAULT_DICTIONARY_PATH.read_text())


def _drop_max(d: dict[str, Any]) -> None:
    del d["commands"]["TRAVERSE"]["args"]["distance_m"]["max"]


def _no_reason(d: dict[str, Any]) -> None:
    del d["commands"]["RSTAR_RESET_BOUNDS"]["hazard_reason"]


def _stray_reason(d: dict[str, Any]) -> None:
    d["commands"]["STOP"]["hazard_reason"] = "none really"


def _lower_key(d: dict[str, Any]) -> None:
    d["commands"]["stop"] = d["commands"].pop("STOP")


def _string_opcode(d: dict[str, Any]) -> None:
    d["commands"]["STOP"]["opcode"] = "0x0402"


def _required_default(d: dict[str, Any]) -> None:
    d["commands"]["WAIT"]["args"]["duration_s"]["default"] = 1.0


# (mutation of the shipped file, what the schema's first message must contain)
DICTIONARY_MUTATIONS = {
    "numeric-without-max": (_drop_max, "'max' is a required property"),
    "hazardous-without-reason": (_no_reason, "'hazard_reason' is a required property"),
    "reason-but-not-hazardous": (_stray_reason, "is expected to be empty"),
    "lower-case-mnemonic": (_lower_key, "'stop' does not match"),
    "opcode-as-text": (_string_opcode, "'0x0402' is not of type 'integer'"),
    "required-with-default": (_required_default, "1.0 is not of type 'null'"),
}


@pytest.mark.parametrize("case", sorted(DICTIONARY_MUTATIONS))
def test_dictionary_schema_and_loader_refuse_the_same_mutations(case: str) -> None:
    mutate, expected = DICTIONARY_MUTATIONS[case]
    data = copy.deepcopy(_shipped())
    mutate(data)
    assert expected in _first(DICT, data)
    with pytest.raises(InputError):
        load_dictionary_text(yaml.safe_dump(data, sort_keys=False))
