"""What a sol writes and prints: one odometer, commands from 1, figures rounded, the page.

Also: no word about a state nobody asked for, and the plot's segments. Real subprocesses
of ``rstar uplink`` on the surrogate (the PyBullet twin of the odometer check is in
test_outputs_pybullet.py).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from outputs_check import SEQ, check_one_odometer, sequence_file, uplink

from rstar_exec.executive.energyplot import segments
from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.telemetry import read_telemetry

TWO_TRAVERSES = (
    "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n"
    "  - cmd: TRAVERSE\n    args: {distance_m: 0.5, mode: DRIVE}\n"
    "  - cmd: TRAVERSE\n    args: {distance_m: 3.0, mode: DRIVE}\n"
)


def test_one_odometer_on_the_surrogate(tmp_path: Path) -> None:
    """Switches in the second TRAVERSE: traverse_m and odometer_m differ by its 0.5 m start."""
    out = tmp_path / "out"
    r = uplink(sequence_file(tmp_path, TWO_TRAVERSES), "--scenario", "slip-rope", "--out", out)
    assert r.returncode == 0, r.stderr
    assert check_one_odometer(out) >= 1
    switch = next(e for e in read_events(out / "events.jsonl") if e["event"] == "MODE_SWITCH")
    assert switch["command"] == 3
    assert switch["args"]["odometer_m"] - switch["args"]["traverse_m"] == pytest.approx(0.5)


def test_commands_are_counted_from_one_everywhere(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = uplink(SEQ / "sol-0003-multimode.yaml", "--out", out, "--no-plot")
    assert r.returncode == 0, r.stderr
    n = 7  # commands in sol-0003
    events = read_events(out / "events.jsonl")
    dispatched = [e for e in events if e["event"] == "CMD_DISPATCHED"]
    assert [e["command"] for e in dispatched] == list(range(1, n + 1))
    assert all(e["args"]["command"] == e["command"] for e in dispatched)
    assert all(e["message"].startswith(f"command {e['command']} ") for e in dispatched)
    assert {e["command"] for e in events} - {None} == set(range(1, n + 1))
    rows = read_telemetry(out / "telemetry.csv")
    assert {int(r["command"]) for r in rows} <= set(range(1, n + 1))
    assert "cmd_index" not in rows[0]
    # Progress lines: "command k/7", never "command 0"; nowhere a 0-based "command 0".
    shown = re.findall(r"command (\d+)/7", r.stderr)
    assert shown and set(map(int, shown)) <= set(range(1, n + 1)) and "1" in shown
    for text in (r.stderr, (out / "events.jsonl").read_text(), r.stdout):
        assert not re.search(r"\bcommand 0\b", text)
    # The validator's diagnostics count the same way: the command after STOP is number 2.
    seq = sequence_file(
        tmp_path, "  - cmd: STOP\n  - cmd: WAIT\n    args: {duration_s: 1.0}\n", "sol-0097-stop"
    )
    bad = uplink(seq, "--out", tmp_path / "never")
    assert bad.returncode == 1 and "command 2 comes after the STOP" in bad.stderr


def test_fault_names_the_command_counted_from_one(tmp_path: Path) -> None:
    scenario = tmp_path / "locked.yaml"
    scenario.write_text(
        "scenario: locked\nlength_m: 100.0\nsurfaces:\n  firm:\n    friction: 0.8\n"
        "    modes:\n"
        + "".join(
            f"      {m}: {{cost_factor: 1.0, speed_factor: 1.0}}\n"
            for m in ("DRIVE", "INCHWORM", "SCULL", "WALK")
        )
        + "segments:\n  - {from_m: 0.0, surface: firm}\n"
        "faults:\n  - {kind: locked-wheel, at_m: 1.0, count: null}\n"
    )
    out = tmp_path / "out"
    r = uplink(SEQ / "sol-0001-drive.yaml", "--scenario", scenario, "--out", out, "--no-plot")
    assert r.returncode == 3, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fault"]["command"] == 2  # the TRAVERSE, second command of sol-0001
    failed = next(e for e in read_events(out / "events.jsonl") if e["event"] == "CMD_FAILED")
    assert failed["command"] == 2 and failed["message"].startswith("command 2 TRAVERSE failed")


def test_summary_figures_are_rounded_and_counts_explained(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = uplink(SEQ / "sol-0004-multimode-manual.yaml", "--out", out, "--no-plot")
    assert r.returncode == 0, r.stderr
    text = (out / "summary.json").read_text()
    # No float with more than 3 decimals (3.0000000000000004 was there before).
    long = re.findall(r"-?\d+\.\d{4,}", text)
    assert not long, long[:5]
    s = json.loads(text)
    assert s["distance_m"] == 3.0 and s["energy_j"] == 16746.4
    # Manual commands change mode 4 times (DRIVE, INCHWORM, SCULL, WALK, DRIVE); R* never.
    assert s["rstar_switches"] == 0 and s["commanded_mode_changes"] == 4
    assert set(s["counting"]) >= {"odometer_m", "rstar_switches", "commanded_mode_changes"}
    parts = sum(m["energy_j"] for m in s["by_mode"].values()) + s["stance_changes"]["energy_j"]
    assert parts == pytest.approx(s["energy_j"], abs=0.3)
    assert "0 R* mode switches, 4 commanded mode changes" in r.stdout


def test_no_state_asked_no_state_said(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = uplink(SEQ / "sol-0001-drive.yaml", "--out", out, "--no-plot")
    assert r.returncode == 0, r.stderr
    said = (r.stdout + r.stderr).replace(str(out), "OUT")  # the folder's name holds "state"
    assert "state" not in said.lower() and "cold start" not in said
    assert all(e["event"] != "STATE_LOADED" for e in read_events(out / "events.jsonl"))
    # Asked for one that does not exist yet: said once, as a cold start.
    r2 = uplink(
        SEQ / "sol-0001-drive.yaml", "--out", tmp_path / "b", "--state", tmp_path / "s.json"
    )
    assert r2.returncode == 0 and "cold start" in r2.stderr


def _row(command: int, kind: str, mode: str, odometer: float, energy: float) -> dict[str, str]:
    return {
        "command": str(command),
        "attempt": "0",
        "kind": kind,
        "mode": mode,
        "odometer_m": str(odometer),
        "energy_j": str(energy),
    }


def test_segments_start_where_each_mode_starts() -> None:
    """Golden: unstow, 2 DRIVE steps, a stance change moving the body back, 1 SCULL step."""
    rows = [
        _row(1, "transition", "", 0.1, 1000.0),
        _row(2, "mobility", "DRIVE", 0.2, 1003.0),
        _row(2, "mobility", "DRIVE", 0.3, 1006.0),
        _row(2, "transition", "DRIVE", 0.25, 2000.0),  # the line runs backwards here
        _row(2, "mobility", "SCULL", 0.45, 2230.0),
        _row(3, "mobility", "DRIVE", 0.55, 2233.0),
    ]
    segs = segments(rows)
    assert [(g.mode, g.command, g.start_m, g.start_j, g.end_m, g.steps) for g in segs] == [
        ("DRIVE", 2, 0.1, 1000.0, 0.3, 2),
        ("SCULL", 2, 0.25, 2000.0, 0.45, 1),
        ("DRIVE", 3, 0.45, 2230.0, 0.55, 1),
    ]
    assert segs[1].distance_m == pytest.approx(0.2) and segs[1].energy_j == pytest.approx(230.0)


def test_report_page_is_self_contained_and_readable(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = uplink(SEQ / "sol-0003-multimode.yaml", "--out", out)
    assert r.returncode == 0, r.stderr
    page = (out / "report.html").read_text()
    assert page.startswith("<!DOCTYPE html>")
    assert page.count("src='data:image/png;base64,") == 1  # the plot, inline
    assert not re.search(r"(src|href)=['\"]?(https?:|//)", page)  # nothing fetched
    assert "<script" not in page and "<link" not in page
    assert "16,746.4 J" in page  # thousands separators and units
    assert "0: the sequence completed" in page
    for mode in ("DRIVE", "INCHWORM", "SCULL", "WALK", "posture transitions"):
        assert f"<td>{mode}</td>" in page
    events = read_events(out / "events.jsonl")
    assert f"Events ({len(events):,})" in page
    assert page.count("<tr>") >= len(events)
    assert not re.search(r"\d\.\d{5,}", page)  # no raw floats
