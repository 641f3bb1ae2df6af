"""The PyBullet robot: model, postures, gaits, energy, pulls and faults (short real runs)."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from rstar_exec.dictionary import load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.plants import make_plant
from rstar_exec.sim.pybullet.kinematics import limb_fk
from rstar_exec.sim.pybullet.model import LIMBS, ROBOT_MASS, joint_names
from rstar_exec.sim.pybullet.motor import WHEEL_HOLD, EnergyMeter
from rstar_exec.sim.pybullet.plant import JOINT_TOLERANCE_RAD, PybulletPlant
from rstar_exec.sim.scenario import PlantNoise, load_scenario

GRAPH = load_graph()
FLAT = load_scenario("flat")
HOLD_TOLERANCE_RAD = 0.02  # a held posture stays within this of its targets
UNITS = {m: GRAPH.mobility_primitive(m) for m in GRAPH.modes}


def _plant(posture: str, scenario=FLAT, seed: int = 0, dt: float = 0.002) -> PybulletPlant:
    return PybulletPlant(scenario, GRAPH, seed, posture=posture, dt=dt)


def test_model_has_32_joints_in_order_and_the_reference_mass() -> None:
    pl = _plant("DRIVE_STANCE")
    w = pl.world
    n = p.getNumJoints(w.robot, physicsClientId=w.cid)
    names = tuple(p.getJointInfo(w.robot, j, physicsClientId=w.cid)[1].decode() for j in range(n))
    assert names == joint_names() and len(names) == 32
    assert all(
        p.getJointInfo(w.robot, j, physicsClientId=w.cid)[2] == p.JOINT_REVOLUTE for j in range(n)
    )
    mass = sum(p.getDynamicsInfo(w.robot, j, physicsClientId=w.cid)[0] for j in range(-1, n))
    assert mass == pytest.approx(124.0, abs=0.1) and ROBOT_MASS == pytest.approx(mass)


def test_numpy_kinematics_match_pybullet_link_states() -> None:
    pl = _plant("WALK_STANCE")
    w = pl.world
    q, _ = w.joint_state()
    pos, orn = p.getBasePositionAndOrientation(w.robot, physicsClientId=w.cid)
    local = np.array(p.getDynamicsInfo(w.robot, -1, physicsClientId=w.cid)[3])
    rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    origin = np.array(pos) - rot @ local
    for i, limb in enumerate(LIMBS):
        state = p.getLinkState(
            w.robot, 8 * i + 7, computeForwardKinematics=1, physicsClientId=w.cid
        )
        ours, _ = limb_fk(limb, q[8 * i : 8 * i + 7])
        assert np.allclose(rot.T @ (np.array(state[4]) - origin), ours, atol=2e-3)


def test_drive_stance_wheel_axes_are_lateral_and_signs_roll_forward() -> None:
    q = np.array(GRAPH.postures["DRIVE_STANCE"].joints)
    for i, limb in enumerate(LIMBS):
        _, axis = limb_fk(limb, q[8 * i : 8 * i + 7])
        assert abs(abs(axis[1]) - 1.0) < 1e-6
        # forward rolling is a spin about +y world: right wheels negative, left positive
        assert np.sign(axis[1]) == (-1.0 if limb in ("FR", "RR") else 1.0)


def test_rolling_wheels_point_along_their_sweep() -> None:
    # a wheel that rolls along x must point along x, or it is dragged sideways: the scull
    # crouch's wheels point straight ahead; the inch-worm steers its splayed wheels in place
    from rstar_exec.sim.pybullet import gaits

    def axes(q):
        return np.array([limb_fk(limb, q[8 * i : 8 * i + 7])[1] for i, limb in enumerate(LIMBS)])

    scull = np.array(GRAPH.postures["SCULL_STANCE"].joints)
    assert np.allclose(np.abs(axes(scull)[:, 1]), 1.0, atol=1e-3)
    ext = np.array(GRAPH.postures["INCHWORM_STANCE"].joints)
    assert np.abs(axes(ext)[:, 0]).min() > 0.1  # the recorded stance is splayed
    steered = ext + gaits._steer_straight(ext, (0, 1, 2, 3))
    assert np.allclose(np.abs(axes(steered)[:, 0]), 0.0, atol=1e-6)
    assert np.allclose(gaits.wheel_centres(steered), gaits.wheel_centres(ext), atol=1e-6)


@pytest.mark.parametrize("posture", sorted(GRAPH.postures))
def test_every_graph_posture_holds(posture: str) -> None:
    pl = _plant(posture)
    w = pl.world
    q0 = np.array(GRAPH.postures[posture].joints)
    z0 = w.base_pose()[0][2]
    charged = np.ones(32, bool)
    ref = lambda t: (q0, np.zeros(32), np.full(4, WHEEL_HOLD), charged)  # noqa: E731
    q, _ = w.run(ref, 1.5, EnergyMeter(), pl._wheel_hold)
    err = np.abs(q - q0)
    err[7::8] = 0.0
    assert err.max() < HOLD_TOLERANCE_RAD
    assert w.tilt_rad() < 0.05
    assert abs(w.base_pose()[0][2] - z0) < 0.02  # not sinking, not fallen


def _cost(mode: str, steps: int = 2) -> tuple[float, float]:
    """Return (J/m, mean distance) of the last ``steps`` of ``steps + 1`` unit steps."""
    prim = UNITS[mode]
    pl = _plant(prim.from_posture)
    pl.execute(prim)  # the first step leaves the start settle behind
    energy = dist = 0.0
    for _ in range(steps):
        out = pl.execute(prim)
        assert out.fault is None
        energy += out.energy_j
        dist += out.telemetry["true_distance_m"]
    return energy / dist, dist / steps


@pytest.fixture(scope="module")
def costs() -> dict[str, tuple[float, float]]:
    return {m: _cost(m) for m in GRAPH.modes}


def test_each_mode_makes_forward_progress(costs) -> None:
    for mode, (_, dist) in costs.items():
        assert dist > 0.5 * UNITS[mode].distance_m, mode


def test_driving_is_by_far_the_cheapest(costs) -> None:
    # seed 002: driving is the cheapest mode on firm ground, by more than an order of
    # magnitude here (its limbs are braked; the legged modes hold the body on motors)
    drive = costs["DRIVE"][0]
    assert all(costs[m][0] > 20.0 * drive for m in ("INCHWORM", "SCULL", "WALK")), costs


def test_cost_ordering_is_the_papers(costs) -> None:
    # seed 002 / docs/robot.md on firm ground: driving cheapest, walking dearest,
    # inch-worming and sculling in between (their order between them is not stated)
    j = {m: c[0] for m, c in costs.items()}
    assert j["DRIVE"] < j["INCHWORM"] < j["WALK"], j
    assert j["DRIVE"] < j["SCULL"] < j["WALK"], j


def test_scull_makes_its_unit_with_the_wheels_rolling(costs) -> None:
    # the crouch's wheels point along the sweep: the stroke gives the unit distance
    # (with the recorded splay the free pair scrubbed sideways and made 0.9 of it)
    assert costs["SCULL"][1] == pytest.approx(UNITS["SCULL"].distance_m, rel=0.05), costs


# The graph's C-bar (= the surrogate's firm-ground cost) comes from this plant, measured by
# benchmarks/calibrate_pybullet.py as the mean of unit steps 2-5; this test measures steps
# 2-3 in a fresh world, so the two agree within the steps' own spread (the limb modes'
# integrators make their cost creep a few per cent a step).
AGREEMENT = 0.10


def test_surrogate_and_pybullet_agree_on_firm_ground(costs) -> None:
    for mode, (j_per_m, _) in costs.items():
        nominal = UNITS[mode].lower_bound_j_per_m
        assert abs(j_per_m - nominal) <= AGREEMENT * nominal, (mode, j_per_m, nominal)


def test_primitive_ends_in_its_posture_within_tolerance() -> None:
    pl = _plant("DRIVE_STANCE")
    out = pl.execute(GRAPH.primitives["DRIVE_TO_INCHWORM"])
    assert out.fault is None and pl.posture == "INCHWORM_STANCE"
    assert out.telemetry["joint_error_rad"] < JOINT_TOLERANCE_RAD
    assert out.energy_j == pytest.approx(
        out.telemetry["positive_work_j"] + out.telemetry["copper_loss_j"], rel=0.05
    )


def test_wrong_start_posture_is_a_fault_and_moves_nothing() -> None:
    pl = _plant("DRIVE_STANCE")
    out = pl.execute(UNITS["WALK"])
    assert out.fault == "posture-mismatch" and pl.posture == "DRIVE_STANCE"


def test_restored_world_is_bit_identical() -> None:
    a = _plant("DRIVE_STANCE").execute(UNITS["DRIVE"])
    b = _plant("DRIVE_STANCE").execute(UNITS["DRIVE"])
    assert a == b


def _pulled_scenario():
    sc = load_scenario("slip-rope")
    slips = tuple(s.model_copy(update={"at_m": 0.0}) for s in sc.slips[:1])
    return sc.model_copy(update={"slips": slips})


def test_rope_pull_drags_a_driving_robot_back_and_rstar_switches() -> None:
    from rstar_exec.policy import RStar, RStarConfig

    pl = _plant("DRIVE_STANCE", scenario=_pulled_scenario())
    out = pl.execute(UNITS["DRIVE"])
    assert out.telemetry["pull_n"] == 350.0
    assert out.telemetry["true_distance_m"] < 0.0  # dragged back, as in seed 002's Fig. 5
    k = load_dictionary().constants
    bounds = {m: UNITS[m].lower_bound_j_per_m for m in GRAPH.modes}
    agent = RStar(
        lower_bounds=bounds,
        reference="DRIVE",
        config=RStarConfig(alpha=k.alpha, delta=k.delta, lam=k.lam, rho=k.rho),
    )
    cost = out.energy_j / max(out.distance_m, k.xi_min_m)
    # the pulled drive step costs more than every limb mode's best case but walking's ...
    assert bounds["INCHWORM"] < cost and bounds["SCULL"] < cost
    # ... so eq. 16 leaves DRIVE for the active mode with the lowest C-bar (docs/algorithms.md ties)
    active = [m for m in GRAPH.modes if m != "DRIVE" and bounds[m] <= cost]
    assert agent.update(cost) == min(active, key=bounds.__getitem__) == "SCULL"


def test_locked_wheel_is_reported() -> None:
    sc = load_scenario("locked-wheel")
    faults = tuple(
        f.model_copy(update={"at_m": 0.0}) for f in sc.faults if f.kind == "locked-wheel"
    )
    pl = _plant("DRIVE_STANCE", scenario=sc.model_copy(update={"faults": faults}))
    out = pl.execute(UNITS["DRIVE"])
    assert out.fault == "locked-wheel"


def test_make_plant_builds_the_pybullet_plant() -> None:
    pl = make_plant("pybullet", FLAT, GRAPH, 3, posture="DRIVE_STANCE")
    assert isinstance(pl, PybulletPlant) and pl.posture == "DRIVE_STANCE"


def test_odometry_noise_is_seeded() -> None:
    noise = PlantNoise(odometry_rel=0.02, odometry_abs_m=0.0005, energy_rel=0.02)
    sc = FLAT.model_copy(update={"noise": noise})
    a = _plant("DRIVE_STANCE", scenario=sc, seed=5).execute(UNITS["DRIVE"])
    b = _plant("DRIVE_STANCE", scenario=sc, seed=5).execute(UNITS["DRIVE"])
    c = _plant("DRIVE_STANCE", scenario=sc, seed=6).execute(UNITS["DRIVE"])
    assert a.distance_m == b.distance_m != c.distance_m
    assert not math.isclose(a.distance_m, a.telemetry["true_distance_m"], rel_tol=1e-9)


ENERGY_CONVERGENCE = 0.05  # halving dt changes a 1 m drive's energy by less than 5 %


def test_energy_converges_when_the_time_step_halves() -> None:
    energies = []
    for dt in (0.002, 0.001):
        pl = _plant("DRIVE_STANCE", dt=dt)
        energies.append(sum(pl.execute(UNITS["DRIVE"]).energy_j for _ in range(10)))
    assert abs(energies[0] - energies[1]) <= ENERGY_CONVERGENCE * energies[1], energies


def test_inchworming_keeps_progressing_under_a_pull_that_drags_driving_back() -> None:
    # docs/robot.md / seed 002: one wheel pair always holds; driving wheels are back-driven
    sc = load_scenario("slip-rope")
    slips = (sc.slips[0].model_copy(update={"at_m": 0.0, "duration_s": 6.0}),)
    pulled = sc.model_copy(update={"slips": slips})
    inch = _plant("INCHWORM_STANCE", scenario=pulled).execute(UNITS["INCHWORM"])
    drive = _plant("DRIVE_STANCE", scenario=pulled).execute(UNITS["DRIVE"])
    assert inch.telemetry["true_distance_m"] > 0.02
    assert drive.telemetry["true_distance_m"] < -0.02


def test_snapshot_restore_resumes_where_it_was() -> None:
    import json

    from rstar_exec.executive.plant_memory import supports_resume

    a = _plant("DRIVE_STANCE")
    assert supports_resume(a)
    a.execute(UNITS["DRIVE"])
    snap = json.loads(json.dumps(a.snapshot()))  # JSON values only
    rest_a = [a.execute(UNITS["DRIVE"]) for _ in range(2)]
    b = _plant("DRIVE_STANCE")  # a fresh plant in a restored world, as after a kill
    b.restore(snap)
    rest_b = [b.execute(UNITS["DRIVE"]) for _ in range(2)]
    assert b.position_m == pytest.approx(a.position_m, abs=2e-3)
    for x, y in zip(rest_a, rest_b, strict=True):
        assert y.energy_j == pytest.approx(x.energy_j, rel=0.05)
    with pytest.raises(ValueError):
        b.restore({**snap, "robot": {**snap["robot"], "q": [0.0] * 31}})
    assert b.position_m == pytest.approx(a.position_m, abs=2e-3)  # unchanged by the refusal


def test_world_takes_friction_and_slope_from_the_scenario() -> None:
    mixed = load_scenario("mixed-terrain")
    ice = mixed.model_copy(
        update={"segments": (mixed.segments[0].model_copy(update={"surface": "ice"}),)}
    )
    pl = _plant("DRIVE_STANCE", scenario=ice)
    w = pl.world
    assert p.getDynamicsInfo(w.robot, 7, physicsClientId=w.cid)[1] == pytest.approx(0.1)
    flat_energy = _plant("DRIVE_STANCE").execute(UNITS["DRIVE"]).energy_j
    uphill = FLAT.model_copy(
        update={"segments": (FLAT.segments[0].model_copy(update={"slope_deg": 5.0}),)}
    )
    climb = _plant("DRIVE_STANCE", scenario=uphill).execute(UNITS["DRIVE"])
    # lifting 124 kg by 0.1 m x sin 5 deg is ~10.6 J of positive work on top of the flat step
    assert climb.energy_j > flat_energy + 8.0


def test_viewer_without_a_display_is_a_plant_error(monkeypatch) -> None:
    from rstar_exec.errors import PlantError

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(PlantError, match="display"):
        PybulletPlant(FLAT, GRAPH, 0, gui=True)
