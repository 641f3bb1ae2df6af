"""One PyBullet world: the ground, the robot, and the stepping loop with PD and metering.

The world is built once per plant (one DIRECT client per process, docs/robot.md) and
re-used across runs with ``saveState``/``restoreState``; motor commands are re-sent on
every step anyway (torque commands last one step), so a restore loses nothing.

Ground: one plane whose friction is the scenario surface's under the body (changed when
the robot crosses into a new segment), and whose slope is modelled by tilting gravity
(the robot feels the along-track component of its weight; the plane stays level, so a
slope change at a segment boundary is a change of gravity, not a kink in the ground).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rstar_exec.errors import PlantError
from rstar_exec.sim.pybullet import stepping
from rstar_exec.sim.pybullet.model import N_JOINTS, WHEEL_RADIUS, joint_names, write_urdf
from rstar_exec.sim.pybullet.motor import (
    EnergyMeter,
    MotorModel,
    copper_coefficients,
)
from rstar_exec.sim.pybullet.reference import Reference, ReferenceTable
from rstar_exec.sim.pybullet.stepping import Monitor, TableGuard
from rstar_exec.sim.pybullet.terrain_body import TerrainSlot

GRAVITY = 9.81
WHEEL_ROLLING_FRICTION = 0.0024  # m: rolling-resistance coefficient 0.02 x wheel radius 0.12
GROUND_FRICTION = 1.0  # contact mu = mu_wheel x mu_ground: the physical mu sits on the robot


@dataclass(frozen=True, slots=True)
class WorldConfig:
    """Frozen settings of one world."""

    dt: float = 0.002
    solver_iterations: int = 30
    gui: bool = False
    motor: MotorModel = MotorModel()


def import_pybullet():  # noqa: ANN201 - the pybullet module (untyped)
    """Import pybullet with its ``pybullet build time: ...`` banner silenced.

    The banner is printed from C at import (to file descriptor 1 on a terminal, 2
    otherwise), past Python's ``sys.stdout``, so it would land in the output of
    ``rstar uplink``. Both descriptors point at the null device for the import, and C's
    stdio buffers are flushed before they are put back.
    """
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stdout.flush()
    sys.stderr.flush()
    saved = (os.dup(1), os.dup(2))
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        import pybullet

        _flush_c_stdio()
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)
    return pybullet


def _flush_c_stdio() -> None:
    """Flush C's stdio buffers (a buffered banner would be written after the restore)."""
    import ctypes

    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to ask: nothing buffered by us
        pass


