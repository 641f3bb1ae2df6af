"""`rstar dictionary show|schema` through the real CLI entry point."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rstar_exec.cli import main
from rstar_exec.dictionary import load_dictionary

D = load_dictionary()


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return int(exc.value.code or 0), out, err


def test_show_text_lists_everything(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["dictionary", "show"], capsys)
    assert code == 0
    assert out.startswith(f"dictionary robosimian version 1\nsha256 {D.sha256}\n")
    for name, cmd in D.commands.items():
        assert f"{cmd.opcode:#06x} {name}" in out
    assert "HAZARDOUS" in out and "needs posture STOWED" in out
    for name in D.events:
        assert name in out


def test_show_json_is_the_canonical_content(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["dictionary", "show", "--format", "json"], capsys)
    body = json.loads(out)
    assert code == 0 and body.pop("sha256") == D.sha256
    assert body == D.model_dump(mode="json")


def test_schema_out_writes_all_three(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["dictionary", "schema", "--out", str(tmp_path / "s")], capsys)
    assert code == 0
    dschema = json.loads((tmp_path / "s" / "dictionary.schema.json").read_text())
    sschema = json.loads((tmp_path / "s" / "sequence.schema.json").read_text())
    assert out.split() == [
        str(tmp_path / "s" / "dictionary.schema.json"),
        str(tmp_path / "s" / "dictionary-listing.schema.json"),
        str(tmp_path / "s" / "sequence.schema.json"),
    ]
    assert {"name", "version", "constants", "commands"} <= set(dschema["required"])
    assert sorted(set(sschema["required"])) == ["commands", "dictionary", "sequence", "sol"]
    assert sschema["additionalProperties"] is False
    defs = sschema["$defs"]
    assert set(D.commands) <= set(defs)
    traverse_args = defs["TRAVERSE_Args"]["properties"]
    assert traverse_args["mode"]["enum"] == list(D.modes)
    assert traverse_args["distance_m"]["minimum"] == 0.01
    assert traverse_args["distance_m"]["maximum"] == 100.0
    assert "lambda" in defs["RSTAR_SET_PARAMS_Args"]["properties"]  # the alias, not a_lambda
    command = defs[sschema["properties"]["commands"]["items"]["$ref"].split("/")[-1]]
    assert "discriminator" not in command  # OpenAPI's keyword: JSON Schema validators ignore it
    assert [b["if"]["properties"]["cmd"]["const"] for b in command["allOf"]] == list(D.commands)
    assert "ack_hazard" in defs["RSTAR_RESET_BOUNDS"]["required"]
    assert "ack_hazard" not in defs["STOP"]["properties"]


def test_schema_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["dictionary", "schema"], capsys)
    assert code == 0 and set(json.loads(out)) == {"dictionary", "dictionary-listing", "sequence"}


def test_schema_out_onto_a_file_fails_cleanly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, out, err = _run(["dictionary", "schema", "--out", str(blocker / "sub")], capsys)
    assert code == 1 and "Traceback" not in out + err and "cannot write schemas" in err
    assert list(tmp_path.iterdir()) == [blocker]


def test_show_bad_dictionary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "d.yaml"
    bad.write_text("name: x\nversion: 1\n")
    code, out, err = _run(["dictionary", "show", "--dictionary", str(bad)], capsys)
    assert code == 1 and "Traceback" not in out + err
    assert f"{bad}:1:1: error[dictionary-schema]" in err
