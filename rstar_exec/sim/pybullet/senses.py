"""The PyBullet robot's senses: the torso-front laser scanner and proprioception.

:class:`Senses` rides along a primitive through ``PhysicsWorld.run``'s monitor hook (it
only reads the world): every ``1 / TRACE_HZ`` s it samples the IMU and body state and
the torques just applied; at the scanner's rate (or once at the end of the step) it casts
the scan's rays with ``rayTestBatch`` (at most ``MAX_BATCH`` = 16,383 per call: 16,384
silently returns one fewer, bullet3 #4215) against static bodies only (the ground and
the terrain; the robot's own links never occlude, a simplification). The DEM after the
step bins the hits of the last ``MEMORY_SCANS`` scans (world points: the ground does not
move) in the final heading frame, so cells near the front wheels, which the scanner can
no longer see, come from the scans of the steps before.
"""

from __future__ import annotations

import functools
import math
from collections import deque
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim import dem as demlib
from rstar_exec.sim.observation import CHANNELS, TRACE_HZ, Observation
from rstar_exec.sim.pybullet.kinematics import wheel_centres
from rstar_exec.sim.pybullet.model import SLED_BOTTOM_Z, TORSO_COM, WHEEL_RADIUS
from rstar_exec.sim.pybullet.stepping import MONITOR_SLACK_S
from rstar_exec.sim.pybullet.terrain_body import STATIC_GROUP

if TYPE_CHECKING:
    from rstar_exec.sim.pybullet.world import PhysicsWorld
    from rstar_exec.sim.terrain_geometry import TerrainSpec

MAX_BATCH = 16_383
MEMORY_SCANS = 4
WHEEL_LINKS = (7, 15, 23, 31)


def stance_height(q32: np.ndarray) -> float:
    """Return the nominal height of the body's centre of mass above level ground in ``q32``.

    The lowest wheel's bottom, or the sled's when the limbs would put the body lower
    (the crouch rests near the sled), plus the torso's centre-of-mass offset. (Cached by
    posture: every primitive asks it for its two postures, ~0.5 ms of kinematics.)
    """
    return _stance_height(tuple(np.asarray(q32, float).tolist()))


@functools.lru_cache(maxsize=64)
def _stance_height(q: tuple[float, ...]) -> float:
    lowest = float(wheel_centres(np.array(q))[:, 2].min()) - WHEEL_RADIUS
    return max(-lowest, -SLED_BOTTOM_Z) + TORSO_COM[2]


def ray_directions(spec: TerrainSpec) -> np.ndarray:
    """Return the scan's unit ray directions in the torso frame, (N, 3)."""
    s = spec.scanner
    n_az = int(math.floor(2 * s.azimuth_half_deg / s.resolution_deg)) + 1
    n_el = int(math.floor((s.elevation_max_deg - s.elevation_min_deg) / s.resolution_deg)) + 1
    az = np.radians(-s.azimuth_half_deg + np.arange(n_az) * s.resolution_deg)
    el = np.radians(s.elevation_min_deg + np.arange(n_el) * s.resolution_deg)
    a, e = np.meshgrid(az, el)
    d = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)
    return d.reshape(-1, 3)


def apply_dem_noise(
    dem: np.ndarray, hidden: np.ndarray, spec: TerrainSpec, step: int
) -> tuple[np.ndarray, np.ndarray]:
    """Return the DEM and hidden mask after ``spec.dem_noise`` for unit step ``step``.

    Drawn from its own stream ``[seed, step, 1]``: first whether the scan is lost
    (probability ``drop_probability``: every cell NaN and hidden), else N(0, sigma^2)
    height noise on the cells that hold a height. Noise off: the arrays unchanged.
    """
    cfg = spec.dem_noise
    if cfg.sigma_m == 0.0 and cfg.drop_probability == 0.0:
        return dem, hidden
    rng = np.random.default_rng([cfg.seed, step, 1])  # not occlusion's stream
    out = np.array(dem, dtype=np.float64)
    if rng.random() < cfg.drop_probability:
        return np.full_like(out, np.nan), np.ones(out.shape, dtype=bool)
    noise = rng.standard_normal(out.shape) * cfg.sigma_m
    visible = np.isfinite(out)
    out[visible] += noise[visible]
    return out, hidden


