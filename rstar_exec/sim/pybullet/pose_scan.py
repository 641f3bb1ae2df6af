"""Scans from placed poses: the robot's real scanner and DEM, without driving a gait.

For seed 001's DEM corpus the robot is *placed* at poses along a course rather than
driven: at each pose its torso is set (``resetBasePositionAndOrientation``) where its
wheels in the stance posture would rest on the height map, and the torso scanner casts its
rays (:meth:`Senses.scan`, PyBullet ``rayTestBatch`` against the terrain, as in a drive).
The DEM after each pose bins the last ``MEMORY_SCANS`` scans in that pose's heading frame
with the wheel-contact plane (:func:`dem.dem_from_points`), exactly as after a unit step;
so poses a unit step apart reproduce a drive's memory of the ground near the front wheels.

What differs from a drive: the body's attitude comes from the terrain under the four
wheels (the least-squares plane through the highest ground under each wheel), not from the
dynamics (no suspension sag, no wheel sinking onto an edge's corner). The scanner, its
rays, the binning and the contact plane are the drive's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim import dem as demlib
from rstar_exec.sim.pybullet.kinematics import wheel_centres
from rstar_exec.sim.pybullet.model import WHEEL_RADIUS

if TYPE_CHECKING:
    from rstar_exec.sim.heightmap import HeightMap
    from rstar_exec.sim.pybullet.plant import PybulletPlant

FOOT_HALF_X_M = 0.06  # the patch under a wheel whose highest point it rests on (m)
FOOT_HALF_Y_M = 0.04


def ground_under(hmap: HeightMap | None, x: float, y: float) -> float:
    """Return the highest height-map sample in a wheel's patch at (x, y) (0 without a map)."""
    if hmap is None:
        return 0.0
    gx, gy = np.meshgrid(
        np.linspace(x - FOOT_HALF_X_M, x + FOOT_HALF_X_M, 7),
        np.linspace(y - FOOT_HALF_Y_M, y + FOOT_HALF_Y_M, 5),
    )
    z = hmap.height_at(gx, gy)
    z = np.where(np.isnan(z), float(hmap.heights.min()) - 1.0, z)
    return float(z.max())


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Placement:
    """A torso pose on the terrain: its origin and rotation, the wheel contacts, attitude."""

    origin: np.ndarray  # (3,) torso frame origin in the world
    rot: np.ndarray  # (3, 3) torso to world
    contacts: np.ndarray  # (4, 3) world points under the wheels
    pitch_deg: float  # nose up positive (the Observation's convention)
    roll_deg: float  # left side up positive... as PyBullet's roll

    def pose2(self, local_com: np.ndarray) -> demlib.Pose2:
        """Return the heading frame of the body's centre of mass, as ``Senses.heading``."""
        com = self.origin + self.rot @ local_com
        yaw = math.atan2(self.rot[1, 0], self.rot[0, 0])
        return demlib.Pose2(float(com[0]), float(com[1]), yaw)


def place(hmap: HeightMap | None, q32: np.ndarray, x: float, y: float, yaw: float) -> Placement:
    """Rest the torso in posture ``q32`` on the map, its origin over (x, y), heading ``yaw``.

    Two passes: the wheels' (x, y) under a level torso give the ground under each wheel
    (:func:`ground_under`); the plane through those four points tilts the torso (its z
    axis along the plane's normal, its x axis the heading projected on the plane); the
    wheels are then looked up again under the tilted torso, and the torso is raised so the
    wheels' bottoms sit on the plane on average.
    """
    wc = wheel_centres(np.asarray(q32, float))
    rot = _rz(yaw)
    origin = np.array([x, y, 0.0])
    contacts = np.zeros((4, 3))
    for _ in range(2):
        world = origin + wc @ rot.T
        contacts = np.array(
            [[p[0], p[1], ground_under(hmap, float(p[0]), float(p[1]))] for p in world]
        )
        a, b, c = demlib.contact_plane(contacts)
        n = np.array([-b, -c, 1.0])
        n /= np.linalg.norm(n)
        head = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        fx = head - n * (head @ n)
        fx /= np.linalg.norm(fx)
        rot = np.column_stack([fx, np.cross(n, fx), n])
        world = origin + wc @ rot.T
        plane_z = a + b * world[:, 0] + c * world[:, 1]
        origin[2] += float(np.mean(plane_z - (world[:, 2] - WHEEL_RADIUS)))
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, rot[2, 0]))))  # nose up positive
    roll = math.degrees(math.atan2(rot[2, 1], rot[2, 2]))
    return Placement(origin, rot, contacts, pitch, roll)


def _quat(rot: np.ndarray) -> tuple[float, float, float, float]:
    """Return the (x, y, z, w) quaternion of a rotation matrix (Shepperd: the largest term)."""
    m = rot
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > max(m[0, 0], m[1, 1], m[2, 2]):
        s = 2.0 * math.sqrt(1.0 + tr)
        return (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4
    if m[0, 0] >= m[1, 1] and m[0, 0] >= m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        return s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s
    if m[1, 1] >= m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        return (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s
    s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
    return (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s


@dataclass(frozen=True)
class PoseScan:
    """One placed pose's DEM (NaN where no ray hit), its truths and the body's attitude."""

    dem: np.ndarray  # (rows, cols)
    truth_max: np.ndarray  # per-cell maximum of the map (dem.dem_truth, 5 x 5 samples)
    truth_centre: np.ndarray  # the map at each cell's centre
    pitch_deg: float
    roll_deg: float
    pose: demlib.Pose2


def scan_course(
    plant: PybulletPlant, q32: np.ndarray, poses: list[tuple[float, float, float]]
) -> list[PoseScan]:
    """Place the robot at each ``(x, y, yaw)`` in turn, scan, and return each pose's DEM.

    The scanner's memory is cleared first, so the first ``MEMORY_SCANS - 1`` DEMs of a
    course bin fewer scans (as at the start of a drive).
    """
    w, senses = plant.world, plant._senses
    p, c = w._p, w.cid
    hmap = w.terrain.hmap
    local_com = senses._local_com
    for j, qj in enumerate(np.asarray(q32, float)):
        p.resetJointState(w.robot, j, float(qj), 0.0, physicsClientId=c)
    senses.reset()
    out = []
    for x, y, yaw in poses:
        pl = place(hmap, q32, x, y, yaw)
        com = pl.origin + pl.rot @ local_com
        p.resetBasePositionAndOrientation(w.robot, com.tolist(), _quat(pl.rot), physicsClientId=c)
        senses.scan()
        pose = pl.pose2(local_com)
        wheels = pl.origin + wheel_centres(np.asarray(q32, float)) @ pl.rot.T
        plane = demlib.contact_plane(wheels - np.array([0.0, 0.0, WHEEL_RADIUS]))
        pts = np.concatenate(list(senses._scans)) if senses._scans else np.zeros((0, 3))
        dem = demlib.dem_from_points(pts, pose, plane)
        out.append(
            PoseScan(
                dem,
                demlib.dem_truth(hmap, pose, plane),
                demlib.dem_truth(hmap, pose, plane, oversample=1),
                pl.pitch_deg,
                pl.roll_deg,
                pose,
            )
        )
    return out
