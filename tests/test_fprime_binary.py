"""F Prime binary sequences (.bin) through the real CLI: decoded to spec, hostile input refused.

These run without F Prime installed: the files are built by ``fprime_wire`` (whose bytes
``test_fprime_tools.py`` checks against ``fprime-seqgen``'s) and by hand.
"""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import zlib
from dataclasses import replace
from pathlib import Path

import pytest
from fprime_wire import SEQUENCES, frame, plan_records, record, recrc, shipped_plan, write_bin
from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.cli import main
from rstar_exec.dictionary import load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.interop.fprime_bin import decode
from rstar_exec.interop.fprime_check import check_path
from rstar_exec.interop.fprime_types import wire_dictionary

RSTAR = str(Path(sys.executable).with_name("rstar"))
SOL2 = next(p for p in SEQUENCES if p.name.startswith("sol-0002"))
FPRIME_RULES = {
    "fprime-empty",
    "fprime-truncated",
    "fprime-size",
    "fprime-crc",
    "fprime-record",
    "fprime-opcode",
    "fprime-argument",
    "fprime-argument-size",
    "fprime-too-many-records",
    "fprime-trailing",
}


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return int(exc.value.code or 0), out, err


def diags_of(path: Path, capsys: pytest.CaptureFixture[str]) -> list[dict]:
    code, out, err = run(["validate", str(path), "--format", "json"], capsys)
    assert "Traceback" not in out + err
    diags = json.loads(out)
    assert (code == 1) == any(d["severity"] == "error" for d in diags)
    return diags


def normalised(plan):  # noqa: ANN001, ANN201 - the source and the lines differ by design
    return replace(plan, source="", commands=tuple(replace(c, line=0) for c in plan.commands))


@pytest.fixture
def sol2(tmp_path: Path) -> Path:
    return write_bin(shipped_plan(SOL2), tmp_path / "sol2.bin")


# --- decoded to the spec -------------------------------------------------------------


def test_hand_built_stop_decodes_to_the_byte() -> None:
    # One STOP record: 13 bytes of record head + 6 of packet head; 19 + 4 (CRC) = 0x17 follow.
    packet = bytes.fromhex("000000000402")  # FW_PACKET_COMMAND, opcode 0x0402 (STOP)
    rec = bytes.fromhex("01000000000000000000000006") + packet
    head = struct.pack(">IIHB", len(rec) + 4, 1, 0xFFFF, 0xFF)
    assert len(rec) == 19 and head[:4] == bytes.fromhex("00000017")
    data = head + rec + struct.pack(">I", 0x0)  # wrong CRC first: refused
    d = load_dictionary()
    records, diags = decode(data, "x.bin", d, wire_dictionary(d))
    assert records == () and diags[0].rule == "fprime-crc"
    data = data[:-4] + struct.pack(">I", zlib.crc32(data[:-4]))
    records, diags = decode(data, "x.bin", d, wire_dictionary(d))
    assert diags == ()
    assert [(r.number, r.offset, r.opcode, r.name, r.args) for r in records] == [
        (1, 11, 0x0402, "STOP", {})
    ]


def test_values_decode_bit_for_bit(tmp_path: Path) -> None:
    plan = shipped_plan(SOL2)
    result = check_path(write_bin(plan, tmp_path / "a.bin"), load_dictionary(), load_graph())
    assert result.plan is not None
    for mine, theirs in zip(result.plan.commands, plan.commands, strict=True):
        for name, value in theirs.args.items():
            got = mine.args[name]
            assert type(got) is type(value)
            if isinstance(value, float):
                assert struct.pack(">d", got) == struct.pack(">d", value)
            else:
                assert got == value


@pytest.mark.parametrize("seq", SEQUENCES, ids=lambda p: p.stem)
def test_every_shipped_sequence_gives_the_same_plan(seq: Path, tmp_path: Path) -> None:
    plan = shipped_plan(seq)
    path = write_bin(plan, tmp_path / f"{seq.stem}.bin")
    result = check_path(path, load_dictionary(), load_graph())
    assert result.diagnostics == ()
    assert normalised(result.plan) == normalised(plan)
    assert [c.line for c in result.plan.commands][0] == 1  # a .bin's line is its record