class Senses:
    """Samples proprioception and scans during one primitive; yields an :class:`Observation`."""

    def __init__(
        self, world: PhysicsWorld, spec: TerrainSpec | None, imu_rng: np.random.Generator
    ) -> None:
        """Bind to a world; ``spec`` None: no scanner (proprioception only)."""
        self.world = world
        self.spec = spec
        self._rng = imu_rng
        self._dirs = None if spec is None else ray_directions(spec)
        self._scans: deque[np.ndarray] = deque(maxlen=MEMORY_SCANS)
        self._local_com = np.array(
            world._p.getDynamicsInfo(world.robot, -1, physicsClientId=world.cid)[3]
        )
        self.scan_wall_s = 0.0  # wall time spent scanning and binning (benchmarks)
        self.rays_cast = 0
        self._begin(0.0)

    def reset(self) -> None:
        """Forget earlier scans (a new run, a restored state)."""
        self._scans.clear()

    # -- one primitive -----------------------------------------------------------------
    def _begin(self, cmd_speed: float) -> None:
        self._cmd_speed = cmd_speed
        self._t: list[float] = []
        self._rows: list[np.ndarray] = []  # one (C,) row per sample
        self._next_sample = 0.0
        rate = 0.0 if self.spec is None else self.spec.scanner.rate_hz
        self._scan_period = math.inf if rate <= 0 else 1.0 / rate
        self._next_scan = self._scan_period

    def begin(self, cmd_speed: float) -> None:
        """Start a primitive commanded at ``cmd_speed`` m/s (0 for a transition)."""
        self._begin(cmd_speed)
        self._sample(0.0, np.zeros(32))

    def monitor(self, t: float, tau: np.ndarray) -> float:
        """The world's step hook: sample at ``TRACE_HZ``, scan at the scanner's rate.

        Returns when it is next due (the world skips the steps in between: they would
        do nothing here).
        """
        if t + MONITOR_SLACK_S >= self._next_sample:
            self._sample(t, tau)
        if t + MONITOR_SLACK_S >= self._next_scan:
            self._next_scan += self._scan_period
            self.scan()
        return min(self._next_sample, self._next_scan)

    def _sample(self, t: float, tau: np.ndarray) -> None:
        p, c, w = self.world._p, self.world.cid, self.world
        pos, orn = p.getBasePositionAndOrientation(w.robot, physicsClientId=c)
        lin, _ = p.getBaseVelocity(w.robot, physicsClientId=c)
        roll, pitch, yaw = p.getEulerFromQuaternion(orn)
        noise = self.spec.imu_noise_rad if self.spec is not None else 0.0
        n_pitch, n_roll = self._rng.standard_normal(2) * noise if noise else (0.0, 0.0)
        cy, sy = math.cos(yaw), math.sin(yaw)
        tq = np.abs(np.asarray(tau, float)).reshape(4, 8)
        row = np.empty(len(CHANNELS))
        row[0] = -pitch + n_pitch  # PyBullet's pitch is nose-down positive
        row[1] = roll + n_roll
        row[2] = self._cmd_speed
        row[3] = cy * lin[0] + sy * lin[1]
        row[4] = -sy * lin[0] + cy * lin[1]
        row[5] = lin[2]
        row[6] = pos[2] - w.terrain.height_under(pos[0], pos[1])
        row[7:11] = np.sqrt((tq[:, :7] ** 2).sum(axis=1))
        row[11:15] = tq[:, 7]
        self._t.append(t)
        self._rows.append(row)
        self._next_sample += 1.0 / TRACE_HZ

    # -- the scanner -------------------------------------------------------------------
    def _torso_frame(self) -> tuple[np.ndarray, np.ndarray]:
        p, c, w = self.world._p, self.world.cid, self.world
        pos, orn = p.getBasePositionAndOrientation(w.robot, physicsClientId=c)
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return np.array(pos) - rot @ self._local_com, rot

    def scan(self) -> None:
        """Cast one scan from the torso's front and keep its hits (world points)."""
        if self.spec is None or self._dirs is None:
            return
        from time import perf_counter

        t0 = perf_counter()
        p, c = self.world._p, self.world.cid
        origin, rot = self._torso_frame()
        start = origin + rot @ np.array(self.spec.scanner.mount_m)
        dirs = self._dirs @ rot.T
        ends = start + dirs * self.spec.scanner.range_m
        hits: list[tuple[float, float, float]] = []
        froms = np.broadcast_to(start, ends.shape)
        for k in range(0, len(ends), MAX_BATCH):
            res = p.rayTestBatch(
                froms[k : k + MAX_BATCH].tolist(),
                ends[k : k + MAX_BATCH].tolist(),
                collisionFilterMask=STATIC_GROUP,
                physicsClientId=c,
            )
            hits.extend(r[3] for r in res if r[0] >= 0)
        self.rays_cast += len(ends)
        self._scans.append(np.asarray(hits, dtype=np.float64).reshape(-1, 3))
        self.scan_wall_s += perf_counter() - t0

    def heading(self) -> tuple[demlib.Pose2, np.ndarray]:
        """Return the heading frame now and the plane through the four wheel contacts."""
        p, c, w = self.world._p, self.world.cid, self.world
        pos, orn = p.getBasePositionAndOrientation(w.robot, physicsClientId=c)
        yaw = p.getEulerFromQuaternion(orn)[2]
        states = p.getLinkStates(w.robot, list(WHEEL_LINKS), physicsClientId=c)
        contacts = np.array([s[4] for s in states]) - np.array([0.0, 0.0, WHEEL_RADIUS])
        return demlib.Pose2(pos[0], pos[1], yaw), demlib.contact_plane(contacts)

    def finish(
        self,
        *,
        mode: str | None,
        posture: str,
        time_in_mode_s: float,
        step: int,
        stance_height_m: float = math.nan,
    ) -> Observation:
        """Close the primitive: the end scan (rate 0), the DEM with occlusion, the summary."""
        from time import perf_counter

        extra: dict[str, object] = {}
        if self.spec is not None:
            if self._scan_period == math.inf:
                self.scan()
            t0 = perf_counter()
            pose, plane = self.heading()
            pts = np.concatenate(list(self._scans)) if self._scans else np.zeros((0, 3))
            dem = demlib.dem_from_points(pts, pose, plane)
            occ = self.spec.occlusion
            hidden = demlib.occlusion_mask(
                occ.kind, occ.fraction, np.random.default_rng([occ.seed, step])
            )
            dem[hidden] = np.nan
            dem, hidden = apply_dem_noise(dem, hidden, self.spec, step)
            truth = demlib.dem_truth(self.world.terrain.hmap, pose, plane)
            g = demlib.GRID
            extra = {
                "dem": dem,
                "dem_truth": truth,
                "dem_hidden": hidden,
                "dem_cell_m": g.cell_m,
                "dem_x0_m": g.x0_m,
                "dem_y0_m": g.y0_m,
                "rays": len(self._dirs) * len(self._scans) if self._dirs is not None else 0,
            }
            self.scan_wall_s += perf_counter() - t0
        return Observation.build(
            np.array(self._t),
            np.array(self._rows),
            mode=mode,
            posture=posture,
            time_in_mode_s=time_in_mode_s,
            stance_height_m=stance_height_m,
            **extra,
        )
