"""Our F Prime exports read by F Prime's own tools (fprime-gds 4.4.1, fprime-xtce 0.1.5).

Skipped where the optional ``[fprime]`` extra is not installed
(``pip install -e ".[test,fprime]"``).
"""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import pytest

pytest.importorskip(
    "fprime_gds",
    reason="fprime-gds is not installed: pip install -e '.[test,fprime]' to run the F Prime tests",
)

from fprime_gds.common.data_types.event_data import EventData  # noqa: E402
from fprime_gds.common.loaders.ch_json_loader import ChJsonLoader  # noqa: E402
from fprime_gds.common.loaders.cmd_json_loader import CmdJsonLoader  # noqa: E402
from fprime_gds.common.loaders.constant_json_loader import ConstantJsonLoader  # noqa: E402
from fprime_gds.common.loaders.event_json_loader import EventJsonLoader  # noqa: E402
from fprime_gds.common.models.dictionaries import Dictionaries  # noqa: E402
from fprime_gds.common.models.serialize.time_type import TimeType  # noqa: E402
from fprime_wire import SEQUENCES, frame, plan_records, shipped_plan  # noqa: E402

from rstar_exec.dictionary import load_dictionary  # noqa: E402
from rstar_exec.feasibility_graph import load_graph  # noqa: E402
from rstar_exec.interop.fprime_check import check_path  # noqa: E402

BIN = Path(sys.executable).parent
RSTAR = str(BIN / "rstar")
SEQGEN = str(BIN / "fprime-seqgen")
TO_XTCE = str(BIN / "fprime-to-xtce")
FQ = "robosimian.executive."
GDS_TYPE = {"float": "F64Type", "bool": "BoolType"}


