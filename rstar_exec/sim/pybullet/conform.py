"""Inch-worm and scull on uneven ground: the wheels follow the twist of the perceived ground.

Pure numpy (the plant feeds it the wheel contacts and its :class:`PerceivedGround`). On a
plane a rigid four-wheel stance stands on every wheel; on ground that rises and falls it
does too wherever the four contact points lie in one plane — a ramp, a step across both
tracks: the body tilts with that plane (measured: the rigid inch-worm pushes its wheels up
a 0.05 m riser and down a 0.1 m drop with all four loaded). What a rigid stance cannot
take is the part of the ground that is not planar, the *twist*: a mound or a rock under
one wheel puts its weight on one diagonal and the other pair hangs (measured: a 0.1 m
mound under the left track, the right front and left rear wheels off the ground for a
whole step). With four wheels that part is one number per configuration: the residual of
the best-fitting plane through the four footholds.

So each keyframe of the two gaits is put where the ground's twist is: for every keyframe
the plant looks up the height each wheel will stand at (a wheel that has not moved on the
ground since the step began: its felt contact; one that has rolled: the perceived DEM
where it will be, the sphere resting on the highest seen cell within its radius,
``PerceivedGround.foothold_at``), the best plane through the four is taken out, and each
wheel centre is moved along the body's z by its residual (inverse kinematics keeping the
wheel link's orientation, as the flat strokes do). The body keeps the plane's tilt and
height, so nothing else of the gait changes: the held (braked) pair stays braked and the
anchor is the flat gait's. Between keyframes the joints interpolate, and what the 0.1 m
DEM cells miss is taken up by the joints' own compliance (the PD's stiffness, ~3,000
N·m/rad per joint, gives a few centimetres at a wheel under a quarter of the weight).

A keyframe out of a limb's reach (IK) is not started: the plant reports a ``joint-tracking``
fault, as for a crawl's unreachable foothold.

Why the DEM and not a force loop: a contact-force target needs the reference to read the
contacts every tick (the crawl's probing loop, the slow per-tick path); the twist from the
perceived ground keeps these gaits tabled before the first step (the fast loop) and pure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim import dem as demlib
from rstar_exec.sim.pybullet.kinematics import limb_ik, limb_pose, wheel_centres
from rstar_exec.sim.pybullet.model import LIMBS

if TYPE_CHECKING:
    from rstar_exec.sim.pybullet.footing import PerceivedGround

CONTOUR_LIMIT_M = 0.06  # a residual is followed up to this far (beyond it a wheel hangs)
CONTOUR_MIN_M = 0.002  # smaller residuals are left to the joints' compliance
CONTOUR_IK_ITERATIONS = 20  # from the flat keyframe (a nearby solution): ~0.1 mm


@dataclass(frozen=True)
class Contour:
    """Per keyframe of a gait, the z offset of each wheel (FR, RR, RL, FL), body frame, m."""

    offsets: tuple[tuple[float, float, float, float], ...]


def inchworm_travel(distance_m: float) -> tuple[np.ndarray, ...]:
    """Return how far each wheel has rolled on the ground at the inch-worm's keyframes.

    After the contraction (front held) the rear pair has rolled ``distance_m``; after the
    extension (rear held) the front pair has too (``gaits.inchworm``'s strokes).
    """
    d = distance_m
    return np.array([0.0, d, d, 0.0]), np.array([d, d, d, d])


def scull_travel(distance_m: float) -> tuple[np.ndarray, ...]:
    """Return how far each wheel has rolled on the ground at the scull's keyframes.

    ``gaits.scull``'s sweeps of amplitude a = d / 4: the first (FR + RL held) rolls RR + FL
    2a, the second (RR + FL held) rolls FR + RL 4a, the third (FR + RL held) RR + FL 2a more.
    """
    h = 0.5 * distance_m
    return (
        np.array([0.0, h, 0.0, h]),
        np.array([2 * h, h, 2 * h, h]),
        np.array([2 * h, 2 * h, 2 * h, 2 * h]),
    )


def plane_residual(xy: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Return the heights ``z`` (4,) at points ``xy`` (4, 2) less their best-fitting plane."""
    a, b, c = demlib.contact_plane(np.column_stack([xy, z]))
    return z - (a + b * xy[:, 0] + c * xy[:, 1])


def contour_for(
    travels: tuple[np.ndarray, ...],
    contacts: np.ndarray,
    yaw: float,
    ground: PerceivedGround,
) -> Contour:
    """Return a gait's contour from where the wheels stand and what the robot has seen.

    Args:
        travels: per keyframe, how far each wheel has rolled along the heading since the
            step began (``inchworm_travel`` / ``scull_travel``).
        contacts: (4, 3) world points under the wheels now (their centres less a radius).
        yaw: the body's heading.
        ground: the perceived ground (a wheel whose next height was never seen keeps the
            height it had: no offset is invented for it).
    """
    c, s = math.cos(yaw), math.sin(yaw)
    heading = np.array([c, s])
    known = contacts[:, 2].copy()
    out = []
    for travel in travels:
        xy = contacts[:, :2] + travel[:, None] * heading
        z = known.copy()
        for i in range(4):
            if travel[i] > 0.0:
                h = ground.foothold_at(float(xy[i, 0]), float(xy[i, 1]), yaw)
                if math.isfinite(h):
                    z[i] = h
        known = z
        r = np.clip(plane_residual(xy, z), -CONTOUR_LIMIT_M, CONTOUR_LIMIT_M)
        r[np.abs(r) < CONTOUR_MIN_M] = 0.0
        out.append((float(r[0]), float(r[1]), float(r[2]), float(r[3])))
    return Contour(tuple(out))


def lifted(q: np.ndarray, dz: tuple[float, ...]) -> np.ndarray:
    """Return ``q`` with each wheel centre moved ``dz[limb]`` along the body's z.

    Inverse kinematics from ``q`` keeping each wheel link's orientation (so a braked wheel
    does not roll its foothold and the wrist stays as the steer expects).

    Raises:
        ValueError: a wheel moved out of its limb's reach.
    """
    out = q.copy()
    feet = wheel_centres(q)
    for i, limb in enumerate(LIMBS):
        if dz[i] == 0.0:
            continue
        q7 = q[8 * i : 8 * i + 7]
        out[8 * i : 8 * i + 7] = limb_ik(
            limb,
            feet[i] + np.array([0.0, 0.0, dz[i]]),
            q7,
            orientation=limb_pose(limb, q7)[1],
            iterations=CONTOUR_IK_ITERATIONS,
        )
    return out
