"""The limb kinematics, restructured for speed, give the values they gave before, bit for bit.

``kinematics.limb_ik`` builds its finite-difference Jacobian from the pose's frames
joint by joint (each column reuses the frames above the moved joint and the rotations
below it), takes each axis's Rodrigues terms once, and writes its error out in Python
floats. The walk's footholds, and so the physics, must not move: the previous code is
kept here, as it was, as the oracle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet import kinematics
from rstar_exec.sim.pybullet.model import (
    LIMBS,
    LINK_LENGTHS,
    MOUNT_TO_J1,
    MOUNT_XY,
    MOUNT_YAW_DEG,
    MOUNT_Z,
)

GRAPH = load_graph()
_ROLL = np.array([0.0, 0.0, -1.0])
_PITCH = np.array([0.0, -1.0, 0.0])
_HIP = np.array([0.0, 0.0, 1.0])


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def _pose(limb: str, q7: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r = _rot(np.array([0.0, 0.0, 1.0]), math.radians(MOUNT_YAW_DEG[limb]))
    mx, my = MOUNT_XY[limb]
    p = np.array([mx, my, MOUNT_Z]) + r @ np.array([0.0, -MOUNT_TO_J1, 0.0])
    l1, l2, l3, l4 = LINK_LENGTHS
    down = np.array([0.0, 0.0, -1.0])
    joints = ((_HIP, 0.0), (_PITCH, l1), (_ROLL, 0.0), (_PITCH, l2), (_ROLL, 0.0))
    for k, (axis, length) in enumerate((*joints, (_PITCH, l3), (_ROLL, l4))):
        r = r @ _rot(axis, float(q7[k]))
        p = p + r @ (down * length)
    return p, r


def _ik(
    limb: str, target: np.ndarray, seed7: np.ndarray, iterations: int, orientation: np.ndarray
) -> np.ndarray:
    """The previous ``limb_ik`` (its loop; the residual check is the same code)."""
    q = np.array(seed7, float)
    eps, damping, tol = 1e-6, 0.02, 1e-5

    def error(qq: np.ndarray) -> np.ndarray:
        p, r = _pose(limb, qq)
        rot = 0.5 * sum(np.cross(r[:, k], orientation[:, k]) for k in range(3))
        return np.concatenate([target - p, 0.3 * rot])

    for _ in range(iterations):
        err = error(q)
        if float(np.linalg.norm(err)) < tol:
            break
        jac = np.empty((6, 7))
        for k in range(7):
            dq = q.copy()
            dq[k] += eps
            jac[:, k] = -(error(dq) - err) / eps
        jjt = jac @ jac.T + damping**2 * np.eye(6)
        step = jac.T @ np.linalg.solve(jjt, err)
        null = np.eye(7) - jac.T @ np.linalg.solve(jjt, jac)
        q = q + step + 0.1 * null @ (np.asarray(seed7) - q)
    return q


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()  # signed zeros too


@settings(max_examples=300, deadline=None)
@given(st.sampled_from((_ROLL, _PITCH, _HIP)), st.floats(-10.0, 10.0, allow_nan=False))
def test_a_rotation_is_rodrigues_in_numpy_bit_for_bit(axis: np.ndarray, angle: float) -> None:
    assert _same(kinematics._rot(axis, angle), _rot(axis, angle))


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_the_pose_and_the_ik_are_the_previous_code_bit_for_bit(seed: int) -> None:
    _pose_and_ik_match(seed)


@pytest.mark.slow
@settings(max_examples=1000, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_the_pose_and_the_ik_are_the_previous_code_bit_for_bit_at_length(seed: int) -> None:
    # the default run's 80 examples keep CI inside its ten minutes; here, many more
    _pose_and_ik_match(seed)


def _pose_and_ik_match(seed: int) -> None:
    rng = np.random.default_rng(seed)
    posture = list(GRAPH.postures.values())[int(rng.integers(len(GRAPH.postures)))]
    i = int(rng.integers(4))
    limb, q7 = LIMBS[i], np.array(posture.joints[8 * i : 8 * i + 7])
    seed7 = q7 + rng.normal(size=7) * 0.05 if rng.random() < 0.8 else q7.copy()
    p, r = _pose(limb, seed7)
    assert all(map(_same, kinematics.limb_pose(limb, seed7), (p, r)))
    target = _pose(limb, q7)[0] + rng.normal(size=3) * rng.choice((0.0, 0.02, 0.1))
    orientation = r if rng.random() < 0.5 else _pose(limb, q7 + rng.normal(size=7) * 0.1)[1]
    iterations = int(rng.choice((8, 80)))
    want = _ik(limb, target, seed7, iterations, orientation)
    try:
        got = kinematics.limb_ik(
            limb, target, seed7, iterations=iterations, orientation=orientation
        )
    except ValueError:  # out of reach: the previous code's answer is out of reach too
        assert float(np.linalg.norm(target - _pose(limb, want)[0])) > 5e-3
        return
    assert _same(got, want)