def sh(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(a) for a in args], capture_output=True, text=True, timeout=120, cwd=cwd
    )


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fprime") / "robosimian.json"
    proc = sh(RSTAR, "dictionary", "export", "--format", "fprime-json", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def test_the_gds_loaders_read_every_command_with_its_arguments(exported: Path) -> None:
    ours = load_dictionary()
    by_id, by_name, versions = CmdJsonLoader(str(exported)).construct_dicts(None)
    assert versions[1] == str(ours.version)
    assert sorted(by_name) == sorted(FQ + n for n in ours.commands)
    for name, cmd in ours.commands.items():
        template = by_name[FQ + name]
        assert template.get_op_code() == cmd.opcode and by_id[cmd.opcode] is template
        got = template.get_args()
        assert [a[0] for a in got] == list(cmd.args)
        for (_, _, gds_type), arg in zip(got, cmd.args.values(), strict=True):
            if arg.type == "enum":
                assert list(gds_type.ENUM_DICT) == list(arg.values)
                assert list(gds_type.ENUM_DICT.values()) == list(range(len(arg.values)))
            elif arg.type == "string":
                assert gds_type.MAX_LENGTH == arg.max_length
            elif arg.type == "int":
                lo, hi = gds_type.range()
                assert lo <= arg.min and arg.max <= hi
            else:
                assert gds_type.__name__ == GDS_TYPE[arg.type]


def test_the_gds_loaders_read_every_event_and_channel(exported: Path) -> None:
    ours = load_dictionary()
    ev_id, ev_name, _ = EventJsonLoader(str(exported)).construct_dicts(None)
    assert sorted(ev_name) == sorted(FQ + n for n in ours.events)
    for name, ev in ours.events.items():
        t = ev_name[FQ + name]
        assert t.get_id() == ev.id and ev_id[ev.id] is t
        assert t.get_severity().name == ev.severity
        assert [a[0] for a in t.get_args()] == list(ev.fields)
    ch_id, ch_name, _ = ChJsonLoader(str(exported)).construct_dicts(None)
    assert sorted(ch_name) == sorted(FQ + n for n in ours.telemetry)
    for i, (name, ch) in enumerate(ours.telemetry.items(), start=1):
        t = ch_name[FQ + name]
        assert t.get_id() == i and ch_id[i] is t
        if ch.type == "enum":
            assert list(t.get_type_obj().ENUM_DICT) == list(ch.values)
        assert t.get_low_red() == ch.min and t.get_high_red() == ch.max  # ours are hard limits
    _, constants, _ = ConstantJsonLoader(str(exported)).construct_dicts(None)
    assert constants == {f"robosimian.{k}": v for k, v in ours.constants.model_dump().items()}


def test_the_whole_gds_dictionary_loader_accepts_the_export(exported: Path) -> None:
    d = Dictionaries()
    d.load_dictionaries(str(exported), None, None)
    assert len(d.command_id) == len(load_dictionary().commands)


def test_fprime_xtce_converts_the_export(exported: Path, tmp_path: Path) -> None:
    out = tmp_path / "robosimian.xtce.xml"
    proc = sh(TO_XTCE, exported, "-o", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    ns = {"x": "http://www.omg.org/spec/XTCE/20180204"}
    root = ET.parse(out).getroot()
    meta = {m.get("name") for m in root.iterfind(".//x:MetaCommand", ns)}
    for name in load_dictionary().commands:
        assert any(m.endswith(name) for m in meta if m), name
    # fprime-xtce ships the XTCE 1.2 schema (its own check is switched off): ours is valid
    xmlschema = pytest.importorskip("xmlschema")
    import fprime_xtce

    xsd = Path(fprime_xtce.__file__).parent / "data" / "xtce.xsd"
    assert list(xmlschema.XMLSchema(str(xsd)).iter_errors(str(out))) == []


def test_the_gds_renders_our_events_as_the_export_writes_them(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = sh(RSTAR, "uplink", SEQUENCES[2], "--plant", "surrogate", "--out", out, "--no-plot")
    assert proc.returncode == 0, proc.stderr
    dict_path = tmp_path / "d.json"
    assert (
        sh(RSTAR, "dictionary", "export", "--format", "fprime-json", "--out", dict_path).returncode
        == 0
    )
    _, templates, _ = EventJsonLoader(str(dict_path)).construct_dicts(None)
    lines = {}
    for fmt in ("fprime", "fprime-csv"):
        proc = sh(RSTAR, "events", "export", out / "events.jsonl", "--format", fmt)
        assert proc.returncode == 0, proc.stderr
        lines[fmt] = proc.stdout.splitlines()
    records = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert len(records) == len(lines["fprime"]) > 10
    checked = 0
    for rec, plain, csv in zip(records, lines["fprime"], lines["fprime-csv"], strict=True):
        t = templates[FQ + rec["event"]]
        values = []
        for name, _, gds_type in t.get_args():
            v = rec["args"][name]
            values.append(gds_type(str(v) if gds_type.__name__.startswith("String") else v))
        secs, usecs = divmod(round(rec["time_s"] * 1e6), 1_000_000)
        when = TimeType(TimeType.TimeBase("TB_NONE"), 0, secs, usecs)
        gds = EventData(tuple(values), when, t)
        assert gds.display_text == rec["message"]  # our format, converted to FPP's, agrees
        assert plain == gds.get_str()
        assert csv == gds.get_str(verbose=True, csv=True)
        checked += 1
    assert checked == len(records)


@pytest.mark.parametrize("seq", SEQUENCES, ids=lambda p: p.stem)
def test_round_trip_through_fprime_seqgen(seq: Path, exported: Path, tmp_path: Path) -> None:
    text = tmp_path / f"{seq.stem}.seq"
    proc = sh(RSTAR, "sequence", "export", seq, "--format", "fprime-seq", "--out", text)
    assert proc.returncode == 0, proc.stderr
    binary = text.with_suffix(".bin")
    proc = sh(SEQGEN, "--dictionary", exported, text, binary)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    plan = shipped_plan(seq)
    # the test-only writer the hostile tests use writes exactly seqgen's bytes
    assert binary.read_bytes() == frame(plan_records(plan, load_dictionary()))
    assert sh(RSTAR, "validate", binary).returncode == 0
    result = check_path(binary, load_dictionary(), load_graph())
    assert result.diagnostics == () and result.plan is not None
    strip = lambda p: replace(  # noqa: E731
        p, source="", commands=tuple(replace(c, line=0) for c in p.commands)
    )
    assert strip(result.plan) == strip(plan)
    for got, want in zip(result.plan.commands, plan.commands, strict=True):
        for name, value in want.args.items():
            if isinstance(value, float):  # F64: bit for bit
                assert struct.pack(">d", got.args[name]) == struct.pack(">d", value)


def _downlink_sequence(tmp_path: Path, label: str) -> Path:
    path = tmp_path / "sol-0007-label.yaml"
    body = json.dumps({"label": label})
    path.write_text(
        "sequence: sol-0007-label\nsol: 7\ndictionary: {name: robosimian, version: 1}\n"
        f"commands:\n  - cmd: DOWNLINK\n    args: {body}\n",
        encoding="utf-8",
    )
    return path


@pytest.mark.parametrize("label", ['say "hi"; ok', "it's; fine", "", "x" * 80, "été"])
def test_strings_survive_seqgen(label: str, exported: Path, tmp_path: Path) -> None:
    seq = _downlink_sequence(tmp_path, label)
    text = tmp_path / "s.seq"
    assert (
        sh(RSTAR, "sequence", "export", seq, "--format", "fprime-seq", "--out", text).returncode
        == 0
    )
    binary = tmp_path / "s.bin"
    proc = sh(SEQGEN, "--dictionary", exported, text, binary)
    assert proc.returncode == 0, proc.stdout
    result = check_path(binary, load_dictionary(), load_graph())
    assert result.plan is not None, result.diagnostics
    assert result.plan.commands[0].args["label"] == label


@pytest.mark.parametrize("label", ["both \" and '", "back\\slash"])
def test_an_unexpressible_string_is_refused_with_its_line(label: str, tmp_path: Path) -> None:
    seq = _downlink_sequence(tmp_path, label)
    out = tmp_path / "s.seq"
    proc = sh(RSTAR, "sequence", "export", seq, "--format", "fprime-seq", "--out", out)
    assert proc.returncode == 1
    assert (
        f"{seq}:5:" in proc.stderr
    )  # the command's line and "error[fprime-unexpressible]" in proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()
