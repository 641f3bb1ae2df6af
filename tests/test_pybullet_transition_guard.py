"""The plant's in-primitive guards on PyBullet: a transition off its anchor, a robot off the map.

Real physics. The failing case is the plant as train-shoal's perturbed episode 8 left it
just before its HIGH_TO_DRIVE (``tests/data/train_shoal_high_to_drive.json``, a
``PybulletPlant.snapshot``): unguarded, that transition turns the body about a rear wheel
until the front-left wheel runs off the terrain map and the body tips.
"""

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

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.pybullet.transition_guard import GUARD_KINDS, edge_distance, load_limits
from rstar_exec.sim.scenario import load_scenario

GRAPH = load_graph()
DATA = Path(__file__).with_name("data") / "train_shoal_high_to_drive.json"
RSTAR = str(Path(sys.executable).with_name("rstar"))
WHEELS = (7, 15, 23, 31)


def _pose(pl: PybulletPlant) -> tuple[np.ndarray, float, float, float]:
    pos, orn = pl.world.base_pose()
    roll, pitch, yaw = p.getEulerFromQuaternion(orn)
    return pos, roll, pitch, yaw


def _wheels_xy(pl: PybulletPlant) -> np.ndarray:
    w = pl.world
    return np.array(
        [s[4][:2] for s in p.getLinkStates(w.robot, list(WHEELS), physicsClientId=w.cid)]
    )


def _placed(sc, posture: str, x: float, y: float = 0.0, yaw: float = 0.0) -> PybulletPlant:
    """A plant in ``posture``, its body put at (x, y) heading ``yaw`` on flat ground, at rest."""
    pl = PybulletPlant(sc, GRAPH, 0, posture=posture)
    state = pl.world.full_state()
    state["base"][0:2] = [x, y]
    state["base"][3:7] = list(p.getQuaternionFromEuler((0.0, 0.0, yaw)))
    state["base"][7:13] = [0.0] * 6
    pl.world.set_full_state(state)
    return pl


def _shoal_failing() -> tuple[PybulletPlant, object]:
    d = json.loads(DATA.read_text())
    sc = load_scenario("train-shoal", plant="pybullet")
    pl = PybulletPlant(sc, GRAPH, 0, posture=d["snapshot"]["posture"])
    pl.restore(d["snapshot"])
    return pl, GRAPH.primitives[d["primitive"]]


@pytest.mark.slow
def test_the_failing_shoal_transition_stops_early_level_and_still() -> None:
    # unguarded (the guards record, never trip): the late joint-tracking fault, tipped
    pl, prim = _shoal_failing()
    pl.guard_check = False
    start, _, _, _ = _pose(pl)
    free = pl.execute(prim)
    end_free, _, _, _ = _pose(pl)
    assert free.fault == "joint-tracking" and free.telemetry["tilt_rad"] > 0.35
    free_drift = float(np.hypot(*(end_free - start)[:2]))
    # guarded: stopped where a wheel reached the map's margin, limbs held, brakes on
    pl, prim = _shoal_failing()
    out = pl.execute(prim)
    pos, roll, pitch, _ = _pose(pl)
    assert out.fault in GUARD_KINDS and out.fault == "off-map", out.fault
    assert out.telemetry["guard_trip_s"] < 5.0  # of the 6 s transition (it tipped at ~5.8 s)
    # level but for the ramp's foot (pitch ~0.09; unguarded it ended at roll -0.22, pitch 0.25)
    assert abs(roll) < 0.1 and abs(pitch) < 0.15
    assert out.telemetry["tilt_rad"] < 0.15
    drift = float(np.hypot(*(pos - start)[:2]))
    assert drift < 0.6 * free_drift, (drift, free_drift)
    # held from the trip on: it settles onto its loaded diagonal (FR and RL wheels; measured
    # 0.13 m) and rocks there; unguarded it slid another ~0.6 m and tipped
    guard = pl.last_guard
    assert guard is not None
    tr = np.array(guard.trace)
    after = tr[tr[:, 0] >= guard.fault_t_s, 1:3]
    assert len(after) > 10 and float(np.hypot(*(after - after[0]).T).max()) < 0.25
    assert edge_distance(_wheels_xy(pl), pl.world.terrain.hmap) > 0.0  # still on the map
    assert pl.posture == prim.from_posture  # never accepted short of its posture


