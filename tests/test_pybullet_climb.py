"""The crawl steps up and down a riser the wheels cannot climb (real PyBullet).

Each scenario is one ``step`` feature on firm ground, written to a temporary directory;
the robot starts in the mode's stance at x = 0 and runs its unit primitive. The quick
test holds the front feet's climb (the failure it replaced: the body pitched and slid
back once the front feet reached the top); the slow ones judge whole traverses with
``TraverseRule`` (benchmarks/bench_rough_step.py prints the same runs stride by stride).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rstar_exec.executive.traverse import traverse
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.capability import TRAVERSE_RULE, footprint, obstacles
from rstar_exec.sim.pybullet import gaits
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import MODES, load_scenario

GRAPH = load_graph()
SURFACES = "".join(f"      {m}: {{cost_factor: 1.0, speed_factor: 1.0}}\n" for m in MODES)


def _step(tmp_path: Path, height_m: float, at_m: float = 0.85):  # noqa: ANN202 - a Scenario
    path = tmp_path / "step.yaml"
    path.write_text(
        "scenario: step\nlength_m: 5.0\nsurfaces:\n  firm:\n    friction: 0.8\n"
        f"    modes:\n{SURFACES}segments:\n  - {{from_m: 0.0, surface: firm}}\n"
        "terrain:\n  x_max_m: 6.0\n  features:\n"
        f"    - {{kind: step, at_m: {at_m}, height_m: {height_m}}}\n"
    )
    return load_scenario(path)


def _traverse(tmp_path: Path, mode: str, height_m: float):  # noqa: ANN202 - a Traverse
    sc = _step(tmp_path, height_m)
    prim = GRAPH.mobility_primitive(mode)
    far = max(o.far_m for o in obstacles(sc.terrain))
    goal = TRAVERSE_RULE.goal_m(far, footprint(GRAPH, mode))
    plant = PybulletPlant(sc, GRAPH, 0, posture=prim.from_posture)
    return traverse(plant, prim, goal), plant


def test_the_front_feet_climb_a_step_the_drive_stalls_at(tmp_path: Path) -> None:
    sc = _step(tmp_path, 0.2)
    walk = GRAPH.mobility_primitive("WALK")
    plant = PybulletPlant(sc, GRAPH, 0, posture=walk.from_posture)
    z0 = float(plant.world.base_pose()[0][2])
    for _ in range(5):
        out = plant.execute(walk)
        assert out.fault is None
        assert out.telemetry["tilt_rad"] < 0.05  # level: no pitch onto a lip, no slide
    # the front wheels stand on the top, off its edge, and the body rose with them
    fronts = [plant.world.wheel_ground_contact(leg) for leg in (0, 3)]
    assert all(f > 0.0 and z == pytest.approx(0.2, abs=0.01) for f, z in fronts)
    crouched = z0 - gaits.Footing((0.0,) * 4, (0.0,) * 4).crouch_m  # the walk on terrain
    assert float(plant.world.base_pose()[0][2]) - crouched > 0.07
    assert plant.position_m > 0.4
    drive = GRAPH.mobility_primitive("DRIVE")
    wheels = PybulletPlant(sc, GRAPH, 0, posture=drive.from_posture)
    for _ in range(6):
        before = wheels.position_m
        wheels.execute(drive)
    # the drive stalls at the riser: the last step gains nothing, no wheel is on the top
    assert wheels.position_m - before < 0.1 * drive.distance_m
    assert wheels.position_m + footprint(GRAPH, "DRIVE").front_m < 0.85 + 0.06
    assert all(wheels.world.wheel_ground_contact(leg)[1] < 0.1 for leg in (0, 3))


@pytest.mark.slow
def test_walking_gets_up_a_step_the_drive_cannot(tmp_path: Path) -> None:
    up, _ = _traverse(tmp_path, "WALK", 0.2)
    assert up.outcome == "over", up
    drive, _ = _traverse(tmp_path, "DRIVE", 0.2)
    assert drive.outcome != "over", drive


@pytest.mark.slow
@pytest.mark.xfail(
    reason="not yet: on a 0.2 m drop the body falls faster than 1 m/s between ticks as the "
    "front feet step down (implausible-motion at 0.63 m, 4 strides; measured 2026-12-15)",
    strict=False,
)
def test_walking_gets_down_a_step(tmp_path: Path) -> None:
    down, _ = _traverse(tmp_path, "WALK", -0.2)
    assert down.outcome == "over", down


@pytest.mark.slow
def test_a_step_too_high_ends_stuck_or_faulted_never_a_slide(tmp_path: Path) -> None:
    res, plant = _traverse(tmp_path, "WALK", 0.5)
    assert res.outcome in ("stuck", "faulted"), res
    assert plant.world.tilt_rad() < 0.35  # standing, not tipped or slid off
    assert res.reached_m > 0.0  # it never slid back behind its start
