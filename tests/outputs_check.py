"""Checks of an uplink output folder shared by the surrogate and PyBullet tests (not a test file).

``check_one_odometer`` holds every distance of events.jsonl, telemetry.csv and
summary.json to one odometer: the sol's, from its start.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.telemetry import read_telemetry

ROOT = Path(__file__).resolve().parents[1]
SEQ = ROOT / "sequences"
RSTAR = [str(Path(sys.executable).with_name("rstar"))]
MM = 5e-4  # the summary rounds distances to the millimetre


def uplink(*args: str | Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the real ``rstar uplink`` (plant as given; surrogate when none is)."""
    plant = () if "--plant" in map(str, args) else ("--plant", "surrogate")
    return subprocess.run(
        [*RSTAR, "uplink", *map(str, args), *plant],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def vv_smoke(out: Path, *extra: str) -> subprocess.CompletedProcess:
    """Run a small real ``rstar vv run ci-smoke`` (8 runs, in-process) into ``out``."""
    return subprocess.run(
        [*RSTAR, "vv", "run", "ci-smoke", "--runs", "8", "--workers", "1", "--out", str(out)]
        + list(extra),
        capture_output=True,
        text=True,
        timeout=300,
    )


def sequence_file(tmp: Path, body: str, name: str = "sol-0098-outputs") -> Path:
    """Write a sequence YAML with the given commands."""
    path = tmp / f"{name}.yaml"
    path.write_text(
        f"sequence: {name}\nsol: 98\ndictionary: {{name: robosimian, version: 1}}\n"
        f"commands:\n{body}"
    )
    return path


def check_one_odometer(out: Path) -> int:
    """Assert that events, telemetry and summary report distances on one odometer.

    Returns:
        The number of R* switches checked (the caller wants at least one).
    """
    summary = json.loads((out / "summary.json").read_text())
    events = read_events(out / "events.jsonl")
    rows = read_telemetry(out / "telemetry.csv")
    assert "odometer_m" in rows[0] and "distance_m" not in rows[0]
    completed = {
        e["command"]: e["args"]["odometer_m"] for e in events if e["event"] == "CMD_COMPLETED"
    }
    # Each completed command's odometer is the last telemetry row up to it.
    for command, odometer in completed.items():
        mine = [r for r in rows if int(r["command"]) <= command]
        if mine:
            assert float(mine[-1]["odometer_m"]) == pytest.approx(odometer, abs=1e-6)
    switches = [e for e in events if e["event"] == "MODE_SWITCH"]
    assert len(switches) == len(summary["switches"]) == summary["rstar_switches"]
    for ev, sw in zip(switches, summary["switches"], strict=True):
        a = ev["args"]
        assert ev["command"] == sw["command"]
        assert a["odometer_m"] == pytest.approx(sw["odometer_m"], abs=MM)
        # The unit step whose cost made R* switch is a telemetry row at that odometer.
        hits = [
            r
            for r in rows
            if r["kind"] == "mobility"
            and int(r["command"]) == ev["command"]
            and float(r["odometer_m"]) == pytest.approx(a["odometer_m"], abs=1e-6)
        ]
        assert hits, f"no telemetry row at odometer {a['odometer_m']}"
        # traverse_m counts from where the command's first unit step started.
        first = next(
            k
            for k, r in enumerate(rows)
            if int(r["command"]) == ev["command"] and r["kind"] == "mobility"
        )
        start = float(rows[first - 1]["odometer_m"]) if first > 0 else 0.0
        assert a["traverse_m"] == pytest.approx(a["odometer_m"] - start, abs=1e-6)
        assert f"odometer {a['odometer_m']:.3f} m" in ev["message"]
    for name in ("LATCH_RELEASE", "RETURN_TO_REFERENCE"):
        for ev in (e for e in events if e["event"] == name):
            assert any(
                ev["args"]["odometer_m"] == pytest.approx(s["odometer_m"], abs=MM)
                for s in summary["switches"]
            )
    end = next((e for e in events if e["event"] == "SEQUENCE_COMPLETE"), None)
    if end is not None:
        assert end["args"]["odometer_m"] == pytest.approx(summary["distance_m"], abs=MM)
    assert float(rows[-1]["odometer_m"]) == pytest.approx(summary["distance_m"], abs=MM)
    return len(switches)