def test_a_normal_transition_on_flat_ground_does_not_trip() -> None:
    # HIGH_TO_DRIVE widens the track with the rear pair held: on flat ground it turns the
    # body and slides it sideways (measured 0.32 m, the largest of every normal transition
    # measured) and still ends in its posture: the drift limit must not stop it
    pl = _placed(load_scenario("train-shoal", plant="pybullet"), "HIGH_STANCE", 0.0)
    out = pl.execute(GRAPH.primitives["HIGH_TO_DRIVE"])
    guard = pl.last_guard
    assert guard is not None and guard.fault is None and out.fault is None
    side = float(np.abs(guard.lateral_m()).max())
    assert 0.15 < side < load_limits().lateral_drift_m
    assert pl.posture == "DRIVE_STANCE"


@pytest.mark.slow
def test_a_normal_transition_at_an_obstacle_does_not_trip() -> None:
    # the inch-worm stance taken with the front wheels at the foot of train-shoal's ramp
    pl = _placed(load_scenario("train-shoal", plant="pybullet"), "DRIVE_STANCE", 1.0)
    out = pl.execute(GRAPH.primitives["DRIVE_TO_INCHWORM"])
    assert pl.last_guard is not None and pl.last_guard.fault is None
    assert out.fault is None and pl.posture == "INCHWORM_STANCE"


def _narrow(tmp: Path) -> Path:
    path = tmp / "narrow.yaml"
    path.write_text(
        f"scenario: narrow\nlength_m: 1.5\n{SURF}terrain:\n  x_max_m: 2.0\n  half_width_m: 1.0\n"
        "  features:\n    - {kind: box, at_m: 1.5, length_m: 0.2, width_m: 0.2, height_m: 0.05}\n"
    )
    return path


def test_driving_towards_the_side_of_the_map_faults_off_map_before_the_edge(
    tmp_path: Path,
) -> None:
    # turned to face +y, its front wheels 0.07 m short of the margin: a drive step (0.1 m)
    # reaches it
    sc = load_scenario(_narrow(tmp_path))
    margin = load_limits().off_map_margin_m
    pl = _placed(sc, "DRIVE_STANCE", 0.0, 0.40, math.pi / 2)
    hmap = pl.world.terrain.hmap
    assert hmap is not None and edge_distance(_wheels_xy(pl), hmap) > margin
    out = pl.execute(GRAPH.mobility_primitive("DRIVE"))
    assert out.fault == "off-map"
    assert 0.0 < out.telemetry["guard_trip_s"] < 2.0
    edge = edge_distance(_wheels_xy(pl), hmap)
    assert 0.0 < edge < margin + 0.01  # stopped at the margin, every wheel on the map
    pos, roll, pitch, _ = _pose(pl)
    assert abs(roll) < 0.02 and abs(pitch) < 0.02
    lin, _ = p.getBaseVelocity(pl.world.robot, physicsClientId=pl.world.cid)
    assert np.linalg.norm(lin) < 0.02


@pytest.mark.slow
def test_a_traverse_past_the_end_of_the_map_ends_in_off_map_a_held_stop_and_exit_3(
    tmp_path: Path,
) -> None:
    seq = tmp_path / "seq.yaml"
    seq.write_text(
        "sequence: off-map\nsol: 1\ndictionary: {name: robosimian, version: 1}\n"
        "start_posture: DRIVE_STANCE\n"
        "commands:\n  - cmd: TRAVERSE\n    args: {distance_m: 3.0, mode: DRIVE}\n"
    )
    out = tmp_path / "out"
    r = subprocess.run(
        [RSTAR, "uplink", str(seq), "--scenario", str(_narrow(tmp_path)), "--plant", "pybullet"]
        + ["--out", str(out), "--no-plot"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 3, r.stderr
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    faults = [e for e in events if e["event"] == "FAULT"]
    assert faults and faults[0]["args"]["kind"] == "off-map", faults
    stop = next(e for e in events if e["event"] == "SAFE_STOP")
    assert stop["args"]["fault"] == "off-map"
    assert stop["args"]["reached_safe_posture"] is False
    assert "no posture change tried" in stop["args"]["problem"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fault"]["kind"] == "off-map"
    assert 1.2 < summary["distance_m"] < 2.0 - 0.46
