"""The on-board state store and the append-only writers: envelopes, refusals, atomicity."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.dictionary import load_dictionary
from rstar_exec.executive import state as S
from rstar_exec.executive.eventlog import Event, EventLog, read_events
from rstar_exec.executive.telemetry import TelemetryWriter, read_telemetry

DICT = load_dictionary()
SHA = DICT.sha256
PARAMS = S.Params(alpha=0.1, delta=3.0, lam=5.0, rho=0.05)


def payload(bounds: dict[str, float] | None = None, sha: str = SHA) -> S.Payload:
    return S.Payload(
        dictionary=S.DictionaryPin(name="robosimian", version=1, sha256=sha),
        lower_bounds=bounds or {"DRIVE": 12.0, "INCHWORM": 45.0},
        params=PARAMS,
    )


bounds_st = st.dictionaries(
    st.sampled_from(["DRIVE", "INCHWORM", "SCULL", "WALK"]),
    st.floats(1e-3, 1e6, allow_nan=False),
    min_size=1,
)


@given(bounds_st)
def test_round_trip_is_exact(bounds: dict[str, float]) -> None:
    p = payload(bounds)
    back = S.decode_state(S.encode_state(p), SHA)
    assert isinstance(back, S.Loaded) and back.payload == p
    assert back.payload.lower_bounds == bounds  # floats round-trip bit for bit


@given(st.integers(0, 400), st.integers(1, 255))
def test_any_flipped_byte_is_refused_or_harmless(pos: int, xor: int) -> None:
    raw = bytearray(S.encode_state(payload()))
    pos %= len(raw)
    raw[pos] ^= xor
    out = S.decode_state(bytes(raw), SHA)
    # Either refused, or the flip hit insignificant whitespace and the payload is intact.
    assert isinstance(out, S.Refused) or out.payload == payload()


def _reenvelope(doc: dict) -> bytes:
    doc["sha256"] = hashlib.sha256(S.canonical_json(doc["payload"])).hexdigest()
    return json.dumps(doc).encode()


def test_refusal_reasons() -> None:
    good = json.loads(S.encode_state(payload()))
    assert S.decode_state(b"\xff\xfe", SHA).reason == "not-json"
    assert S.decode_state(b"[1, 2]", SHA).reason == "bad-envelope"
    assert S.decode_state(json.dumps(good | {"version": 2}).encode(), SHA).reason == ("bad-version")
    tampered = json.loads(json.dumps(good))
    tampered["payload"]["lower_bounds"]["DRIVE"] = 1.0
    assert S.decode_state(json.dumps(tampered).encode(), SHA).reason == "bad-checksum"
    bad = json.loads(json.dumps(good))
    bad["payload"]["lower_bounds"]["DRIVE"] = -1.0
    assert S.decode_state(_reenvelope(bad), SHA).reason == "bad-payload"
    extra = json.loads(json.dumps(good))
    extra["payload"]["surprise"] = 1
    assert S.decode_state(_reenvelope(extra), SHA).reason == "bad-payload"
    assert S.decode_state(b'{"a": NaN}', SHA).reason == "not-json"
    assert S.decode_state(b" " * (S.MAX_STATE_BYTES + 1), SHA).reason == "too-large"
    foreign = S.decode_state(S.encode_state(payload(sha="1" * 64)), SHA)
    assert foreign.reason == "foreign-dictionary" and "dictionary" in foreign.message


def test_read_missing_and_write_state(tmp_path: Path) -> None:
    path = tmp_path / "state.json"
    assert isinstance(S.read_state(path, SHA), S.Missing)
    S.write_state(path, payload())
    S.write_state(path, payload({"DRIVE": 11.0}))
    assert S.read_state(path, SHA).payload.lower_bounds == {"DRIVE": 11.0}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["state.json"]  # no temp left


def test_event_log_appends_and_cuts_a_torn_record(tmp_path: Path) -> None:
    path = tmp_path / "events.jsonl"
    log = EventLog(path, DICT.events, sol=3)
    log.emit(Event.RESUMED, {"command": 5}, time_s=1.5, cmd_index=4)
    log.close()
    with path.open("a") as fh:
        fh.write('{"seq": 1, "event": "CMD_DISP')  # a kill mid-write
    log = EventLog(path, DICT.events, sol=3)
    assert log.seq == 1
    rec = log.emit(Event.DOWNLINK, {"product": "SUMMARY", "priority": 5}, time_s=2.0, cmd_index=5)
    log.close()
    events = read_events(path)
    assert [e["seq"] for e in events] == [0, 1]
    assert events[0]["message"] == "resumed at command 5"
    assert events[0]["command"] == 5  # the plan's index 4, counted from 1
    assert rec["message"] == "downlink queued: SUMMARY (priority 5)"
    assert events[1]["id"] == DICT.events["DOWNLINK"].id


def test_event_log_refuses_undeclared(tmp_path: Path) -> None:
    import pytest

    log = EventLog(None, {"RESUMED": DICT.events["RESUMED"]})
    with pytest.raises(KeyError):
        log.emit(Event.FAULT, {}, time_s=0.0, cmd_index=None)


def test_nan_in_event_args_becomes_null(tmp_path: Path) -> None:
    log = EventLog(tmp_path / "e.jsonl", DICT.events)
    log.emit(
        Event.FAULT,
        {"code": "bad-measurement", "detail": "x", "v": float("nan")},
        time_s=0.0,
        cmd_index=1,
    )
    log.close()
    assert read_events(tmp_path / "e.jsonl")[0]["args"]["v"] is None


def test_telemetry_header_once_and_torn_row_cut(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    w = TelemetryWriter(path, ("a", "b"))
    w.write({"a": 1, "b": float("nan")})
    w.close()
    with path.open("a") as fh:
        fh.write("2,")  # torn row
    w = TelemetryWriter(path, ("a", "b"))
    w.write({"a": 3})
    w.close()
    assert read_telemetry(path) == [{"a": "1", "b": "nan"}, {"a": "3", "b": ""}]


def test_write_state_keeps_the_mode_of_the_file_it_replaces(tmp_path: Path) -> None:
    import os
    import stat

    path = tmp_path / "state.json"
    S.write_state(path, payload())
    os.chmod(path, 0o600)
    S.write_state(path, payload())
    assert stat.S_IMODE(path.stat().st_mode) == 0o600  # never widened by a rewrite
