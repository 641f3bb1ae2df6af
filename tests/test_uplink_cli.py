"""End-to-end `rstar uplink` on the surrogate: real subprocesses, real files, real scenarios."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.telemetry import read_telemetry
from rstar_exec.feasibility_graph import load_graph

ROOT = Path(__file__).resolve().parents[1]
SEQ = ROOT / "sequences"
RSTAR = [str(Path(sys.executable).with_name("rstar"))]

FIRM = """
  firm:
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
"""


def uplink(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run the real CLI, on the surrogate plant unless a ``--plant`` is given.

    The default plant of ``rstar uplink`` is PyBullet; these end-to-end tests run on the
    fast surrogate and say so explicitly (one default-plant run below).
    """
    plant = () if "--plant" in map(str, args) else ("--plant", "surrogate")
    return subprocess.run(
        [*RSTAR, "uplink", *map(str, args), *plant],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
    )


def scenario_file(
    tmp: Path, name: str, faults: str = "", slips: str = "", surfaces: str = FIRM
) -> Path:
    """Write a scenario YAML (firm ground plus the given faults/slips)."""
    text = (
        f"scenario: {name}\nlength_m: 100.0\nsurfaces:{surfaces}segments:\n"
        f"  - {{from_m: 0.0, surface: firm}}\n"
    )
    if faults:
        text += f"faults:\n{faults}"
    if slips:
        text += f"slips:\n{slips}"
    path = tmp / f"{name}.yaml"
    path.write_text(text)
    return path


def sequence_file(tmp: Path, body: str, name: str = "sol-0099-test", budgets: str = "") -> Path:
    """Write a sequence YAML with the given commands."""
    text = (
        f"sequence: {name}\nsol: 99\ndictionary: {{name: robosimian, version: 1}}\n"
        f"{budgets}commands:\n{body}"
    )
    path = tmp / f"{name}.yaml"
    path.write_text(text)
    return path


def outputs(out: Path) -> tuple[dict, list[dict]]:
    """Read the summary and the events of a run."""
    return json.loads((out / "summary.json").read_text()), read_events(out / "events.jsonl")


def names(events: list[dict]) -> list[str]:
    """Event names in order."""
    return [e["event"] for e in events]


