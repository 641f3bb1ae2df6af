"""``PybulletPlant``: the physics robot behind the ``Plant`` protocol.

One world per process and settings, built once and re-used: a new plant restores the
saved start state (``restoreState``, microseconds) instead of reloading the model
(docs/robot.md). Each ``execute`` runs one feasibility-graph edge as a real motion and
reports body displacement along +x (with the scenario's seeded odometry noise) and the
electrical energy of the torques commanded (``motor.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from rstar_exec.errors import PlantError
from rstar_exec.sim.plant import Outcome
from rstar_exec.sim.pybullet import conform, gaits, posture_check
from rstar_exec.sim.pybullet.footing import PerceivedGround, ProbingReference, stride_footing
from rstar_exec.sim.pybullet.model import WHEEL_RADIUS
from rstar_exec.sim.pybullet.motor import LIMB_SLOTS, WHEEL_HOLD, EnergyMeter, MotorModel
from rstar_exec.sim.pybullet.posture_check import JOINT_TOLERANCE_RAD as JOINT_TOLERANCE_RAD
from rstar_exec.sim.pybullet.senses import Senses, stance_height
from rstar_exec.sim.pybullet.transition_guard import GuardedReference
from rstar_exec.sim.pybullet.world import PhysicsWorld, WorldConfig
from rstar_exec.sim.scenario import PatchSlip, PullSlip

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.feasibility_graph.model import Primitive
    from rstar_exec.sim.observation import Observation
    from rstar_exec.sim.scenario import Scenario

START_SETTLE_S = 3.0  # long enough for the pitch integrators to take up the weight

# Worlds by (dt, solver iterations, start posture joints): the imperative shell's cache,
# so that a campaign's many plants in one process share one client (never reload).
_WORLDS: dict[tuple, tuple[PhysicsWorld, int]] = {}

_START: dict[int, dict] = {}  # each world's start state as values (terrain worlds reset to it)

_WHEEL_LINKS = (7, 15, 23, 31)
_GAITS: dict[str, Callable[..., gaits.Motion]] = {
    "DRIVE": gaits.drive,
    "INCHWORM": gaits.inchworm,
    "SCULL": gaits.scull,
    "WALK": gaits.walk,
}
# on shaped ground these follow the ground's twist (conform.py): keyframes, mode
_CONFORMING: dict[
    str, tuple[Callable[[float], tuple[np.ndarray, ...]], Callable[..., gaits.Motion]]
] = {
    "INCHWORM": (conform.inchworm_travel, gaits.inchworm),
    "SCULL": (conform.scull_travel, gaits.scull),
}


def _entropy(seed: int | np.random.SeedSequence) -> list[int]:
    if isinstance(seed, np.random.SeedSequence):
        e: Any = seed.entropy
        return [int(v) for v in (e if isinstance(e, (list, tuple)) else [e or 0])]
    return [int(seed)]


def _world(config: WorldConfig, friction: float, q0: np.ndarray) -> tuple[PhysicsWorld, int]:
    key = (config, tuple(q0.tolist()))
    if config.gui or key not in _WORLDS:
        world = PhysicsWorld(config, friction, q0)
        meter, hold = EnergyMeter(), np.zeros(4)
        charged = np.ones(len(q0), bool)
        zero = np.zeros(len(q0))
        world.run(lambda t: (q0, zero, gaits.ANCHORED, charged), START_SETTLE_S, meter, hold)
        entry = (world, world.save())
        _START[id(world)] = world.full_state()
        if config.gui:
            return entry
        _WORLDS[key] = entry
    return _WORLDS[key]


class PybulletPlant:
    """The simulated RoboSimian-style robot.

    Args:
        scenario: terrain (friction, slope per segment), rope pulls, faults, noise.
        graph: the feasibility graph: posture joint targets, primitive units and times.
        seed: seeds the odometry and power noise (same draws, in the same order, as the
            surrogate: two standard normals per mobility step).
        gui: open the PyBullet viewer (a fresh world; never cached).
        dt: physics time step in seconds.
        posture: the starting posture (None: the graph's safe posture).
        motor: the gains and motor constants (``MotorModel()``: the shipped set;
            ``motor.CLIMBING_MOTOR`` turns on the driven wheels' speed-loop integral).
    """

    def __init__(
        self,
        scenario: Scenario,
        graph: FeasibilityGraph,
        seed: int | np.random.SeedSequence = 0,
        *,
        gui: bool = False,
        dt: float = 0.002,
        posture: str | None = None,
        solver_iterations: int = 30,
        motor: MotorModel | None = None,
    ) -> None:
        if not (0.0002 <= dt <= 0.004):
            raise PlantError(f"dt {dt} s is outside [0.0002, 0.004] (PD stability, notes)")
        if any(isinstance(s, PatchSlip) for s in scenario.slips):
            # no silent flat-ground figures: the scenario door refuses this, located
            raise PlantError("the pybullet plant does not model a patch slip")
        self.scenario = scenario
        self.graph = graph
        self.posture: str = graph.safe_posture if posture is None else posture
        if self.posture not in graph.postures:
            raise PlantError(f"unknown start posture {self.posture!r}")
        self._rng = np.random.default_rng(seed)
        self.config = WorldConfig(
            dt=dt, solver_iterations=solver_iterations, gui=gui, motor=motor or MotorModel()
        )
        q0 = np.array(graph.postures[self.posture].joints)
        friction = scenario.surface_at(0.0).friction
        self.world, state = _world(self.config, friction, q0)
        if scenario.terrain is None:
            self.world.terrain.set(None)  # the placeholder back first: the state restores
            self.world.restore(state)
            self.world.terrain.set(None)
        else:
            # restoreState refuses a world holding a heightfield (measured): reset the
            # robot to the saved start instead (not bit-identical across plants: the
            # contact solver's warm start is not reset; pybullet-notes)
            self.world.terrain.set(scenario.terrain.height_map())
            self.world.reset_to(_START[id(self.world)])
        self.world.set_friction(friction)
        self.world.set_slope(scenario.segment_at(0.0).slope_deg)
        # the IMU's noise has its own stream: the odometry/power draws stay the surrogate's
        self._senses = Senses(
            self.world, scenario.terrain, np.random.default_rng([0x1A4, *_entropy(seed)])
        )
        self._mode: str | None = graph.posture(self.posture).mode
        self._mode_time_s = 0.0
        self._x_origin = float(self.world.base_pose()[0][0])
        self.time_s = 0.0
        self.steps = 0
        self._wheel_hold = self.world.joint_state()[0][7::8].copy()
        self._armed = [math.nan] * len(scenario.slips)
        self._fault_left = [f.count if f.count is not None else -1 for f in scenario.faults]
        self._ground = PerceivedGround()  # every DEM cell seen so far (the walk's footholds)
        self.guard_check = True  # False: the guards record their trace but never trip
        self.last_guard: GuardedReference | None = None  # the last primitive's guard

    @property
    def position_m(self) -> float:
        """Return the body's true displacement along +x since the start."""
        return float(self.world.base_pose()[0][0]) - self._x_origin

    def snapshot(self) -> dict:
        """Return the plant's state (not its generator) as JSON values, for a resume.

        Restoring it resets joint and base states: a resumed run continues from the same
        pose and speeds, close to but not bit-identical with an uninterrupted one (the
        contact solver's warm start is not in the snapshot; docs/robot.md).
        """
        return {
            "kind": "pybullet",
            "scenario": self.scenario.scenario,
            "posture": self.posture,
            "time_s": self.time_s,
            "steps": self.steps,
            "x_origin": self._x_origin,
            "wheel_hold": self._wheel_hold.tolist(),
            "armed": [None if math.isnan(a) else a for a in self._armed],
            "fault_left": list(self._fault_left),
            "robot": self.world.full_state(),
        }

    def restore(self, snap: dict) -> None:
        """Return to a :meth:`snapshot` of a plant on the same scenario and graph.

        Raises:
            ValueError: a snapshot of another shape or scenario (the plant is unchanged).
        """
        try:
            if snap["kind"] != "pybullet" or snap["scenario"] != self.scenario.scenario:
                raise ValueError("a snapshot of another plant or scenario")
            posture = str(snap["posture"])
            clock, x0 = float(snap["time_s"]), float(snap["x_origin"])
            steps = int(snap["steps"])
            hold = np.array(snap["wheel_hold"], float)
            armed = [math.nan if a is None else float(a) for a in snap["armed"]]
            left = [int(c) for c in snap["fault_left"]]
            robot = snap["robot"]
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"not a pybullet snapshot: {exc}") from None
        if (
            posture not in self.graph.postures
            or hold.shape != (4,)
            or len(armed) != len(self._armed)
            or len(left) != len(self._fault_left)
            or not all(math.isfinite(v) for v in (clock, x0, *hold))
        ):
            raise ValueError("pybullet snapshot of another scenario or corrupt")
        self.world.set_full_state(robot)  # validates before it changes anything
        self.posture, self.time_s, self.steps, self._x_origin = posture, clock, steps, x0
        self._wheel_hold[:] = hold
        self._armed, self._fault_left = armed, left
        self._senses.reset()
        self._ground.clear()
        seg = self.scenario.segment_at(self.position_m)
        self.world.set_friction(self._friction_here(seg.surface))
        self.world.set_slope(seg.slope_deg)

    def reseed(self, rng: np.random.Generator) -> None:
        """Draw the plant's noise from ``rng`` from now on."""
        self._rng = rng

    def close(self) -> None:
        """Release a viewer world (cached headless worlds stay for re-use)."""
        if self.config.gui:
            self.world.close()

    def _friction_here(self, segment_surface: str) -> float:
        # a terrain feature's surface under the body centre wins over the segment's
        # (one friction for the whole robot: per-wheel friction is not modelled)
        name = segment_surface
        hmap = self.world.terrain.hmap
        if hmap is not None:
            pos = self.world.base_pose()[0]
            name = hmap.surface_at(float(pos[0]), float(pos[1])) or segment_surface
        return self.scenario.surfaces[name].friction

    # -- one edge ------------------------------------------------------------------
    def _motion(self, primitive: Primitive) -> tuple[gaits.Motion, ProbingReference | None]:
        """Return the primitive's motion and, for a crawl on shaped ground, its prober.

        On shaped ground a transition starts from the joints as they are (a crawl over
        uneven footholds does not end in the posture's exact values) and a crawl stride
        places its feet on the perceived ground (``footing.py``).

        Raises:
            ValueError: a foothold the limbs cannot reach (the gait's IK).
        """
        q_from = np.array(self.graph.postures[primitive.from_posture].joints)
        q_to = np.array(self.graph.postures[primitive.to_posture].joints)
        shaped = self.scenario.terrain is not None
        if primitive.kind == "transition":
            q_now = self.world.joint_state()[0] if shaped else q_from
            return gaits.transition(q_now, q_to, primitive.duration_s), None
        if primitive.mode == "WALK" and shaped:
            return self._stride(q_from, primitive)
        if primitive.mode in _CONFORMING and shaped:
            return self._conformed(q_from, primitive), None
        gait = _GAITS[primitive.mode or ""]
        return gait(q_from, primitive.distance_m, primitive.duration_s), None

    def _stride(
        self, q_stance: np.ndarray, primitive: Primitive
    ) -> tuple[gaits.Motion, ProbingReference]:
        w = self.world
        centres = np.array(
            [s[4] for s in w._p.getLinkStates(w.robot, list(_WHEEL_LINKS), physicsClientId=w.cid)]
        )
        contacts = centres - np.array([0.0, 0.0, WHEEL_RADIUS])
        yaw = float(w._p.getEulerFromQuaternion(w.base_pose()[1])[2])
        footing = stride_footing(contacts, yaw, primitive.distance_m, self._ground)
        q_now = w.joint_state()[0]

        def plan(f: gaits.Footing) -> gaits.Motion:
            return gaits.walk(q_stance, primitive.distance_m, primitive.duration_s, f, q_now)

        motion = plan(footing)
        return motion, ProbingReference(
            motion,
            footing,
            plan,
            w.wheel_ground_contact,
            float(contacts[:, 2].mean()),
            dt=self.config.dt,
            ticks=w.ticks(motion.duration_s),
        )

    def _conformed(self, q_stance: np.ndarray, primitive: Primitive) -> gaits.Motion:
        """Return an inch-worm or scull cycle fitted to the ground's twist (``conform.py``)."""
        w = self.world
        centres = np.array(
            [s[4] for s in w._p.getLinkStates(w.robot, list(_WHEEL_LINKS), physicsClientId=w.cid)]
        )
        yaw = float(w._p.getEulerFromQuaternion(w.base_pose()[1])[2])
        travel, gait = _CONFORMING[primitive.mode or ""]
        contour = conform.contour_for(
            travel(primitive.distance_m),
            centres - np.array([0.0, 0.0, WHEEL_RADIUS]),
            yaw,
            self._ground,
        )
        q_now = w.joint_state()[0]
        return gait(q_stance, primitive.distance_m, primitive.duration_s, contour, q_now)

    def _pull(self, x: float) -> list[tuple[float, float, float]]:
        pulls: list[tuple[float, float, float]] = []
        for i, slip in enumerate(self.scenario.slips):
            if isinstance(slip, PullSlip):
                if math.isnan(self._armed[i]) and x >= slip.at_m:
                    # One rope: a pull that comes due while another still acts starts when
                    # that one ends. Summed, two pulls armed in one long step (a 0.2 m scull
                    # step crossing 1.1 and 1.3 m) doubled the force to 700 N and threw the
                    # body 6 m back (issue 12).
                    busy = max((b for _, b, _ in pulls), default=self.time_s)
                    self._armed[i] = max(self.time_s, busy)
                if not math.isnan(self._armed[i]):
                    pulls.append((self._armed[i], self._armed[i] + slip.duration_s, slip.force_n))
        return pulls

    def _fault(self, x: float, mode: str) -> str | None:
        for i, f in enumerate(self.scenario.faults):
            if x >= f.at_m and mode in f.modes and self._fault_left[i] != 0:
                if self._fault_left[i] > 0:
                    self._fault_left[i] -= 1
                return f.kind
        return None

    def execute(self, primitive: Primitive) -> Outcome:
        """Run one primitive from the current posture as a real motion and measure it."""
        if primitive.from_posture != self.posture:
            return Outcome(0.0, 0.0, 0.0, {"position_m": self.position_m}, fault="posture-mismatch")
        x0 = self.position_m
        start = self.world.base_pose()[0]
        seg = self.scenario.segment_at(x0)
        self.world.set_friction(self._friction_here(seg.surface))
        self.world.set_slope(seg.slope_deg)
        try:
            motion, prober = self._motion(primitive)
        except ValueError:  # a foothold out of the limbs' reach: the stride is not started
            return Outcome(
                0.0,
                0.0,
                0.0,
                {"position_m": self.position_m, "foothold_unreachable": 1.0},
                fault="joint-tracking",
            )
        mobility = primitive.kind == "mobility"
        injected = self._fault(x0, primitive.mode or "") if mobility else None
        reference: Any = prober
        if prober is None:  # a table of the whole primitive (the vectorised loop)
            reference = motion.reference_table(self.config.dt, self.world.ticks(motion.duration_s))
            if injected == "locked-wheel":
                # the FR wheel's brake seizes: the wheel is held whatever the gait asks
                reference = reference.with_wheel_held(0, WHEEL_HOLD)
        elif injected == "locked-wheel":
            # the probing crawl runs tick by tick: the seized brake overrides its wheel modes
            def reference(t: float, _ref: Any = prober) -> Any:
                q, qd, modes, charged = _ref(t)
                modes = modes.copy()
                modes[0] = WHEEL_HOLD
                return q, qd, modes, charged

            reference.live = True

        guard = None
        if self.scenario.terrain is not None:
            # on shaped ground every primitive is guarded as it runs: off the map, and a
            # transition's sideways drift off its anchor, stop it safe (transition_guard.py;
            # a table stays a table, the loop samples its guard)
            guard = GuardedReference(
                reference,
                self.world,
                self.config.dt,
                transition=primitive.kind == "transition",
                check=self.guard_check,
            )
            self.last_guard = guard
            if prober is not None:
                reference = guard  # the live reference samples its own guard
        pulls = self._pull(x0)

        def force(t: float) -> float:
            return sum(f for a, b, f in pulls if a <= t < b)

        meter = EnergyMeter()
        self.world.t = self.time_s  # pulls are timed on the plant's clock
        self._senses.begin(primitive.distance_m / primitive.duration_s if mobility else 0.0)
        q, _ = self.world.run(
            reference,
            motion.duration_s,
            meter,
            self._wheel_hold,
            force if pulls else None,
            motion.ki,
            monitor=self._senses.monitor,
            guard=guard if prober is None else None,
        )
        n = self.world.ticks(motion.duration_s)
        self.steps += n
        duration = n * self.config.dt
        self.time_s += duration
        true = self.position_m - x0
        shift = float(np.linalg.norm(self.world.base_pose()[0] - start))
        if prober is not None:
            motion = prober.motion  # re-planned on the footholds it felt
        err = float(np.max(np.abs(q[LIMB_SLOTS] - motion.target[LIMB_SLOTS])))
        tilt = self.world.tilt_rad()
        fault = injected if injected in ("locked-wheel", "joint-tracking") else None
        missing = prober is not None and (prober.missing or prober.unreachable)
        loads = None  # a transition on shaped ground must end standing on its wheels
        if primitive.kind == "transition" and self.scenario.terrain is not None:
            loads = np.array([self.world.wheel_ground_contact(i)[0] for i in range(4)])
        if guard is not None and guard.fault is not None:
            # stopped where the guard tripped (limbs held, brakes on): that is the fault
            fault = guard.fault
        elif posture_check.missed(err, tilt, loads, motion.target) is not None or missing:
            # never accepted short of its posture: a transition or stride that does not
            # reach it (or a probe that found no ground) is a fault
            fault = "joint-tracking"
        else:
            self.posture = primitive.to_posture
        energy = meter.energy_j
        measured = true
        if mobility:
            z0, z1 = self._rng.standard_normal(2)
            nz = self.scenario.noise
            sigma = math.hypot(nz.odometry_rel * primitive.distance_m, nz.odometry_abs_m)
            measured = true + sigma * float(z1)
            energy = energy * max(1.0 + nz.energy_rel * float(z0), 0.0)
            if injected == "nan-odometry":
                measured = math.nan
            if injected == "nan-power":
                energy = math.nan
        telemetry = {
            "position_m": self.position_m,
            "true_distance_m": true,
            "time_s": self.time_s,
            "positive_work_j": meter.positive_work_j,
            "net_work_j": meter.net_work_j,
            "copper_loss_j": meter.copper_loss_j,
            "braked_work_j": meter.braked_work_j,
            "pull_n": max(
                (f for a, b, f in pulls if a < self.time_s and b > self.time_s - duration),
                default=0.0,
            ),
            "tilt_rad": tilt,
            "joint_error_rad": err,
            "sim_steps": float(n),
            "body_shift_m": shift,
            "max_tick_jump_m": self.world.max_tick_jump_m,
            "tick_s": self.config.dt,
        }
        if loads is not None:
            telemetry["wheel_load_min_n"] = float(loads.min())
        if guard is not None and guard.fault is not None:
            telemetry["guard_trip_s"] = guard.fault_t_s
        if prober is not None:
            telemetry["footholds_probed"] = float(len(prober.felt_m))
            telemetry["foothold_unreachable"] = float(prober.unreachable)
            telemetry["foothold_missing"] = float(missing)
        # a crawl on shaped ground walks ``crouch_m`` below its posture's stance: the fall
        # rule must measure the body against the height it was commanded to hold
        crouch = prober.footing.crouch_m if prober is not None else 0.0
        observation = self._observe(primitive, duration, crouch)
        telemetry.update(observation.summary())
        if observation.dem is not None:
            pose, plane = self._senses.heading()
            self._ground.add(observation.dem, pose, plane)
        return Outcome(measured, energy, duration, telemetry, fault=fault, observation=observation)

    def _observe(self, primitive: Primitive, duration: float, crouch_m: float = 0.0) -> Observation:
        mode = self.graph.posture(self.posture).mode
        if mode != self._mode:
            self._mode, self._mode_time_s = mode, 0.0
        self._mode_time_s += duration
        stance = (
            min(
                stance_height(np.array(self.graph.postures[p].joints))
                for p in (primitive.from_posture, primitive.to_posture)
            )
            - crouch_m
        )
        return self._senses.finish(
            mode=primitive.mode,
            posture=self.posture,
            time_in_mode_s=self._mode_time_s,
            step=self.steps,
            stance_height_m=stance,
        )
