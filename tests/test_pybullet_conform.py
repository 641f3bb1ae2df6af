"""Inch-worm and scull on uneven ground, and the transitions' end check: the pure parts."""

from __future__ import annotations

import numpy as np
import pytest

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim import dem as demlib
from rstar_exec.sim.pybullet import conform, gaits, posture_check
from rstar_exec.sim.pybullet.footing import PerceivedGround
from rstar_exec.sim.pybullet.kinematics import wheel_centres

GRAPH = load_graph()
INCHWORM = np.array(GRAPH.postures["INCHWORM_STANCE"].joints)
SCULL = np.array(GRAPH.postures["SCULL_STANCE"].joints)
# FR, RR, RL, FL on a 2 x 2 m square
SQUARE = np.array([[1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])


def test_plane_residual_of_one_raised_corner_is_the_twist_by_hand() -> None:
    # z = (h, 0, 0, 0) on a square: the best plane leaves h/4 times the twist pattern
    # (+1, -1, +1, -1), which is orthogonal to 1, x and y there
    r = conform.plane_residual(SQUARE, np.array([0.08, 0.0, 0.0, 0.0]))
    assert r == pytest.approx([0.02, -0.02, 0.02, -0.02])


def test_planar_ground_has_no_residual() -> None:
    # a ramp and a cross slope at once (any plane a + b x + c y)
    z = 0.3 + 0.2 * SQUARE[:, 0] - 0.1 * SQUARE[:, 1]
    assert conform.plane_residual(SQUARE, z) == pytest.approx([0.0] * 4, abs=1e-12)


def test_the_keyframes_travel_as_the_strokes_do() -> None:
    # the inch-worm's strokes: the rear pair rolls the unit, then the front pair
    contract, extend = conform.inchworm_travel(0.2)
    assert contract.tolist() == [0.0, 0.2, 0.2, 0.0] and extend.tolist() == [0.2] * 4
    # the body-frame motion of the gait's keyframes plus the held pair's anchoring: a held
    # wheel does not move on the ground, so the body moves by minus its body-frame motion
    q_c = gaits._inchworm_keyframes(tuple(INCHWORM.tolist()), 0.2)[0]
    body = -(wheel_centres(q_c)[0, 0] - wheel_centres(INCHWORM)[0, 0])  # FR held
    rear = wheel_centres(q_c)[1, 0] - wheel_centres(INCHWORM)[1, 0] + body
    assert rear == pytest.approx(0.2, abs=1e-3)  # the IK to ~0.3 mm
    a, b, end = conform.scull_travel(0.2)
    assert a.tolist() == [0.0, 0.1, 0.0, 0.1] and b.tolist() == [0.2, 0.1, 0.2, 0.1]
    assert end.tolist() == [0.2] * 4
    q_a, _ = gaits._scull_keyframes(tuple(SCULL.tolist()), 0.2)
    body = -(wheel_centres(q_a)[0, 0] - wheel_centres(SCULL)[0, 0])  # FR held
    rr = wheel_centres(q_a)[1, 0] - wheel_centres(SCULL)[1, 0] + body
    assert rr == pytest.approx(0.1, abs=1e-3)


def _contacts(q: np.ndarray, z: tuple[float, ...]) -> np.ndarray:
    c = wheel_centres(q)
    c[:, 2] = z
    return c


def test_contour_follows_a_felt_twist_and_invents_none_where_nothing_was_seen() -> None:
    empty = PerceivedGround()
    flat = conform.contour_for(
        conform.inchworm_travel(0.2), _contacts(INCHWORM, (0.0,) * 4), 0.0, empty
    )
    assert flat.offsets == ((0.0,) * 4, (0.0,) * 4)
    # the right front wheel stands 4 cm high (felt): the twist is taken up, about +-1 cm
    high = conform.contour_for(
        conform.inchworm_travel(0.2), _contacts(INCHWORM, (0.04, 0.0, 0.0, 0.0)), 0.0, empty
    )
    fr, rr, rl, fl = high.offsets[0]
    assert fr > 0.005 and rl > 0.005 and rr < -0.005 and fl < -0.005
    assert sum(high.offsets[0]) == pytest.approx(0.0, abs=1e-9)


def test_contour_reads_the_perceived_ground_where_a_wheel_will_stand() -> None:
    # a 5 cm plate seen under the left track ahead: the left front wheel's foothold
    g = demlib.GRID
    lx, ly = g.centres()
    dem = np.where((ly > 0.2) & (lx > 0.95), 0.05, 0.0)  # cells from 0.95 m
    mem = PerceivedGround()
    mem.add(dem, demlib.Pose2(0.0, 0.0, 0.0), np.zeros(3))
    contacts = _contacts(INCHWORM, (0.0,) * 4)
    contour = conform.contour_for(conform.inchworm_travel(0.2), contacts, 0.0, mem)
    assert contour.offsets[0] == (0.0,) * 4  # the front pair held: nothing moved yet
    fr, rr, rl, fl = contour.offsets[1]
    assert fl > 0.01 and rl < 0 and fr < 0 and rr > 0  # FL on the plate: the twist
    assert max(map(abs, contour.offsets[1])) <= conform.CONTOUR_LIMIT_M


def test_lifted_moves_only_the_wheel_centres_along_z() -> None:
    dz = (0.03, -0.02, 0.0, 0.01)
    q = conform.lifted(INCHWORM, dz)
    moved = wheel_centres(q) - wheel_centres(INCHWORM)
    assert moved[:, 2] == pytest.approx(dz, abs=2e-4)
    assert moved[:, :2] == pytest.approx(np.zeros((4, 2)), abs=2e-4)
    assert np.array_equal(q[16:24], INCHWORM[16:24])  # RL: no offset, untouched


def test_a_level_contour_is_the_flat_gait() -> None:
    zero = conform.Contour(((0.0,) * 4,) * 2)
    flat, level = gaits.inchworm(INCHWORM, 0.2, 5.882), gaits.inchworm(INCHWORM, 0.2, 5.882, zero)
    for a, b in zip(flat.phases, level.phases, strict=True):
        assert np.array_equal(a.q0, b.q0) and np.array_equal(a.q1, b.q1)
    zero3 = conform.Contour(((0.0,) * 4,) * 3)
    flat, level = gaits.scull(SCULL, 0.2, 10.0), gaits.scull(SCULL, 0.2, 10.0, zero3)
    assert np.array_equal(flat.target, level.target)
    # from the joints as they are: the first phase starts there, a wheel slot at 0
    q_now = INCHWORM + 0.01
    start = gaits.inchworm(INCHWORM, 0.2, 5.882, zero, q_now).phases[0].q0
    assert np.array_equal(start[gaits.LIMB_SLOTS], q_now[gaits.LIMB_SLOTS])
    assert not start[7::8].any()


def test_posture_check_names_what_a_transition_missed() -> None:
    drive = np.array(GRAPH.postures["DRIVE_STANCE"].joints)
    stowed = np.array(GRAPH.postures["STOWED"].joints)
    loads = np.array([300.0, 290.0, 310.0, 300.0])
    assert posture_check.missed(0.01, 0.05, loads, drive) is None
    assert posture_check.missed(0.09, 0.05, loads, drive) == "joints"
    assert posture_check.missed(0.01, 0.36, loads, drive) == "tilt"
    hanging = np.array([300.0, 0.0, 310.0, 300.0])
    assert posture_check.missed(0.01, 0.05, hanging, drive) == "contacts"
    assert posture_check.missed(0.01, 0.05, None, drive) is None  # a plane: not checked
    assert posture_check.stands_on_wheels(drive)
    assert not posture_check.stands_on_wheels(stowed)  # it rests on its sled
    assert posture_check.missed(0.01, 0.05, hanging, stowed) is None
