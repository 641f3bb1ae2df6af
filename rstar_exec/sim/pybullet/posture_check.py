"""Whether a posture transition ended in the posture it promised (pure: no simulator).

On a plane a transition that reaches its joints stands as promised. On shaped ground it
can reach its joints and still not stand in the posture: a wheel over a dip or beside a
rock hangs and the body rests on three (or on its sled), and the next primitive would
start from a stance the graph never promised. So at the end of a transition on shaped
ground the plant checks, beside the joint tracking (``JOINT_TOLERANCE_RAD``) and the body's
tilt (``TILT_LIMIT_RAD``) it checks everywhere, that every wheel of a posture that stands
on its wheels bears at least ``WHEEL_LOAD_N``; a transition that misses any of these is a
``joint-tracking`` fault (the plant's fault kind for "did not reach its posture"), never a
posture change that silently ended elsewhere.
"""

from __future__ import annotations

import functools

import numpy as np

from rstar_exec.sim.pybullet.kinematics import wheel_centres
from rstar_exec.sim.pybullet.model import SLED_BOTTOM_Z, WHEEL_RADIUS

JOINT_TOLERANCE_RAD = 0.08  # a primitive must end within this of its target posture:
# the roll joints twist by up to ~0.05 rad when the wheels, which can only roll along
# their heading, cannot scrub back to a stance's exact track (measured over 10 inch-worm
# steps and after rope pulls); a fall or a lost limb is far beyond it
TILT_LIMIT_RAD = 0.35  # beyond this the body is taken as fallen
WHEEL_LOAD_N = 20.0  # a wheel of a standing posture bears at least this (a quarter of
# the weight is ~300 N; a wheel that only brushes the ground is not standing on it)
SLED_CLEARANCE_M = 0.03  # a posture whose wheels reach less far below the sled rests on it


@functools.lru_cache(maxsize=64)
def _on_wheels(q: tuple[float, ...]) -> bool:
    lowest = float(wheel_centres(np.array(q))[:, 2].min()) - WHEEL_RADIUS
    return lowest < SLED_BOTTOM_Z - SLED_CLEARANCE_M


def stands_on_wheels(q32: np.ndarray) -> bool:
    """Return whether posture ``q32`` stands on its four wheels (not on its sled)."""
    return _on_wheels(tuple(np.asarray(q32, float).tolist()))


def missed(
    joint_error_rad: float, tilt_rad: float, wheel_loads_n: np.ndarray | None, q_target: np.ndarray
) -> str | None:
    """Return what a primitive's end missed of its posture (None: it stands in it).

    Args:
        joint_error_rad: the largest limb joint's distance from the target.
        tilt_rad: the body's tilt from the world's vertical.
        wheel_loads_n: each wheel's normal force at the end (None: not checked, a plane).
        q_target: the posture's joints.
    """
    if joint_error_rad > JOINT_TOLERANCE_RAD:
        return "joints"
    if tilt_rad > TILT_LIMIT_RAD:
        return "tilt"
    if wheel_loads_n is not None and stands_on_wheels(q_target):
        if float(np.min(wheel_loads_n)) < WHEEL_LOAD_N:
            return "contacts"
    return None
