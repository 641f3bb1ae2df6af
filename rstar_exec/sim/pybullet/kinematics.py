"""Limb kinematics of the model in ``model.py``, in numpy (pure: no simulator).

Forward kinematics gives each wheel centre and wheel axis in the torso frame; a damped
least-squares inverse places a wheel centre (the walking gait's footholds) while staying
close to a seed configuration. Tests hold this against PyBullet's own link states.
"""

from __future__ import annotations

import math

import numpy as np

from rstar_exec.sim.pybullet.model import (
    LIMBS,
    LINK_LENGTHS,
    MOUNT_TO_J1,
    MOUNT_XY,
    MOUNT_YAW_DEG,
    MOUNT_Z,
)

_ROLL = np.array([0.0, 0.0, -1.0])
_PITCH = np.array([0.0, -1.0, 0.0])
_HIP = np.array([0.0, 0.0, 1.0])
_EYE3 = np.eye(3)  # (np.eye and np.cross cost more than the arithmetic on 3-vectors: the
# walk's inverse kinematics calls them ~10^5 times a stride; the same values either way)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Return the rotation matrix of ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return _EYE3 + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def _columns_cross_sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return ``sum(np.cross(a[:, k], b[:, k]) for k in range(3))``, columns in order."""
    c = np.empty((3, 3))  # row i: component i of the three columns' cross products
    c[0] = a[1] * b[2] - a[2] * b[1]
    c[1] = a[2] * b[0] - a[0] * b[2]
    c[2] = a[0] * b[1] - a[1] * b[0]
    return (c[:, 0] + c[:, 1]) + c[:, 2]


def limb_fk(limb: str, q7: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the wheel centre and the wheel spin axis of ``limb`` in the torso frame.

    Args:
        limb: one of ``LIMBS``.
        q7: the limb's seven joint angles (j1..j7).
    """
    p, r = limb_pose(limb, q7)
    return p, r[:, 1]


def limb_pose(limb: str, q7: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the wheel centre and the wheel link's rotation matrix in the torso frame."""
    yaw = math.radians(MOUNT_YAW_DEG[limb])
    r = _rot(np.array([0.0, 0.0, 1.0]), yaw)
    mx, my = MOUNT_XY[limb]
    p = np.array([mx, my, MOUNT_Z]) + r @ np.array([0.0, -MOUNT_TO_J1, 0.0])
    l1, l2, l3, l4 = LINK_LENGTHS
    down = np.array([0.0, 0.0, -1.0])
    for k, (axis, length) in enumerate(
        (
            (_HIP, 0.0),
            (_PITCH, l1),
            (_ROLL, 0.0),
            (_PITCH, l2),
            (_ROLL, 0.0),
            (_PITCH, l3),
            (_ROLL, l4),
        )
    ):
        r = r @ _rot(axis, float(q7[k]))
        p = p + r @ (down * length)
    return p, r


def wheel_centres(q32: np.ndarray) -> np.ndarray:
    """Return the four wheel centres (4 x 3) in the torso frame for a 32-joint vector."""
    return np.array([limb_fk(limb, q32[8 * i : 8 * i + 7])[0] for i, limb in enumerate(LIMBS)])


def posture_shift_m(q_from: np.ndarray, q_to: np.ndarray) -> float:
    """Return the largest move of a wheel centre (torso frame) between two configurations.

    With a wheel pair on the ground the body moves about this far in a transition between
    the two postures: the plausibility rule's geometric figure (executive ``faults``).
    """
    return float(np.linalg.norm(wheel_centres(q_to) - wheel_centres(q_from), axis=1).max())


def limb_ik(
    limb: str,
    target: np.ndarray,
    seed7: np.ndarray,
    *,
    iterations: int = 80,
    damping: float = 0.02,
    tol: float = 1e-5,
    orientation: np.ndarray | None = None,
) -> np.ndarray:
    """Return joint angles placing the wheel centre of ``limb`` at ``target`` (torso frame).

    Damped least squares on a finite-difference Jacobian. The wheel link keeps the
    orientation it has at ``seed7`` (a braked wheel whose mount pitched would roll its
    foothold along the ground), with a pull toward ``seed7`` in the remaining null space
    so successive footholds give nearby (smoothly interpolable) solutions.

    Raises:
        ValueError: when the target is out of reach (residual above 5 mm).
    """
    q = np.array(seed7, float)
    r_goal = limb_pose(limb, q)[1] if orientation is None else orientation
    eps = 1e-6

    def error(qq: np.ndarray) -> np.ndarray:
        p, r = limb_pose(limb, qq)
        rot = 0.5 * _columns_cross_sum(r, r_goal)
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
    residual = float(np.linalg.norm(target - limb_fk(limb, q)[0]))
    if residual > 5e-3:
        raise ValueError(
            f"{limb}: foothold {target.round(3).tolist()} out of reach (residual {residual:.3f} m)"
        )
    return q