def test_without_companion_the_name_gives_sequence_and_sol(tmp_path: Path) -> None:
    seq = SEQUENCES[0]  # sol-0001-drive: nothing hazardous, no budgets
    plan = shipped_plan(seq)
    path = write_bin(plan, tmp_path / f"{seq.stem}.bin", with_companion=False)
    result = check_path(path, load_dictionary(), load_graph())
    assert normalised(result.plan) == normalised(plan)


def test_without_companion_a_hazard_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_bin(shipped_plan(SOL2), tmp_path / "sol-0002-x.bin", with_companion=False)
    diags = diags_of(path, capsys)
    assert [d["rule"] for d in diags] == ["hazard-unacknowledged"]
    assert diags[0]["column"] == 12 and "record 1 at byte 11" in diags[0]["message"]
    assert "sol-0002-x.bin.yaml" in diags[0]["message"]


def test_an_ack_must_name_the_right_record(sol2: Path, capsys: pytest.CaptureFixture[str]) -> None:
    side = sol2.with_name(sol2.name + ".yaml")
    side.write_text(side.read_text().replace("cmd: RSTAR_RESET_BOUNDS", "cmd: STOP"))
    diags = diags_of(sol2, capsys)
    assert [(d["rule"], d["path"]) for d in diags] == [("fprime-ack", str(side))]
    assert "record 1 is RSTAR_RESET_BOUNDS, not STOP" in diags[0]["message"]


