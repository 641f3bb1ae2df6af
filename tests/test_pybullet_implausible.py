"""Physically impossible motion on the PyBullet robot: refused at the door, or faulted (short runs).

Issue 11 §1's cases: a -30 deg and a +30 deg slope and a 1,500 N pull are beyond what the
robot holds, so a scenario file stating them is refused (located, exit 1, nothing
written); the same worlds built on purpose in a program, and a slippery slope inside the
limits through the real CLI, end in an ``implausible-motion`` fault, a safe stop that
holds the robot where it is, exit 3, and no thrown step counted.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from rstar_exec.dictionary import load_dictionary
from rstar_exec.executive import session
from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.telemetry import read_telemetry
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import check_file
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import MODES, Scenario

ROOT = Path(__file__).resolve().parents[1]
RSTAR = [sys.executable, "-c", "from rstar_exec.cli import main; raise SystemExit(main())"]
DRIVE_1M = ROOT / "sequences" / "sol-0001-drive.yaml"
DICT = load_dictionary()
GRAPH = load_graph()


def _world(slope: float = 0.0, force: float = 0.0, friction: float = 0.8, patch: bool = False):
    data: dict = {
        "scenario": "harsh",
        "length_m": 5.0,
        "surfaces": {
            "ground": {
                "friction": friction,
                "modes": {m: {"cost_factor": 1.0, "speed_factor": 1.0} for m in MODES},
            }
        },
        "segments": [{"from_m": 0.0, "surface": "ground", "slope_deg": slope}],
    }
    progress = dict.fromkeys(MODES, -1.0)
    if force:
        data["slips"] = [
            {
                "kind": "pull",
                "at_m": 0.0,
                "force_n": force,
                "duration_s": 60.0,
                "progress": progress,
            }
        ]
    if patch:
        data["slips"] = [{"kind": "patch", "at_m": 0.5, "length_m": 1.0, "progress": progress}]
    return data


def _uplink(tmp: Path, data: dict) -> tuple[subprocess.CompletedProcess, Path, Path]:
    sc = tmp / "harsh.yaml"
    sc.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp / "out"
    r = subprocess.run(
        [*RSTAR, "uplink", str(DRIVE_1M), "--plant", "pybullet", "--scenario", str(sc)]
        + ["--out", str(out), "--no-plot"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return r, sc, out


@pytest.mark.parametrize(
    ("world", "rule", "field"),
    [
        ({"slope": -30.0}, "scenario-beyond-capability", "slope_deg"),
        ({"slope": 30.0}, "scenario-beyond-capability", "slope_deg"),
        ({"force": 1500.0}, "scenario-beyond-capability", "force_n"),
        ({"patch": True}, "scenario-plant-unsupported", "kind"),
    ],
)
def test_beyond_the_robot_is_refused_at_the_door(
    tmp_path: Path, world: dict, rule: str, field: str
) -> None:
    r, sc, out = _uplink(tmp_path, _world(**world))
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    line = next(ln for ln in r.stderr.splitlines() if f"error[{rule}]" in ln)
    # located on the offending key's line of the file
    where, lineno = line.split(":")[0], int(line.split(":")[1])
    assert where == str(sc)
    assert sc.read_text().splitlines()[lineno - 1].strip().startswith(f"{field}:") or (
        field in sc.read_text().splitlines()[lineno - 1]
    )
    assert not out.exists()  # nothing written


def _counted_steps_within_bounds(out: Path) -> None:
    """Every step's counted distance lies inside its primitive's physical bound."""
    from rstar_exec.executive.faults import motion_bound
    from rstar_exec.sim.pybullet.kinematics import posture_shift_m

    prev = 0.0
    for row in read_telemetry(out / "telemetry.csv"):
        prim = GRAPH.primitives[row["primitive"]]
        geometry = 0.0
        if prim.kind == "transition":
            geometry = posture_shift_m(
                np.array(GRAPH.postures[prim.from_posture].joints),
                np.array(GRAPH.postures[prim.to_posture].joints),
            )
        b = motion_bound(prim.kind, prim.distance_m, prim.duration_s, geometry)
        step = float(row["odometer_m"]) - prev
        assert -b.back_m <= step <= b.forward_m, (row["primitive"], step)
        prev = float(row["odometer_m"])


def test_slippery_slope_inside_the_limits_faults_through_the_cli(tmp_path: Path) -> None:
    # friction 0.1 on -10 deg: tan 10 deg = 0.18 > 0.1, so nothing can hold the robot and
    # the first transition slides tens of metres (about 50 m in its 12 s)
    r, _, out = _uplink(tmp_path, _world(slope=-10.0, friction=0.1))
    assert r.returncode == 3, r.stdout + r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fault"]["kind"] == "implausible-motion"
    events = read_events(out / "events.jsonl")
    assert events[-1]["event"] in ("SAFE_STOP", "SEQUENCE_COMPLETE") or any(
        e["event"] == "SAFE_STOP" for e in events
    )
    stop = next(e for e in events if e["event"] == "SAFE_STOP")
    assert stop["args"]["fault"] == "implausible-motion"
    assert stop["args"]["reached_safe_posture"] is False and "held" in stop["args"]["problem"]
    assert abs(summary["distance_m"]) < 1.0  # the slide is not counted
    _counted_steps_within_bounds(out)


@pytest.mark.parametrize(
    ("world", "first"),
    [
        ({"slope": -30.0}, "UNSTOW"),  # slides ~45 m down while rising off the sled
        ({"slope": 30.0}, None),  # the drive steps roll back beyond the slide allowance
        ({"force": 1500.0}, "UNSTOW"),  # dragged hundreds of metres
    ],
)
def test_the_issues_worlds_fault_on_their_first_impossible_step(
    tmp_path: Path, world: dict, first: str | None
) -> None:
    # built in a program on purpose (the types allow them; only a file is refused)
    harsh = Scenario.model_validate(_world(**world))
    plan = check_file(DRIVE_1M, DICT, GRAPH).plan
    assert plan is not None
    req = session.SolRequest(
        sequence_sha256=session.file_sha256(DRIVE_1M),
        plant="pybullet",
        scenario="harsh",
        seed=0,
        out_dir=tmp_path / "out",
        state_path=None,
        plot=False,
    )
    report = session.run_sol(
        plan=plan,
        dictionary=DICT,
        graph=GRAPH,
        request=req,
        loaded=session.open_state(None, DICT.sha256),
        make_plant=lambda s, posture: PybulletPlant(harsh, GRAPH, s, posture=posture),
    )
    assert report.exit_code == 3
    fault = report.summary["fault"]
    assert fault["kind"] == "implausible-motion"
    events = read_events(tmp_path / "out" / "events.jsonl")
    faults = [e for e in events if e["event"] == "FAULT"]
    assert len(faults) == 1  # the first impossible step; nothing after it believed
    if first is not None:
        assert faults[0]["args"]["details"]["primitive"] == first
    assert not any(e["event"] == "MODE_SWITCH" for e in events)  # R* fed nothing absurd
    assert any(e["event"] == "SAFE_STOP" for e in events)
    assert abs(report.summary["distance_m"]) < 1.0
    _counted_steps_within_bounds(tmp_path / "out")


def test_pulls_due_in_one_step_act_one_after_another() -> None:
    # one rope: two pulls due at once never add up (summed, 700 N threw a scull 6 m back)
    data = _world(force=300.0)
    data["slips"].append({**data["slips"][0], "at_m": 0.0, "duration_s": 2.0})
    pl = PybulletPlant(Scenario.model_validate(data), GRAPH, 0, posture="DRIVE_STANCE")
    (a0, b0, f0), (a1, b1, f1) = pl._pull(0.1)
    assert (a0, b0, f0) == (0.0, 60.0, 300.0)
    assert (a1, b1) == (60.0, 62.0)


def _motion(prim):  # noqa: ANN001, ANN202 - the plant's own motion for a primitive
    from rstar_exec.sim.scenario import load_scenario

    pl = PybulletPlant.__new__(PybulletPlant)
    pl.graph = GRAPH
    pl.scenario = load_scenario("flat")  # a plane: the motions are the graph postures'
    motion, _ = PybulletPlant._motion(pl, prim)
    return motion


@pytest.mark.parametrize("name", sorted(GRAPH.primitives))
def test_every_primitive_runs_its_graph_duration(name: str) -> None:
    # the settle is inside the primitive: the physics takes what the graph says
    prim = GRAPH.primitives[name]
    assert _motion(prim).duration_s == pytest.approx(prim.duration_s, rel=1e-9)


@pytest.mark.slow
def test_every_primitive_takes_its_graph_duration_on_physics() -> None:
    from rstar_exec.sim.scenario import load_scenario

    flat = load_scenario("flat")
    for prim in GRAPH.primitives.values():
        pl = PybulletPlant(flat, GRAPH, 0, posture=prim.from_posture)
        out = pl.execute(prim)
        assert out.fault is None, prim.name
        assert out.duration_s == pytest.approx(prim.duration_s, rel=0.05), prim.name
        assert pl.time_s == pytest.approx(prim.duration_s, rel=0.05)
