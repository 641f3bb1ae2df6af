"""Limb kinematics of the model in ``model.py``, in numpy (pure: no simulator).

Forward kinematics gives each wheel centre and wheel axis in the torso frame; a damped
least-squares inverse places a wheel centre (the walking gait's footholds) while staying
close to a seed configuration. Tests hold this against PyBullet's own link states.
"""

from __future__ import annotations

import functools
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
_EYE3_FLAT = tuple(_EYE3.ravel().tolist())
_EYE3_ROW = _EYE3.reshape(1, 9)
_EYE6, _EYE7 = np.eye(6), np.eye(7)


def _rot_terms(axis: tuple[float, float, float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Return Rodrigues' ``k`` and ``k @ k`` of the unit vector ``axis``, flattened.

    Both depend on the axis alone: ``_rot`` of a fixed axis takes them once (``k @ k``
    by numpy, as ``_rot`` always computed it).
    """
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return tuple(k.ravel().tolist()), tuple((k @ k).ravel().tolist())


def _turn(terms: tuple[tuple[float, ...], tuple[float, ...]], angle: float) -> np.ndarray:
    """Return ``eye + sin(angle) k + (1 - cos(angle)) (k @ k)`` for ``_rot_terms``' terms.

    Element by element in Python floats: the same IEEE operations, in the same order, as
    numpy's element-wise sum, so the same matrix bit for bit (a test), in a third of the
    time (one array built instead of five).
    """
    k, kk = terms
    s, c1 = math.sin(angle), 1.0 - math.cos(angle)
    e = _EYE3_FLAT
    return np.array([(e[i] + s * k[i]) + c1 * kk[i] for i in range(9)]).reshape(3, 3)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Return the rotation matrix of ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    return _turn(_rot_terms(tuple(np.asarray(axis, float).tolist())), angle)


# the limb's joints from the mount down: the Rodrigues terms of each axis and the link
# below it (its offset along the link's own -z)
_DOWN = np.array([0.0, 0.0, -1.0])
_JOINTS = tuple(
    (_rot_terms(tuple(axis.tolist())), _DOWN * length)
    for axis, length in (
        (_HIP, 0.0),
        (_PITCH, LINK_LENGTHS[0]),
        (_ROLL, 0.0),
        (_PITCH, LINK_LENGTHS[1]),
        (_ROLL, 0.0),
        (_PITCH, LINK_LENGTHS[2]),
        (_ROLL, LINK_LENGTHS[3]),
    )
)


# the joints' Rodrigues terms stacked twice (limb_ik: the angles, then the moved angles)
_K2 = np.array([terms[0] for terms, _ in _JOINTS] * 2)
_KK2 = np.array([terms[1] for terms, _ in _JOINTS] * 2)


@functools.lru_cache(maxsize=len(LIMBS))
def _mount(limb: str) -> tuple[np.ndarray, np.ndarray]:
    """Return the first joint's position and the mount's rotation in the torso frame.

    Constant per limb (callers never write into them: each joint makes new arrays).
    """
    r = _rot(np.array([0.0, 0.0, 1.0]), math.radians(MOUNT_YAW_DEG[limb]))
    mx, my = MOUNT_XY[limb]
    return np.array([mx, my, MOUNT_Z]) + r @ np.array([0.0, -MOUNT_TO_J1, 0.0]), r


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
    p, r = _mount(limb)
    for k, (terms, offset) in enumerate(_JOINTS):
        r = r @ _turn(terms, float(q7[k]))
        p = p + r @ offset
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
    p_mount, r_mount = _mount(limb)

    goal, aim = np.asarray(r_goal, float), np.asarray(target, float)
    rs, ps = np.empty((8, 3, 3)), np.empty((8, 3))  # the pose, then moved joint k's: k + 1

    for _ in range(iterations):
        # the pose and the Jacobian's seven moved poses, joint by joint, as one stack
        # (limb_pose's operations on each: a stack's products are each matrix's, bit for
        # bit): moved joint k's pose is the pose's down to frame k, then turns joint k by
        # eps, then takes the same rotations below it (14 rotations an iteration, not 56)
        angles = q.tolist()
        angles += [a + eps for a in angles]
        # the 14 rotations at once: _turn's element-wise sum on a stack (libm's sin, cos)
        sin = np.array([math.sin(a) for a in angles])[:, None]
        cos1 = np.array([1.0 - math.cos(a) for a in angles])[:, None]
        turns = ((_EYE3_ROW + sin * _K2) + cos1 * _KK2).reshape(14, 3, 3)
        rs[0], ps[0] = r_mount, p_mount
        for j, (_, offset) in enumerate(_JOINTS):
            rs[j + 1] = rs[0] @ turns[7 + j]
            ps[j + 1] = ps[0]
            rs[: j + 1] = rs[: j + 1] @ turns[j]
            ps[: j + 2] = ps[: j + 2] + rs[: j + 2] @ offset
        # target - p and 0.3 (0.5 _columns_cross_sum(r, r_goal)) of each, element-wise
        c0 = rs[:, 1] * goal[2] - rs[:, 2] * goal[1]
        c1 = rs[:, 2] * goal[0] - rs[:, 0] * goal[2]
        c2 = rs[:, 0] * goal[1] - rs[:, 1] * goal[0]
        rot = np.stack([(c[:, 0] + c[:, 1]) + c[:, 2] for c in (c0, c1, c2)], axis=1)
        errors = np.concatenate([aim - ps, 0.3 * (0.5 * rot)], axis=1)
        err = errors[0].copy()
        if float(np.linalg.norm(err)) < tol:
            break
        jac = np.ascontiguousarray((-(errors[1:] - err) / eps).T)
        jjt = jac @ jac.T + damping**2 * _EYE6
        step = jac.T @ np.linalg.solve(jjt, err)
        null = _EYE7 - jac.T @ np.linalg.solve(jjt, jac)
        q = q + step + 0.1 * null @ (np.asarray(seed7) - q)
    residual = float(np.linalg.norm(target - limb_fk(limb, q)[0]))
    if residual > 5e-3:
        raise ValueError(
            f"{limb}: foothold {target.round(3).tolist()} out of reach (residual {residual:.3f} m)"
        )
    return q
