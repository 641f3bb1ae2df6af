"""Physics faults provoked on the PyBullet robot: tip-over, fall, stuck; exit 3 end to end."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
from test_pybullet_terrain import SURF  # the one firm-ground block of these tests

from rstar_exec.executive.faults import PhysicsLimits, check_physics
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet import gaits
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.pybullet.senses import stance_height
from rstar_exec.sim.scenario import load_scenario

GRAPH = load_graph()
DRIVE = GRAPH.mobility_primitive("DRIVE")
RSTAR = str(Path(sys.executable).with_name("rstar"))


def scenario_file(tmp: Path, name: str, feature: str) -> Path:
    path = tmp / f"{name}.yaml"
    path.write_text(
        f"scenario: {name}\nlength_m: 5.0\n{SURF}terrain:\n  x_max_m: 6.0\n"
        f"  features:\n    - {feature}\n"
    )
    return path


def placed(sc, x: float, z_extra: float = 0.0, pitch: float = 0.0) -> PybulletPlant:
    """A plant in the drive stance, its body put at x (on the ground there), at rest."""
    pl = PybulletPlant(sc, GRAPH, 0, posture="DRIVE_STANCE")
    state = pl.world.full_state()
    z = state["base"][2] / math.cos(pitch) + z_extra + 0.01
    state["base"][0:3] = [x, 0.0, z]
    state["base"][3:7] = list(p.getQuaternionFromEuler((0.0, -pitch, 0.0)))
    state["base"][7:13] = [0.0] * 6
    pl.world.set_full_state(state)
    return pl


def test_tip_over_on_a_35_degree_ramp(tmp_path: Path) -> None:
    a = math.radians(35.0)
    sc = load_scenario(
        scenario_file(tmp_path, "steep", "{kind: ramp, at_m: 1.0, length_m: 2.5, angle_deg: 35}")
    )
    pl = placed(sc, 3.0, z_extra=2.0 * math.tan(a), pitch=a)
    out = pl.execute(DRIVE)
    fault = check_physics(out, DRIVE)
    assert fault is not None and fault.kind == "tip-over", fault
    assert fault.details["pitch_rad"] > 0.5
    assert check_physics(out, DRIVE, PhysicsLimits(tilt_rad=0.7)) is None or (
        check_physics(out, DRIVE, PhysicsLimits(tilt_rad=0.7)).kind != "tip-over"
    )


def test_fall_nose_first_into_a_ditch(tmp_path: Path) -> None:
    sc = load_scenario(
        scenario_file(tmp_path, "ditch", "{kind: ditch, at_m: 1.65, width_m: 1.5, depth_m: 0.6}")
    )
    pl = placed(sc, 1.5)  # front wheels over the ditch, rear wheels on the edge's near side
    out = pl.execute(DRIVE)
    fault = check_physics(out, DRIVE)
    assert fault is not None and fault.kind == "fall", fault
    assert fault.details["body_height_m"] < fault.details["stance_height_m"] - 0.2


def test_the_crouched_crawl_on_shaped_ground_is_no_fall(tmp_path: Path) -> None:
    # The crawl walks crouch_m below its posture's stance on shaped ground (footing.py): the
    # fall rule must measure the body against the height the stride commands. Before,
    # every first stride on terrain was a "fall" (the capability sweep's WALK column).
    walk = GRAPH.mobility_primitive("WALK")
    sc = load_scenario(
        scenario_file(tmp_path, "far-log", "{kind: log, at_m: 4.0, diameter_m: 0.1}")
    )
    pl = PybulletPlant(sc, GRAPH, 0, posture=walk.from_posture)
    for _ in range(2):
        out = pl.execute(walk)
        assert out.telemetry.get("footholds_probed", 0.0) > 0  # the probing crawl ran
        assert check_physics(out, walk) is None, check_physics(out, walk)
        assert out.fault is None and out.telemetry["true_distance_m"] > 0.05
    # the stance the rule measures against is the posture's, less the crawl's crouch
    posture = stance_height(np.array(GRAPH.postures[walk.from_posture].joints))
    assert out.observation is not None
    crouch = gaits.Footing((0.0,) * 4, (0.0,) * 4).crouch_m  # 0.15 m since the climb
    assert out.observation.stance_height_m == pytest.approx(posture - crouch, abs=1e-9)


def test_stuck_against_a_wall(tmp_path: Path) -> None:
    sc = load_scenario(
        scenario_file(
            tmp_path,
            "wall",
            "{kind: box, at_m: 1.3, length_m: 1.0, width_m: 3.0, height_m: 0.3}",
        )
    )
    pl = placed(sc, 0.745)  # front wheels (0.463 m ahead of the body) a few cm from the wall
    out = pl.execute(DRIVE)
    out = pl.execute(DRIVE)
    fault = check_physics(out, DRIVE)
    assert fault is not None and fault.kind == "stuck", (fault, out.distance_m)
    # the same scenario, nothing in the way: no fault
    free = PybulletPlant(sc, GRAPH, 0, posture="DRIVE_STANCE").execute(DRIVE)
    assert check_physics(free, DRIVE) is None


def test_stuck_ends_in_a_safe_stop_with_exit_3_and_a_dem_downlink_writes_files(tmp_path):
    wall = scenario_file(
        tmp_path, "wall", "{kind: box, at_m: 1.0, length_m: 1.0, width_m: 3.0, height_m: 0.3}"
    )
    seq = tmp_path / "seq.yaml"
    seq.write_text(
        "sequence: terrain-test\nsol: 1\ndictionary: {name: robosimian, version: 1}\n"
        "start_posture: DRIVE_STANCE\n"
        "commands:\n  - cmd: TRAVERSE\n    args: {distance_m: 0.2, mode: DRIVE}\n"
        "  - cmd: DOWNLINK\n    args: {product: DEM}\n"
        "  - cmd: TRAVERSE\n    args: {distance_m: 1.5, mode: DRIVE}\n"
    )
    out = tmp_path / "out"
    r = subprocess.run(
        [
            RSTAR,
            "uplink",
            str(seq),
            "--scenario",
            str(wall),
            "--plant",
            "pybullet",
            "--out",
            str(out),
            "--no-plot",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 3, r.stderr
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    faults = [e for e in events if e["event"] == "FAULT"]
    assert faults and faults[0]["args"]["kind"] == "stuck"
    assert any(e["event"] == "SAFE_STOP" for e in events)
    down = next(e for e in events if e["event"] == "DOWNLINK")
    assert down["args"]["files"] == ["dem_0001.npy", "dem_0001.png"]
    dem = np.load(out / "dem_0001.npy")
    assert dem.shape == (20, 18) and np.isnan(dem).any() and np.nanmax(dem) > 0.25  # the wall
    assert (out / "dem_0001.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header = (out / "telemetry.csv").read_text().splitlines()[0].split(",")
    assert "obs_pitch_rad_mean" in header and "obs_dem_coverage" in header
