"""Seed 002's slip-recovery sol on the PyBullet robot through the real CLI (slow: ~20 s)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SEQUENCE = ROOT / "benchmarks" / "data" / "pybullet-slip-rope.yaml"
RSTAR = [sys.executable, "-c", "from rstar_exec.cli import main; raise SystemExit(main())"]


@pytest.mark.slow
def test_rope_pull_makes_rstar_leave_driving_inchworm_and_come_back(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = subprocess.run(
        [
            *RSTAR,
            "uplink",
            str(SEQUENCE),
            "--plant",
            "pybullet",
            "--scenario",
            "slip-rope",
            "--out",
            str(out),
            "--no-plot",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    events = [json.loads(line) for line in (out / "events.jsonl").open()]
    switches = [e["args"] for e in events if e["event"] == "MODE_SWITCH"]
    first = switches[0]
    # it leaves DRIVE for the cheapest limb mode by C-bar (sculling, in this simulation),
    # which slips under the pull too; inch-worming, whose held pair keeps progressing, follows
    assert (first["from_mode"], first["to_mode"]) == ("DRIVE", "SCULL")
    assert any(s["to_mode"] == "INCHWORM" for s in switches)
    # the first pull acts from 0.9 m and drags the driving robot back before R* switches
    assert 0.5 <= first["odometer_m"] <= 1.0  # the sol odometer (0.805 m on seed 0)
    assert any(e["event"] == "RETURN_TO_REFERENCE" for e in events)
    assert switches[-1]["to_mode"] == "DRIVE"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["distance_m"] >= 3.0