def test_a_broken_companion_is_located_in_the_companion(
    sol2: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    side = sol2.with_name(sol2.name + ".yaml")
    side.write_text(side.read_text().replace("sol: 2", "sol: 2\nsol: 3"))
    diags = diags_of(sol2, capsys)
    assert [(d["rule"], d["path"], d["line"]) for d in diags] == [
        ("yaml-duplicate-key", str(side), 4)
    ]


def test_the_flight_rules_apply_to_a_binary(sol2: Path, capsys: pytest.CaptureFixture[str]) -> None:
    side = sol2.with_name(sol2.name + ".yaml")
    side.write_text(side.read_text().replace("energy_j: 30000.0", "energy_j: 100.0"))
    diags = diags_of(sol2, capsys)
    assert {d["rule"] for d in diags} == {"energy-budget"}
    assert all(d["path"] == str(sol2) and "record" in d["message"] for d in diags)


def test_an_out_of_range_value_is_located_at_its_byte(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # TRAVERSE 1000 m: F Prime's F64 carries it, our dictionary says at most 100 m.
    d = load_dictionary()
    opcode = d.commands["TRAVERSE"].opcode
    rec = record(opcode, struct.pack(">d", 1000.0) + b"\x00")
    path = tmp_path / "sol-0009-far.bin"
    path.write_bytes(frame([rec]))
    diags = diags_of(path, capsys)
    assert [d["rule"] for d in diags] == ["out-of-range"]
    assert diags[0]["column"] == 11 + 13 + 6 + 1  # the F64's first byte
    assert diags[0]["message"].startswith("record 1 at byte 30: TRAVERSE.distance_m = 1000.0")


@pytest.mark.parametrize(
    ("descriptor", "secs", "usecs"), [(0, 0, 0), (1, 5, 0), (1, 0, 1)], ids=["abs", "5s", "1us"]
)
def test_time_tags_other_than_back_to_back_are_refused(
    descriptor: int, secs: int, usecs: int, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    stop = load_dictionary().commands["STOP"].opcode
    path = tmp_path / "sol-0001-t.bin"
    path.write_bytes(frame([record(stop, b"", descriptor, secs, usecs)]))
    diags = diags_of(path, capsys)
    assert [d["rule"] for d in diags] == ["fprime-time-tag"]
    assert "WAIT" in diags[0]["message"]


# --- hostile input: each one exit 1, located, no traceback ------------------------------


def test_every_truncation_is_refused(sol2: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = sol2.read_bytes()
    cut = sol2.with_name("sol-0002-cut.bin")
    for n in range(len(data)):
        cut.write_bytes(data[:n])
        diags = diags_of(cut, capsys)
        assert len(diags) == 1, n
        assert diags[0]["rule"] in {"fprime-empty", "fprime-truncated"}, (n, diags)
        assert diags[0]["line"] == 1 and 1 <= diags[0]["column"] <= len(data)
        assert n == 0 or " at byte " in diags[0]["message"]


def test_every_flipped_byte_is_refused(sol2: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = sol2.read_bytes()
    bad = sol2.with_name("sol-0002-flip.bin")
    for i in range(len(data)):
        flipped = bytearray(data)
        flipped[i] ^= 0x01
        bad.write_bytes(bytes(flipped))
        diags = diags_of(bad, capsys)
        # the size field is checked first; anything else is caught by the CRC
        assert [d["rule"] for d in diags] in (["fprime-crc"], ["fprime-size"], ["fprime-truncated"])


def _patched(data: bytes, offset: int, fmt: str, value: int) -> bytes:
    out = bytearray(data)
    struct.pack_into(fmt, out, offset, value)
    return recrc(bytes(out))


@pytest.mark.parametrize(
    ("offset", "fmt", "value", "rule", "byte"),
    [
        (4, ">I", 0xFFFFFFFF, "fprime-too-many-records", 4),  # record count
        (4, ">I", 7, "fprime-truncated", 192),  # one more than there are: cut at the CRC
        (4, ">I", 0, "fprime-record", 4),
        (11 + 9, ">I", 0xFFFFFFFF, "fprime-record", 20),  # command length of record 1
        (11 + 9, ">I", 2, "fprime-record", 20),  # shorter than the packet head
        (11 + 13 + 2, ">I", 0xBEEF, "fprime-opcode", 26),
        (11 + 13, ">H", 3, "fprime-record", 24),  # a file packet, not a command
        (11, ">B", 2, "fprime-record", 11),  # descriptor
    ],
    ids=[
        "count-huge",
        "count-plus-one",
        "count-zero",
        "length-huge",
        "length-tiny",
        "unknown-opcode",
        "not-a-command",
        "descriptor",
    ],
)
def test_bad_fields_behind_a_good_crc_are_located(
    sol2: Path,
    capsys: pytest.CaptureFixture[str],
    offset: int,
    fmt: str,
    value: int,
    rule: str,
    byte: int,
) -> None:
    sol2.write_bytes(_patched(sol2.read_bytes(), offset, fmt, value))
    diags = diags_of(sol2, capsys)
    assert [d["rule"] for d in diags] == [rule]
    assert diags[0]["column"] == byte + 1
    assert f"at byte {byte}:" in diags[0]["message"]


def _downlink(args: bytes, tmp_path: Path) -> Path:
    path = tmp_path / "sol-0001-dl.bin"
    path.write_bytes(frame([record(load_dictionary().commands["DOWNLINK"].opcode, args)]))
    return path


@pytest.mark.parametrize(
    ("args", "rule", "needle"),
    [
        (b"\x00\x05" + struct.pack(">H", 0xFFFF) + b"x", "fprime-argument", "65,535 bytes"),
        (b"\x00\x05" + struct.pack(">H", 10) + b"abc", "fprime-argument-size", "needs 12"),
        (b"\x00\x05" + struct.pack(">H", 1) + b"\xff", "fprime-argument", "not UTF-8"),
        (b"\x00\x05\x00\x00" + b"\x00", "fprime-argument-size", "the record holds"),
        (b"\x09\x05\x00\x00", "fprime-argument", "not a member"),
        (b"\x00", "fprime-argument-size", "needs 1 bytes (U8)"),
    ],
    ids=["string-huge", "string-short", "string-not-utf8", "extra-byte", "enum", "short"],
)
def test_bad_arguments_are_located(
    args: bytes, rule: str, needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    diags = diags_of(_downlink(args, tmp_path), capsys)
    assert [d["rule"] for d in diags] == [rule]
    assert needle in diags[0]["message"] and "record 1 at byte" in diags[0]["message"]


def test_a_bad_bool_and_a_nan_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    d = load_dictionary()
    path = tmp_path / "sol-0001-b.bin"
    path.write_bytes(frame([record(d.commands["SET_ARTICULATION"].opcode, b"\x01")]))
    assert [x["rule"] for x in diags_of(path, capsys)] == ["fprime-argument"]
    path.write_bytes(frame([record(d.commands["WAIT"].opcode, struct.pack(">d", float("nan")))]))
    diags = diags_of(path, capsys)
    assert [x["rule"] for x in diags] == ["fprime-argument"] and "not finite" in diags[0]["message"]


@pytest.mark.parametrize(
    ("body", "rule"),
    [
        (b"", "fprime-empty"),
        (b"\x00" * 14, "fprime-truncated"),
        (b"garbage, not a sequence at all\n", "fprime-size"),
        (b"\x89PNG\r\n\x1a\n" + b"\x00" * 64, "fprime-size"),
    ],
    ids=["empty", "short", "text", "png"],
)
def test_garbage_is_refused(
    body: bytes, rule: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "g.bin"
    path.write_bytes(body)
    assert [d["rule"] for d in diags_of(path, capsys)] == [rule]


def test_trailing_bytes_inside_the_frame_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    stop = record(load_dictionary().commands["STOP"].opcode, b"")
    path = tmp_path / "sol-0001-t.bin"
    path.write_bytes(frame([stop, b"\x00\x01\x02"], count=1))
    diags = diags_of(path, capsys)
    assert [d["rule"] for d in diags] == ["fprime-trailing"]


def test_an_oversized_file_is_refused_unread(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "huge.bin"
    with path.open("wb") as fh:
        fh.truncate(64 * 1024 * 1024)  # sparse: cheap to make, would be costly to read
    assert [d["rule"] for d in diags_of(path, capsys)] == ["fprime-too-large"]


@given(st.binary(max_size=300))
def test_decode_never_raises_on_any_bytes(data: bytes) -> None:
    d = load_dictionary()
    records, diags = decode(data, "x.bin", d, wire_dictionary(d))
    assert bool(records) != bool(diags)


@given(st.lists(st.binary(max_size=40), min_size=1, max_size=4), st.integers(0, 6))
def test_decode_never_raises_behind_a_good_crc(bodies: list[bytes], count: int) -> None:
    # well-framed garbage reaches the record parser: still a diagnostic, never an exception
    d = load_dictionary()
    records, diags = decode(frame(bodies, count=count), "x.bin", d, wire_dictionary(d))
    assert bool(records) != bool(diags)


def test_a_refused_binary_moves_nothing_and_writes_nothing(sol2: Path, tmp_path: Path) -> None:
    data = bytearray(sol2.read_bytes())
    data[-1] ^= 0xFF
    sol2.write_bytes(bytes(data))
    out = tmp_path / "run"
    proc = subprocess.run(
        [RSTAR, "uplink", str(sol2), "--plant", "surrogate", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1, proc.stderr
    assert "error[fprime-crc]" in proc.stderr and "nothing was executed" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()


def test_a_binary_runs_exactly_like_its_yaml(tmp_path: Path) -> None:
    plan = shipped_plan(SOL2)
    path = write_bin(plan, tmp_path / "sol2.bin")
    runs = {}
    for name, seq in (("yaml", SOL2), ("bin", path)):
        out = tmp_path / name
        proc = subprocess.run(
            [RSTAR, "uplink", str(seq), "--plant", "surrogate", "--out", str(out), "--no-plot"],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 0, proc.stderr
        events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
        for e in events:  # the dispatch event names the source line: a record for a .bin
            e["args"].pop("line", None)
            e["message"] = e["message"].split(" (line ")[0]
        runs[name] = events
    assert runs["bin"] == runs["yaml"]
    assert len(plan_records(plan, load_dictionary())) == len(plan.commands)


def test_the_core_never_imports_fprime() -> None:
    code = (
        "import sys, rstar_exec.cli, rstar_exec.interop.fprime_check, "
        "rstar_exec.interop.fprime_json, rstar_exec.interop.fprime_seq, "
        "rstar_exec.interop.fprime_events\n"
        "from rstar_exec.cli import main\n"
        "assert not [m for m in sys.modules if m.startswith('fprime')], sys.modules.keys()\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


def test_the_companion_header_is_the_yaml_header() -> None:
    from rstar_exec.interop.fprime_check import Companion
    from rstar_exec.sequence.model import SequenceHeader

    ours = dict(Companion.model_fields)
    assert ours.pop("fprime_companion") and ours.pop("acks")
    theirs = {k: v for k, v in SequenceHeader.model_fields.items() if k != "commands"}
    assert list(ours) == list(theirs)
    for name, field in ours.items():
        assert repr(field) == repr(theirs[name]), name


@pytest.mark.parametrize(
    ("body", "line"),
    [
        (b'{"event": "SEQUENCE_STARTED", "time_s": 0.0, "message": "x"}\nnot json\n', 2),
        (b'{"event": "NO_SUCH_EVENT", "time_s": 0.0, "message": "x"}\n', 1),
        (b'{"event": "FAULT", "time_s": -1, "message": "x"}\n', 1),
        (b"[1, 2]\n", 1),
        (b"[" * 100_000 + b"\n", 1),
    ],
    ids=["not-json", "unknown-event", "negative-time", "not-object", "deep"],
)
def test_events_export_refuses_what_is_not_our_log(
    body: bytes, line: int, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "events.jsonl"
    path.write_bytes(body)
    out = tmp_path / "event.log"
    code, stdout, err = run(
        ["events", "export", str(path), "--format", "fprime", "--out", str(out)], capsys
    )
    assert code == 1 and "Traceback" not in stdout + err
    assert f"{path}:{line}:1: error[events-record]" in err
    assert not out.exists()


def test_sequence_export_refuses_an_invalid_sequence(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    seq = tmp_path / "bad.yaml"
    seq.write_text(
        "sequence: bad\nsol: 1\ndictionary: {name: robosimian, version: 1}\n"
        "commands:\n  - {cmd: TRAVERSE, args: {distance_m: 500.0, mode: DRIVE}}\n"
    )
    out = tmp_path / "bad.seq"
    code, stdout, err = run(
        ["sequence", "export", str(seq), "--format", "fprime-seq", "--out", str(out)], capsys
    )
    assert code == 1 and "error[out-of-range]" in err and "nothing written" in err
    assert not out.exists() and not (tmp_path / "bad.bin.yaml").exists()


def test_sequence_export_to_stdout_is_one_line_per_command(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, stdout, err = run(["sequence", "export", str(SOL2), "--format", "fprime-seq"], capsys)
    assert code == 0
    commands = [x for x in stdout.splitlines() if not x.startswith(";")]
    assert commands[0] == "R00:00:00 robosimian.executive.RSTAR_RESET_BOUNDS"
    assert (
        commands[1]
        == "R00:00:00 robosimian.executive.RSTAR_SET_PARAMS 0.05, -1e+300, 600.0, -1e+300"
    )
    assert commands[-1] == 'R00:00:00 robosimian.executive.DOWNLINK ALL, 2, "rstar retune"'
    assert len(commands) == len(shipped_plan(SOL2).commands)
    assert "companion" in err  # hazardous: it says the acknowledgement needs --out


def test_header_problems_are_located_in_the_companion(
    sol2: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    side = sol2.with_name(sol2.name + ".yaml")
    text = side.read_text()
    sha = text.split("sha256: ")[1][:64]
    side.write_text(
        text.replace(sha, "ab" * 32).replace("start_posture: STOWED", "start_posture: FLYING")
    )
    lines = side.read_text().splitlines()
    diags = diags_of(sol2, capsys)
    got = {d["rule"]: (d["path"], d["line"]) for d in diags}
    assert got == {
        "dictionary-pin": (str(side), 1 + next(i for i, x in enumerate(lines) if "sha256" in x)),
        "start-posture-unknown": (
            str(side),
            1 + next(i for i, x in enumerate(lines) if "FLYING" in x),
        ),
    }
