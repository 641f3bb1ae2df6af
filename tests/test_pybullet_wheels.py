"""The driven wheels' speed loop on real PyBullet: what its torque and traction allow.

With the driven wheels' PI speed loop on (``motor.CLIMBING_MOTOR``: a PI on the motor's
voltage, its torque capped at the stall torque; the shipped model keeps the voltage drive
alone, docs/robot.md). By physics, not by a rule: the drive climbs a 5 cm riser and stops,
stuck and not sliding, at an EUR pallet's 0.144 m step (its front pair gets up, pushed by
the rear pair with the robot's weight on it; the rear pair, pulled by a front pair that
now carries less of the weight, cannot follow); judged by the capability rule
(``TraverseRule``). Energy converges in dt over a riser (slow; from dt 1 ms).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_pybullet_terrain import terrain

from rstar_exec.executive.traverse import traverse
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.capability import TRAVERSE_RULE, footprint, obstacles
from rstar_exec.sim.pybullet import gaits
from rstar_exec.sim.pybullet.motor import CLIMBING_MOTOR, EnergyMeter
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import load_scenario

GRAPH = load_graph()
DRIVE = GRAPH.mobility_primitive("DRIVE")
FOOT = footprint(GRAPH, "DRIVE")
RISER_M = 0.85  # just past the start area (0.8 m), 0.27 m ahead of the front wheels


def _traverse(tmp: Path, height_m: float):  # noqa: ANN202 - a Traverse
    sc = terrain(tmp, "riser", [f"{{kind: step, at_m: {RISER_M}, height_m: {height_m}}}"])
    goal = TRAVERSE_RULE.goal_m(max(o.far_m for o in obstacles(sc.terrain)), FOOT)
    plant = PybulletPlant(sc, GRAPH, 0, posture=DRIVE.from_posture, motor=CLIMBING_MOTOR)
    return traverse(plant, DRIVE, goal), goal


def test_the_drive_climbs_a_5_cm_riser(tmp_path: Path) -> None:
    res, goal = _traverse(tmp_path, 0.05)
    assert (res.outcome, res.code) == ("over", None), res
    assert res.reached_m >= goal
    # the climb takes energy (~115 J for the front pair, ~135 J for the rear) but no
    # more steps than a unit each way: the wheels are not slipping for long
    assert res.steps <= round(goal / DRIVE.distance_m) + 3, res


def test_the_drive_is_stuck_at_a_pallet_step_not_sliding(tmp_path: Path) -> None:
    res, goal = _traverse(tmp_path, 0.144)
    assert (res.outcome, res.code) == ("stuck", "stuck"), res
    # stopped with its rear wheels at the riser (the front pair is on top), well short of
    # the goal and not pushed back past where the rear wheels meet it
    assert RISER_M + FOOT.rear_m - 0.12 - 0.05 < res.reached_m < goal - 0.2, res


@pytest.mark.slow
def test_energy_converges_in_dt_over_a_riser(tmp_path: Path) -> None:
    # a 1.7 m drive whose front and rear pairs both climb a 5 cm riser. Measured (J, 17
    # steps): 588 at dt 2 ms, 797 at 1 ms, 792 at 0.5 ms: converged from 1 ms; at 2 ms the
    # climbs themselves agree (front 111 / 110 / 108 J) but the steps after them, the body
    # pitched on the braked limbs, cost 30 % less (docs/robot.md, Not done)
    sc = terrain(tmp_path, "riser", [f"{{kind: step, at_m: {RISER_M}, height_m: 0.05}}"])
    runs = []
    for dt in (0.002, 0.001, 0.0005):
        plant = PybulletPlant(sc, GRAPH, 0, posture=DRIVE.from_posture, dt=dt, motor=CLIMBING_MOTOR)
        runs.append([plant.execute(DRIVE).energy_j for _ in range(17)])
        assert plant.world.base_pose()[0][0] > 1.4  # both pairs are up
    coarse, fine, finer = (sum(r) for r in runs)
    assert abs(fine - finer) <= 0.02 * finer, (coarse, fine, finer)
    assert abs(runs[0][3] - runs[1][3]) <= 0.05 * runs[1][3]  # the front pair's climb


class _Live:
    """A motion's reference as a live one (``stepping.run``'s tick-by-tick path)."""

    live = True

    def __init__(self, motion) -> None:  # noqa: ANN001 - a gaits.Motion
        self.motion = motion

    def __call__(self, t: float):  # noqa: ANN204 - the reference's tuple
        return self.motion.reference(t)


@pytest.mark.parametrize("mode", ["DRIVE", "INCHWORM"])
def test_the_stepping_loop_and_the_per_tick_loop_agree_with_the_speed_loop_on(mode: str) -> None:
    # the same operations in both loops (motor.integrate, then pd_torques' order): the
    # same end state bit for bit, the energy to rounding; the inch-worm switches its
    # wheels between driven and held inside the run (the integral's resets)
    prim = GRAPH.mobility_primitive(mode)
    plant = PybulletPlant(
        load_scenario("flat"), GRAPH, 0, posture=prim.from_posture, motor=CLIMBING_MOTOR
    )
    world = plant.world
    q0 = np.array(GRAPH.postures[prim.from_posture].joints)
    motion = {"DRIVE": gaits.drive, "INCHWORM": gaits.inchworm}[mode](
        q0, prim.distance_m, prim.duration_s
    )
    start = world.save()
    ends, meters = [], []
    for reference in (motion.reference_table(world.config.dt, world.ticks(1.5)), _Live(motion)):
        world.restore(start)
        meter = EnergyMeter()
        world.run(reference, 1.5, meter, np.zeros(4), ki=motion.ki)
        ends.append(world.full_state())
        meters.append(meter)
    assert ends[0] == ends[1]
    assert meters[0].energy_j == pytest.approx(meters[1].energy_j, rel=1e-12)
    assert meters[0].energy_j > 0.0


def _sloped(slope_deg: float):  # noqa: ANN202 - a Scenario
    # built in a program on purpose: a scenario file is refused beyond 10 deg
    flat = load_scenario("flat")
    segs = tuple(s.model_copy(update={"slope_deg": slope_deg}) for s in flat.segments)
    return flat.model_copy(update={"segments": segs})


def test_the_inchworm_holds_a_slope_the_shipped_drive_slides_on() -> None:
    # 15 deg uphill, friction 0.8, three unit steps from each stance. Measured with the
    # voltage drive (as shipped): drive -0.037 / -0.011 / -0.012 m (net -0.060), inch-worm
    # +0.109 / +0.102 / +0.102 (net +0.314): its anchored pair holds and the rolling pair's
    # reference is set by the limbs; the drive's wheels give under the weight's pull
    # (W sin 15 deg = 314 N against the voltage drive's 4 x 7.1 N m / 0.12 m = 237 N at
    # stall). With the speed loop on the drive climbs it too (docs/robot.md)
    net = {}
    for mode in ("DRIVE", "INCHWORM"):
        prim = GRAPH.mobility_primitive(mode)
        plant = PybulletPlant(_sloped(15.0), GRAPH, 0, posture=prim.from_posture)
        x0 = plant.world.base_pose()[0][0]
        for _ in range(3):
            assert plant.execute(prim).fault is None
        net[mode] = plant.world.base_pose()[0][0] - x0
    assert net["DRIVE"] < -0.03, net
    assert net["INCHWORM"] > 0.5 * 3 * GRAPH.mobility_primitive("INCHWORM").distance_m, net