class PhysicsWorld:
    """A PyBullet client holding the ground and the robot, stepped under PD torque control."""

    def __init__(self, config: WorldConfig, friction: float, start_q: np.ndarray) -> None:
        """Connect, build the ground and robot, settle it in ``start_q`` and save the state.

        Raises:
            PlantError: when PyBullet cannot connect or load the robot.
        """
        p = import_pybullet()
        self._p = p
        self.config = config
        self.cid = -1
        if (
            config.gui
            and sys.platform.startswith("linux")
            and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        ):
            # pybullet's GUI calls exit() when there is no X server: refuse first
            raise PlantError("no display for the PyBullet viewer (DISPLAY is not set)")
        self.cid = p.connect(p.GUI if config.gui else p.DIRECT)
        if self.cid < 0:
            raise PlantError("could not connect to PyBullet")
        c = self.cid
        p.setPhysicsEngineParameter(
            fixedTimeStep=config.dt,
            numSubSteps=0,
            numSolverIterations=config.solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        p.setGravity(0, 0, -GRAVITY, physicsClientId=c)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
        self.ground = p.createMultiBody(0, plane, physicsClientId=c)
        p.changeDynamics(
            self.ground,
            -1,
            lateralFriction=GROUND_FRICTION,
            restitution=0.0,
            rollingFriction=0.0,
            spinningFriction=0.0,
            physicsClientId=c,
        )
        try:
            self.robot = p.loadURDF(
                str(write_urdf()),
                basePosition=(0, 0, 1.2),
                flags=p.URDF_USE_INERTIA_FROM_FILE,
                physicsClientId=c,
            )
        except p.error as exc:  # pragma: no cover - depends on the file system
            raise PlantError(f"could not load the robot: {exc}") from None
        names = [
            p.getJointInfo(self.robot, j, physicsClientId=c)[1].decode()
            for j in range(p.getNumJoints(self.robot, physicsClientId=c))
        ]
        if tuple(names) != joint_names():
            raise PlantError("robot joints are not in the shared order")
        # the terrain body exists from the start, so every saved state restores, and it
        # comes last: rebuilt, it is appended where it was (terrain_body)
        self.terrain = TerrainSlot(p, c, self.ground)
        self.joints = list(range(N_JOINTS))
        # activationState goes in a call of its own: given together with lateralFriction,
        # pybullet 3.2.7 silently drops the friction (measured: links kept the default 0.5)
        p.changeDynamics(
            self.robot, -1, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c
        )
        for link in range(-1, N_JOINTS):
            p.changeDynamics(
                self.robot,
                link,
                linearDamping=0.0,
                angularDamping=0.0,
                lateralFriction=friction,
                restitution=0.0,
                physicsClientId=c,
            )
        for link in range(7, N_JOINTS, 8):
            p.changeDynamics(
                self.robot, link, rollingFriction=WHEEL_ROLLING_FRICTION, physicsClientId=c
            )
        # the default velocity motors would fight the PD: switch them off (docs/robot.md)
        p.setJointMotorControlArray(
            self.robot, self.joints, p.VELOCITY_CONTROL, forces=[0.0] * N_JOINTS, physicsClientId=c
        )
        self.k_cu = copper_coefficients(config.motor)
        self.t = 0.0
        self.physics_wall_s = 0.0  # wall time spent inside stepSimulation (benchmarks)
        self.integral = np.zeros(N_JOINTS)
        self.friction = friction
        self.slope_deg = 0.0
        self.external_force_n = 0.0
        self.max_tick_jump_m = 0.0  # the largest body move between two ticks of the last run
        self._place(start_q)

    # -- state -------------------------------------------------------------------------
    def _place(self, q: np.ndarray) -> None:
        """Put the robot in joint configuration ``q`` standing on the ground, at rest."""
        p, c = self._p, self.cid
        for j in self.joints:
            p.resetJointState(self.robot, j, float(q[j]), 0.0, physicsClientId=c)
        p.resetBasePositionAndOrientation(self.robot, (0, 0, 2.0), (0, 0, 0, 1), physicsClientId=c)
        lowest = min(
            p.getAABB(self.robot, link, physicsClientId=c)[0][2] for link in range(-1, N_JOINTS)
        )
        p.resetBasePositionAndOrientation(
            self.robot, (0, 0, 2.0 - lowest + 0.002), (0, 0, 0, 1), physicsClientId=c
        )

    def save(self) -> int:
        """Return a saved-state id of the world as it is now."""
        return self._p.saveState(physicsClientId=self.cid)

    def restore(self, state_id: int, t: float = 0.0) -> None:
        """Restore a saved state (motor commands are re-sent every step, so nothing is lost)."""
        self._p.restoreState(stateId=state_id, physicsClientId=self.cid)
        self.t = t
        self.integral[:] = 0.0

    def reset_to(self, state: dict[str, list[float]], t: float = 0.0) -> None:
        """Put the robot back in a :meth:`full_state` as :meth:`restore` would (no integral)."""
        self.set_full_state(state)
        self.t = t
        self.integral[:] = 0.0

    def full_state(self) -> dict[str, list[float]]:
        """Return the robot's dynamic state as JSON lists (base pose and twist, joints)."""
        p, c = self._p, self.cid
        pos, orn = p.getBasePositionAndOrientation(self.robot, physicsClientId=c)
        lin, ang = p.getBaseVelocity(self.robot, physicsClientId=c)
        q, qd = self.joint_state()
        return {
            "base": [*pos, *orn, *lin, *ang],
            "q": q.tolist(),
            "qd": qd.tolist(),
            "integral": self.integral.tolist(),
        }

    def set_full_state(self, state: dict[str, list[float]]) -> None:
        """Put the robot in a :meth:`full_state` (resets: contacts re-form on the next step).

        Raises:
            ValueError: a state of the wrong shape or with non-finite values.
        """
        base = [float(v) for v in state["base"]]
        q, qd, integral = (np.array(state[k], float) for k in ("q", "qd", "integral"))
        if len(base) != 13 or not all(a.shape == (N_JOINTS,) for a in (q, qd, integral)):
            raise ValueError("robot state of the wrong shape")
        if not (
            np.isfinite(base).all()
            and np.isfinite(q).all()
            and np.isfinite(qd).all()
            and np.isfinite(integral).all()
        ):
            raise ValueError("robot state with non-finite values")
        p, c = self._p, self.cid
        p.resetBasePositionAndOrientation(self.robot, base[0:3], base[3:7], physicsClientId=c)
        p.resetBaseVelocity(self.robot, base[7:10], base[10:13], physicsClientId=c)
        for j in self.joints:
            p.resetJointState(self.robot, j, float(q[j]), float(qd[j]), physicsClientId=c)
        self.integral[:] = integral

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if self.cid >= 0:
            try:
                self._p.disconnect(physicsClientId=self.cid)
            finally:
                self.cid = -1

    # -- environment -------------------------------------------------------------------
    def set_friction(self, friction: float) -> None:
        """Set the robot's contact friction (the ground is 1.0: this is the contact mu)."""
        if friction != self.friction:
            for link in range(-1, N_JOINTS):
                self._p.changeDynamics(
                    self.robot, link, lateralFriction=friction, physicsClientId=self.cid
                )
            self.friction = friction

    def set_slope(self, slope_deg: float) -> None:
        """Tilt gravity for a slope of ``slope_deg`` (uphill along +x is positive)."""
        if slope_deg != self.slope_deg:
            a = math.radians(slope_deg)
            self._p.setGravity(
                -GRAVITY * math.sin(a), 0, -GRAVITY * math.cos(a), physicsClientId=self.cid
            )
            self.slope_deg = slope_deg

    # -- measurement -------------------------------------------------------------------
    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Return joint angles and speeds (32 each)."""
        states = self._p.getJointStates(self.robot, self.joints, physicsClientId=self.cid)
        both = np.array([s[:2] for s in states])
        return both[:, 0].copy(), both[:, 1].copy()

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the base centre of mass position and its orientation quaternion."""
        pos, orn = self._p.getBasePositionAndOrientation(self.robot, physicsClientId=self.cid)
        return np.array(pos), np.array(orn)

    def tilt_rad(self) -> float:
        """Return the angle between the body's up axis and the world's up axis."""
        _, orn = self.base_pose()
        m = self._p.getMatrixFromQuaternion(orn)
        return math.acos(max(-1.0, min(1.0, m[8])))

    def wheel_contacts(self) -> int:
        """Return how many wheels touch the ground now."""
        n = 0
        for link in range(7, N_JOINTS, 8):
            if any(
                self._p.getContactPoints(self.robot, g, linkIndexA=link, physicsClientId=self.cid)
                for g in self.terrain.ground_bodies()
            ):
                n += 1
        return n

    def wheel_ground_contact(self, leg: int) -> tuple[float, float]:
        """Return one wheel's normal force on the ground (N) and the height it stands at.

        The height is the wheel centre's less a radius (where the gaits put the ground
        under a wheel, on a riser's edge too); (0, NaN) when the wheel touches nothing.
        The walk's guarded set-down reads it every step.
        """
        link = 8 * leg + 7
        force = 0.0
        for g in self.terrain.ground_bodies():
            for cp in self._p.getContactPoints(
                self.robot, g, linkIndexA=link, physicsClientId=self.cid
            ):
                force += cp[9]
        if force <= 0.0:
            return 0.0, math.nan
        centre = self._p.getLinkState(self.robot, link, physicsClientId=self.cid)[4]
        return force, centre[2] - WHEEL_RADIUS

    def lowest_point_z(self) -> float:
        """Return the lowest z of the torso and sled box (ground contact of the belly)."""
        return self._p.getAABB(self.robot, -1, physicsClientId=self.cid)[0][2]

    # -- stepping ----------------------------------------------------------------------
    def ticks(self, duration_s: float) -> int:
        """Return how many physics steps a run of ``duration_s`` takes (at least one)."""
        return max(int(round(duration_s / self.config.dt)), 1)

    def run(
        self,
        reference: Reference | ReferenceTable,
        duration_s: float,
        meter: EnergyMeter,
        wheel_hold: np.ndarray,
        force_n: Callable[[float], float] | None = None,
        ki: np.ndarray | None = None,
        monitor: Monitor | None = None,
        guard: TableGuard | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step for ``duration_s`` tracking ``reference``; meter the energy; return (q, qd).

        The loop itself is ``stepping.run`` (the arguments are described there; a
        ``live`` reference, which reads the world as it runs, is asked tick by tick
        there). Also sets
        ``max_tick_jump_m``: the largest distance the torso's centre of mass moved
        between two ticks of this run (the plausibility rule's per-tick evidence).

        Raises:
            ValueError: a reference table whose length is not the run's ticks.
        """
        return stepping.run(
            self, reference, duration_s, meter, wheel_hold, force_n, ki, monitor, guard
        )
