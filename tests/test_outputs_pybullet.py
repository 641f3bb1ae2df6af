"""One odometer on the physics robot, whose stance changes move the body (about 6 s).

On PyBullet unstowing shifts the body about 0.1 m before the TRAVERSE starts, so an
odometer counted from the TRAVERSE's start and the sol's odometer differ there: the
case where events and summary once disagreed (0.709 m against 0.805 m).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from outputs_check import check_one_odometer, sequence_file, uplink

from rstar_exec.executive.eventlog import read_events

BODY = (
    "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n"
    "  - cmd: TRAVERSE\n    args: {distance_m: 1.0, mode: DRIVE}\n"
)


def test_one_odometer_on_pybullet(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = uplink(
        sequence_file(tmp_path, BODY),
        "--plant",
        "pybullet",
        "--scenario",
        "slip-rope",
        "--out",
        out,
        "--no-plot",
    )
    assert r.returncode == 0, r.stderr
    assert "pybullet build time" not in r.stdout + r.stderr
    assert check_one_odometer(out) >= 1
    events = read_events(out / "events.jsonl")
    unstowed = next(e for e in events if e["event"] == "CMD_COMPLETED")["args"]["odometer_m"]
    assert abs(unstowed) > 0.01  # the stance change moved the body: the two counts differ
    switch = next(e for e in events if e["event"] == "MODE_SWITCH")["args"]
    assert switch["odometer_m"] - switch["traverse_m"] == pytest.approx(unstowed, abs=1e-6)
