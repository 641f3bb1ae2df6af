"""Inch-worm, scull and posture transitions on uneven ground, on real PyBullet.

The gaits start at x = 0 (the scanner must see the ground before the wheels reach it);
the transitions are put down on the slope or by the pit (``bench_wheel_contact.place_at``:
turned to the ground under the wheels, dropped 5 mm and settled on them). Contacts are
sampled every tenth tick.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from rstar_exec.executive.traverse import traverse
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.capability import TRAVERSE_RULE, footprint, obstacles
from rstar_exec.sim.pybullet import posture_check
from rstar_exec.sim.pybullet.plant import PybulletPlant

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
try:
    from bench_wheel_contact import CONTACT_N, Recorder, place_at, scenario_with
finally:
    sys.path.pop(0)

GRAPH = load_graph()
# a 0.1 m cosine mound under the left wheels only: the ground twists under the stance
MOUND_IW = "{kind: mound, at_m: 1.6, y_m: 0.5, radius_m: 0.4, height_m: 0.1}"
MOUND_SC = "{kind: mound, at_m: 1.4, y_m: 0.72, radius_m: 0.4, height_m: 0.05}"
WALL = "{kind: step, at_m: 1.1, height_m: 0.3}"


def _plant(feature: str, mode: str, x: float = 0.0) -> PybulletPlant:
    plant = PybulletPlant(scenario_with(feature), GRAPH, 0, posture=GRAPH.mode_posture(mode))
    if x:
        place_at(plant, x)
    return plant


def _steps_with_contacts(plant: PybulletPlant, mode: str, n: int) -> tuple[list, np.ndarray]:
    rec = Recorder(plant)
    step = GRAPH.mobility_primitive(mode)
    outs = [plant.execute(step) for _ in range(n)]
    return outs, rec.take()


@pytest.mark.parametrize(
    ("mode", "feature", "n"),
    # the scull's case is ~14 s: in the slow run (the default run's time budget)
    [("INCHWORM", MOUND_IW, 6), pytest.param("SCULL", MOUND_SC, 6, marks=pytest.mark.slow)],
)
def test_wheels_stay_on_a_mound_under_one_track(mode: str, feature: str, n: int) -> None:
    # from the start (the scanner sees the mound before the wheels reach it), the left
    # front wheel climbs over the mound's top in these steps (rigid, the stance rocked onto
    # one diagonal: measured, the inch-worm's right front and left rear wheels bore nothing
    # for a whole step, and the scull stalled on the 5 cm mound with them unloaded)
    plant = _plant(feature, mode)
    start = plant.position_m
    outs, rows = _steps_with_contacts(plant, mode, n)
    assert all(o.fault is None for o in outs), [o.fault for o in outs]
    made = plant.position_m - start
    assert made > 0.8 * n * GRAPH.mobility_primitive(mode).distance_m
    on = rows[:, :4] >= CONTACT_N
    assert on.all(axis=1).mean() > 0.97, on.mean(axis=0)  # all four, nearly every sample
    assert on.mean(axis=0).min() > 0.97


@pytest.mark.parametrize(
    "mode",
    ["INCHWORM", pytest.param("SCULL", marks=pytest.mark.slow)],  # ~15 s: slow run
)
def test_a_wall_stops_them_without_a_silent_slide(mode: str) -> None:
    # a 0.3 m riser across both tracks: beyond what the wheels or the strokes can climb;
    # judged by the capability rule (stuck, or a fault; never over, never sliding on)
    plant = _plant(WALL, mode)
    step = GRAPH.mobility_primitive(mode)
    (wall,) = obstacles(plant.scenario.terrain)
    goal = TRAVERSE_RULE.goal_m(wall.far_m, footprint(GRAPH, mode))
    result = traverse(plant, step, goal)
    assert result.outcome in ("stuck", "faulted"), result
    front = footprint(GRAPH, mode).front_m
    assert result.reached_m < wall.near_m - front + 0.1  # it stopped at the riser


SIDE = "{kind: side-slope, at_m: 1.1, length_m: 3.0, angle_deg: 10, transition_m: 0.6}"
PIT = "{kind: mound, at_m: 3.66, y_m: 0.52, radius_m: 0.25, height_m: -0.3}"


def test_a_transition_on_a_side_slope_ends_in_its_posture() -> None:
    plant = _plant(SIDE, "DRIVE", 2.5)
    out = plant.execute(GRAPH.primitives["DRIVE_TO_INCHWORM"])
    assert out.fault is None
    assert plant.posture == "INCHWORM_STANCE"
    tel = out.telemetry
    assert tel["joint_error_rad"] < posture_check.JOINT_TOLERANCE_RAD
    assert tel["wheel_load_min_n"] >= posture_check.WHEEL_LOAD_N
    assert 0.1 < tel["tilt_rad"] < posture_check.TILT_LIMIT_RAD  # tilted with the slope


def test_a_transition_that_ends_with_a_wheel_over_a_pit_faults() -> None:
    # the inch-worm stance's left front wheel ends over a 0.3 m deep pit: the joints reach
    # the posture, the wheel hangs; the plant faults rather than report the posture
    plant = _plant(PIT, "DRIVE", 2.5)
    out = plant.execute(GRAPH.primitives["DRIVE_TO_INCHWORM"])
    assert out.fault == "joint-tracking"
    assert plant.posture == "DRIVE_STANCE"  # not silently in the new posture
    assert out.telemetry["wheel_load_min_n"] < posture_check.WHEEL_LOAD_N


@pytest.mark.slow
@pytest.mark.parametrize(("mode", "feature"), [("INCHWORM", MOUND_IW), ("SCULL", MOUND_SC)])
def test_they_get_over_the_mound_by_the_capability_rule(mode: str, feature: str) -> None:
    # the whole traverse, every wheel past the mound (rigid, the scull was stuck on it)
    plant = _plant(feature, mode)
    (mound,) = obstacles(plant.scenario.terrain)
    goal = TRAVERSE_RULE.goal_m(mound.far_m, footprint(GRAPH, mode))
    result = traverse(plant, GRAPH.mobility_primitive(mode), goal)
    assert result.outcome == "over", result