def test_clean_sol_completes_with_every_output(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = uplink(SEQ / "sol-0001-drive.yaml", "--out", out, "--seed", "3")
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    summary, events = outputs(out)
    assert summary["status"] == "completed"
    assert summary["distance_m"] >= 3.0
    assert summary["commands_uplinked"] == 3
    assert summary["commands_per_m"] == pytest.approx(3 / summary["distance_m"])
    assert summary["rstar_switches"] == 0  # firm ground: latched on DRIVE
    assert summary["commanded_mode_changes"] == 0
    # No --state: no state event and no word about one on the terminal.
    assert "STATE_LOADED" not in names(events) and "cold start" not in r.stderr
    assert names(events)[0] == "SEQUENCE_STARTED"
    assert names(events)[-1] == "SEQUENCE_COMPLETE"
    assert names(events).count("CMD_COMPLETED") == 3
    assert [e["seq"] for e in events] == list(range(len(events)))
    rows = read_telemetry(out / "telemetry.csv")
    mobility = [r for r in rows if r["kind"] == "mobility"]
    assert len(mobility) == summary["unit_steps"] == 30
    assert {r["mode"] for r in mobility} == {"DRIVE"}
    assert all(r["q_DRIVE"] and r["lb_WALK"] for r in mobility)
    assert float(rows[-1]["energy_j"]) == pytest.approx(summary["energy_j"], abs=0.05)
    assert (out / "energy_vs_distance.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "sol 1 command 1/3" in r.stderr and "command 3/3" in r.stderr  # progress: first, last


def test_slip_sol_leaves_drive_and_returns(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = uplink(SEQ / "sol-0001-drive.yaml", "--scenario", "slip-rope-noisy", "--out", out)
    assert r.returncode == 0, r.stderr
    summary, events = outputs(out)
    switches = summary["switches"]
    assert switches[0]["from_mode"] == "DRIVE" and switches[0]["to_mode"] != "DRIVE"
    assert 0.9 <= switches[0]["odometer_m"] <= 1.5  # the rope pulls start at 0.9 m
    assert switches[-1]["to_mode"] == "DRIVE"  # back to the reference
    n = names(events)
    assert n.count("LATCH_RELEASE") >= 1 and n.count("RETURN_TO_REFERENCE") >= 1
    switch = next(e for e in events if e["event"] == "MODE_SWITCH")
    assert set(switch["args"]["q"]) == {"DRIVE", "INCHWORM", "SCULL", "WALK"}
    assert switch["args"]["q"][switch["args"]["to_mode"]] < switch["args"]["q"]["DRIVE"]
    bounds = load_graph().lower_bounds()  # eq. 16: the cheapest limb mode by C-bar
    assert (
        summary["by_mode"][min(("INCHWORM", "SCULL", "WALK"), key=bounds.__getitem__)]["steps"] >= 1
    )


def test_ideal_slip_returns_after_the_forgetting_distance(tmp_path: Path) -> None:
    """Ideal odometry: one release at the first pull, one return ~7 inch-worm steps later.

    (alpha 0.1, lambda 750 J/m, delta 5000 J/m: the dictionary defaults; README, dictionary.)
    """
    body = (
        "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n"
        "  - cmd: TRAVERSE\n    args: {distance_m: 6.0, mode: DRIVE}\n"
    )
    out = tmp_path / "out"
    r = uplink(sequence_file(tmp_path, body), "--scenario", "slip-rope", "--out", out, "--no-plot")
    assert r.returncode == 0, r.stderr
    summary, _ = outputs(out)
    (leave, back) = summary["switches"]
    # eq. 16: of the modes in the active set (all limb modes: the pulled step costs more
    # than any of their C-bar), the one with the lowest C-bar; on the PyBullet-calibrated
    # graph that is sculling (seed 002's robot: inch-worming)
    bounds = load_graph().lower_bounds()
    limb = min(("INCHWORM", "SCULL", "WALK"), key=bounds.__getitem__)
    assert (leave["from_mode"], leave["to_mode"]) == ("DRIVE", limb)
    assert (back["from_mode"], back["to_mode"]) == (limb, "DRIVE")
    assert 0.9 <= leave["odometer_m"] <= 1.0
    inch = summary["by_mode"][limb]
    assert 5 <= inch["steps"] <= 10 and back["odometer_m"] - leave["odometer_m"] > 1.0


def test_invalid_sequence_refused_nothing_written(tmp_path: Path) -> None:
    seq = sequence_file(tmp_path, "  - cmd: TRAVERSE\n    args: {distance_m: 500.0, mode: FLY}\n")
    out = tmp_path / "out"
    state = tmp_path / "state.json"
    r = uplink(seq, "--out", out, "--state", state)
    assert r.returncode == 1
    assert "error[" in r.stderr and "Traceback" not in r.stderr
    assert f"{seq}:" in r.stderr and "FLY" in r.stderr
    assert not out.exists() and not state.exists()


FAULT_CASES = {
    "nan-odometry": ("    - {kind: nan-odometry, at_m: 0.5, count: 1}\n", "", "bad-measurement"),
    "nan-power": ("    - {kind: nan-power, at_m: 0.3, count: 1}\n", "", "bad-measurement"),
    "locked-wheel": ("    - {kind: locked-wheel, at_m: 1.0, count: null}\n", "", "primitive-fault"),
    "joint-tracking": (
        "    - {kind: joint-tracking, at_m: 0.7, count: 1}\n",
        "",
        "primitive-fault",
    ),
    "no-progress": (
        "",
        "  - {kind: patch, at_m: 1.0, length_m: 50.0, progress: "
        "{DRIVE: 0.0, INCHWORM: 0.0, SCULL: 0.0, WALK: 0.0}}\n",
        "no-progress",
    ),
}


@pytest.mark.parametrize("case", sorted(FAULT_CASES))
def test_fault_stops_safely_exit_3(tmp_path: Path, case: str) -> None:
    faults, slips, kind = FAULT_CASES[case]
    sc = scenario_file(tmp_path, case, faults=faults.replace("    - ", "  - "), slips=slips)
    out = tmp_path / "out"
    state = tmp_path / "state.json"
    r = uplink(SEQ / "sol-0001-drive.yaml", "--scenario", sc, "--out", out, "--state", state)
    assert r.returncode == 3, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    summary, events = outputs(out)
    assert summary["status"] == "faulted" and summary["fault"]["kind"] == kind
    assert summary["final_state"]["posture"] == "STOWED"
    n = names(events)
    assert n[-3:] == ["CMD_FAILED", "POSTURE_REACHED", "SAFE_STOP"] or n[-2:] == [
        "CMD_FAILED",
        "SAFE_STOP",
    ]
    assert "FAULT" in n and "SEQUENCE_COMPLETE" not in n
    assert n.count("CMD_COMPLETED") == 1  # the rest of the sol skipped
    assert summary["commands_failed"] == 1
    safe = events[-1]["args"]
    assert safe["reached_safe_posture"] is True
    saved = json.loads(state.read_text())["payload"]["checkpoint"]
    assert saved["status"] == "faulted" and saved["stop_reason"]


def _budget_scenario(tmp: Path, cost: float, speed: float) -> Path:
    dear = FIRM.replace(
        "DRIVE: {cost_factor: 1.0, speed_factor: 1.0}",
        f"DRIVE: {{cost_factor: {cost}, speed_factor: {speed}}}",
    )
    return scenario_file(tmp, "dear", surfaces=dear)


@pytest.mark.parametrize(
    ("budgets", "cost", "speed", "kind"),
    [
        # estimate 2,026 J (nominal) < 2,200 J < 1,934 J of transitions + 3 m x 4 x 30.8 J/m
        ("budgets: {energy_j: 2200.0}\n", 4.0, 1.0, "energy-budget"),
        ("budgets: {duration_s: 110.0}\n", 1.0, 0.5, "time-budget"),
    ],
)
def test_budget_overrun_is_a_fault(
    tmp_path: Path, budgets: str, cost: float, speed: float, kind: str
) -> None:
    body = (
        "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n"
        "  - cmd: TRAVERSE\n    args: {distance_m: 3.0, mode: DRIVE}\n"
    )
    seq = sequence_file(tmp_path, body, budgets=budgets)
    out = tmp_path / "out"
    r = uplink(
        seq, "--scenario", _budget_scenario(tmp_path, cost, speed), "--out", out, "--no-plot"
    )
    assert r.returncode == 3, r.stdout + r.stderr
    summary, events = outputs(out)
    assert summary["fault"]["kind"] == kind
    assert summary["final_state"]["posture"] == "STOWED"
    assert events[-1]["event"] == "SAFE_STOP"


def test_learned_bounds_persist_and_foreign_state_is_refused(tmp_path: Path) -> None:
    state = tmp_path / "state.json"
    r1 = uplink(
        SEQ / "sol-0001-drive.yaml",
        "--scenario",
        "slip-rope-noisy",
        "--state",
        state,
        "--out",
        tmp_path / "a",
        "--no-plot",
    )
    assert r1.returncode == 0, r1.stderr
    learned = json.loads(state.read_text())["payload"]["lower_bounds"]
    assert learned["DRIVE"] < 30.8  # eq. 19 lowered it
    r2 = uplink(SEQ / "sol-0001-drive.yaml", "--state", state, "--out", tmp_path / "b", "--no-plot")
    assert r2.returncode == 0
    first = json.loads((tmp_path / "b" / "events.jsonl").read_text().splitlines()[0])
    assert first["event"] == "STATE_LOADED"
    assert first["args"]["lower_bounds"] == learned  # C̄ carried from sol to sol
    # A state written for another dictionary: refused with an event, cold start, kept aside.
    doc = json.loads(state.read_text())
    doc["payload"]["dictionary"]["sha256"] = "0" * 64
    import hashlib

    from rstar_exec.executive.state import canonical_json

    doc["sha256"] = hashlib.sha256(canonical_json(doc["payload"])).hexdigest()
    state.write_text(json.dumps(doc))
    foreign = state.read_bytes()
    r3 = uplink(SEQ / "sol-0001-drive.yaml", "--state", state, "--out", tmp_path / "c", "--no-plot")
    assert r3.returncode == 0 and "Traceback" not in r3.stderr
    assert "refused" in r3.stderr and "dictionary" in r3.stderr
    events = read_events(tmp_path / "c" / "events.jsonl")
    assert events[0]["event"] == "STATE_REFUSED"
    assert events[0]["args"]["code"] == "foreign-dictionary"
    assert events[1]["args"]["lower_bounds"]["DRIVE"] == 30.8  # cold start
    assert (tmp_path / "state.json.refused").read_bytes() == foreign


def test_unknown_scenario_refused_nothing_written(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = uplink(
        SEQ / "sol-0001-drive.yaml", "--scenario", "moon-dust", "--out", out, "--seed", str(2**62)
    )
    assert r.returncode == 1 and "scenario-unknown" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()


def test_huge_seed_runs(tmp_path: Path) -> None:
    r = uplink(
        SEQ / "sol-0001-drive.yaml",
        "--seed",
        str(2**63 - 1),
        "--state",
        tmp_path / "s.json",
        "--out",
        tmp_path / "o",
        "--no-plot",
    )
    assert r.returncode == 0, r.stderr


def test_corrupt_state_is_refused_not_a_traceback(tmp_path: Path) -> None:
    state = tmp_path / "state.json"
    state.write_text('{"format": "rstar-exec/onboard-state", "version": 1, "sha2')
    r = uplink(SEQ / "sol-0001-drive.yaml", "--state", state, "--out", tmp_path / "o", "--no-plot")
    assert r.returncode == 0 and "Traceback" not in r.stderr
    events = read_events(tmp_path / "o" / "events.jsonl")
    assert events[0]["event"] == "STATE_REFUSED" and events[0]["args"]["code"] == "not-json"


def test_out_dir_with_a_run_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "o"
    assert uplink(SEQ / "sol-0001-drive.yaml", "--out", out, "--no-plot").returncode == 0
    before = (out / "events.jsonl").read_bytes()
    r = uplink(SEQ / "sol-0001-drive.yaml", "--out", out, "--no-plot")
    assert r.returncode == 1 and "already holds a run" in r.stderr
    assert (out / "events.jsonl").read_bytes() == before


def test_default_out_dir_is_fresh_and_named(tmp_path: Path) -> None:
    r = uplink(SEQ / "sol-0001-drive.yaml", "--no-plot", cwd=tmp_path)
    assert r.returncode == 0
    made = [p for p in tmp_path.iterdir() if p.name.startswith("uplink-sol-0001-drive-")]
    assert len(made) == 1 and str(made[0].name) in r.stdout
    assert (made[0] / "summary.json").exists()


def _long_sequence(tmp: Path, n: int) -> Path:
    body = "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n" + "".join(
        "  - cmd: TRAVERSE\n    args: {distance_m: 0.3, mode: DRIVE}\n" for _ in range(n)
    )
    return sequence_file(tmp, body, name="sol-0098-long")


def test_kill_and_resume_matches_uninterrupted(tmp_path: Path) -> None:
    seq = _long_sequence(tmp_path, 120)
    sc = "slip-rope-noisy"
    ref_out, ref_state = tmp_path / "ref", tmp_path / "ref-state.json"
    r = uplink(
        seq, "--scenario", sc, "--seed", "7", "--state", ref_state, "--out", ref_out, "--no-plot"
    )
    assert r.returncode == 0, r.stderr
    reference = json.loads((ref_out / "summary.json").read_text())

    out, state = tmp_path / "run", tmp_path / "state.json"
    proc = subprocess.Popen(
        [
            *RSTAR,
            "uplink",
            str(seq),
            "--plant",
            "surrogate",
            "--scenario",
            sc,
            "--seed",
            "7",
            "--state",
            str(state),
            "--out",
            str(out),
            "--no-plot",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    killed_at = None
    deadline = time.monotonic() + 60
    log = out / "events.jsonl"
    # Kill once the log shows 30 completed commands (off a terminal the progress display
    # prints only every few seconds, so the log is the clock here).
    while proc.poll() is None and time.monotonic() < deadline:
        done = log.read_bytes().count(b'"CMD_COMPLETED"') if log.exists() else 0
        if done >= 30:
            os.kill(proc.pid, signal.SIGKILL)
            killed_at = done
            break
        time.sleep(0.002)
    proc.wait(timeout=30)
    assert killed_at is not None and proc.returncode == -signal.SIGKILL
    assert not (out / "summary.json").exists()  # it really died mid-sequence
    before = (out / "events.jsonl").read_bytes()
    ck = json.loads(state.read_text())["payload"]["checkpoint"]
    assert ck["status"] == "running" and 0 < ck["next_index"] < 121

    # Output paths never come from the state: without --out the resume is refused,
    # naming the folder; with another --out too (nothing moves, the state is unchanged).
    held = state.read_bytes()
    for extra in ((), ("--out", str(tmp_path / "elsewhere"))):
        r = uplink(seq, "--scenario", sc, "--seed", "7", "--state", state, "--no-plot", *extra)
        assert r.returncode == 1 and f"--out {out}" in r.stderr, r.stderr
        assert state.read_bytes() == held and not (tmp_path / "elsewhere").exists()

    r2 = uplink(seq, "--scenario", sc, "--seed", "7", "--state", state, "--out", out, "--no-plot")
    assert r2.returncode == 0, r2.stderr
    assert f"resumed at command {ck['next_index'] + 1}" in r2.stderr  # counted from 1
    resumed = json.loads((out / "summary.json").read_text())  # same folder, named again
    assert resumed == reference
    after = (out / "events.jsonl").read_bytes()
    assert after.startswith(before[: before.rfind(b"\n") + 1])  # the log only grew
    events = read_events(out / "events.jsonl")
    assert "RESUMED" in names(events)
    done = {e["command"] for e in events if e["event"] == "CMD_COMPLETED"}
    assert done == set(range(1, 122)) and resumed["commands_executed"] == 121
    final = json.loads(state.read_text())["payload"]
    assert final["lower_bounds"] == json.loads(ref_state.read_text())["payload"]["lower_bounds"]


def test_default_plant_is_pybullet(tmp_path: Path) -> None:
    """One short physics run with no --plant: the default plant is the PyBullet robot."""
    seq = sequence_file(
        tmp_path,
        "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n"
        "  - cmd: TRAVERSE\n    args: {distance_m: 0.2, mode: DRIVE}\n",
    )
    out = tmp_path / "out"
    r = subprocess.run(
        [*RSTAR, "uplink", str(seq), "--out", str(out), "--no-plot"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    summary, _ = outputs(out)
    # PyBullet's C banner at import is silenced (it used to land in the output).
    assert "pybullet build time" not in r.stdout + r.stderr
    assert summary["plant"] == "pybullet" and summary["distance_m"] >= 0.19
    # transitions at the calibrated graph's kJ scale, not the surrogate's exact figures
    assert summary["energy_j"] > 1000.0


@pytest.mark.slow
def test_pybullet_plant_through_uplink(tmp_path: Path) -> None:
    seq = sequence_file(tmp_path, "  - cmd: TRAVERSE\n    args: {distance_m: 0.3, mode: DRIVE}\n")
    out = tmp_path / "out"
    r = uplink(seq, "--plant", "pybullet", "--out", out, "--no-plot")
    assert r.returncode in (0, 3), r.stderr
    assert "Traceback" not in r.stderr
    summary, events = outputs(out)
    assert summary["plant"] == "pybullet"
    if r.returncode == 0:
        assert summary["distance_m"] >= 0.3
    else:
        assert events[-1]["event"] == "SAFE_STOP"
