"""The stepping loop: PD torque control of the 32 joints at every physics step, metered.

This is the plant's hot path: a run of thousands of steps, each one command, one
``stepSimulation`` and one joint-state query. Everything that does not need the physics
in between is taken out of the loop (docs/robot.md, Speed):

- the reference comes as a :class:`ReferenceTable` (one vectorised pass per primitive);
- the run is cut into segments of constant wheel laws, inside which ``pd_torques`` is
  one 32-wide law (``motor.law_gains``) evaluated in preallocated arrays with the
  angle and rate errors stacked, so each operation covers both: the same operations
  in the same order as ``pd_torques`` (the same torques, bit for bit; tests);
- the torques and joint speeds of each step are written into the run's arrays and
  metered once at the end (``EnergyMeter.add_run``); the body positions are kept and
  the largest tick-to-tick move taken at the end;
- the senses' monitor is called only at the steps it asked for (its 10 Hz samples).

The joint-state query (~8 us for 32 joints), the torque command (~3 us) and the body
position (~1.5 us) are what remains of PyBullet's API around each step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from time import perf_counter
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim.pybullet.model import N_JOINTS
from rstar_exec.sim.pybullet.motor import (
    WHEEL_DRIVE,
    WHEEL_FREE,
    WHEEL_HOLD,
    WHEEL_SLOTS,
    EnergyMeter,
    integral_gains,
    integral_limits,
    ki_vector,
    law_gains,
)
from rstar_exec.sim.pybullet.reference import Reference, ReferenceTable, sample, segments

if TYPE_CHECKING:
    from rstar_exec.sim.pybullet.world import PhysicsWorld

# A monitor: (t since the start of the run, torques applied) -> when it is next due
Monitor = Callable[[float, np.ndarray], float]
MONITOR_SLACK_S = 1e-9  # a monitor due at t is called at the first step with t_step + this >= t


def run(
    world: PhysicsWorld,
    reference: Reference | ReferenceTable,
    duration_s: float,
    meter: EnergyMeter,
    wheel_hold: np.ndarray,
    force_n: Callable[[float], float] | None = None,
    ki: np.ndarray | None = None,
    monitor: Monitor | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Step ``world`` for ``duration_s`` tracking ``reference``; meter; return the end (q, qd).

    Args:
        world: the world to step (its clock ``t``, integral state, ``physics_wall_s``
            and ``max_tick_jump_m`` are updated).
        reference: the reference at each tick: a table of ``world.ticks(duration_s)``
            rows, or a function t (since the start of this run) -> q_ref, qd_ref, wheel
            modes, charged (sampled at every tick before the first step).
        duration_s: how long to run.
        meter: accumulates positive work, net work and copper loss.
        wheel_hold: per wheel, the angle a held wheel keeps (updated in place when a
            wheel switches to held, so it holds where it stopped).
        force_n: t (the world's clock) -> backward pull on the torso in newtons
            (re-applied every step: PyBullet clears external forces after each step).
        ki: the 32 integral gains for this run (None: the motor model's).
        monitor: called after a step with (t since the start of this run, the torques
            applied); it only reads the world (the senses), and returns when it is next
            due: the first step whose t + ``MONITOR_SLACK_S`` reaches that time.

    Raises:
        ValueError: a reference table whose length is not the run's ticks.
    """
    dt = world.config.dt
    n = world.ticks(duration_s)
    table = sample(reference, dt, n) if callable(reference) else reference
    if len(table) != n:
        raise ValueError(f"reference table of {len(table)} ticks for a run of {n}")
    motor = world.config.motor
    # row i: the joint angles and speeds before step i (row n: at the end)
    state = np.empty((n + 1, 2, N_JOINTS))
    state[0] = world.joint_state()
    tau_run = np.empty((n, N_JOINTS))  # row i: the torques of step i
    bases = [world.base_pose()[0].tolist()]
    ki = ki_vector(motor) if ki is None else ki
    loop = _Loop(world, monitor, force_n)
    world.integral[WHEEL_SLOTS] = 0.0  # each run's driven wheels start their speed loops
    # a wheel held from the first step holds where it is now, not where an earlier
    # primitive last held it (it may have rolled since)
    prev_mode = np.full(4, WHEEL_FREE)
    for first, end in segments(table):
        modes = table.wheel_mode[first]
        switched = (modes != prev_mode) & (modes != WHEEL_FREE)
        if switched.any():
            # a held wheel's target is its anchor plus the gait's counter-rotation
            # (q_ref's wheel slots): anchor it so the target is where it is now
            here = state[first, 0, WHEEL_SLOTS] - table.q[first, WHEEL_SLOTS]
            wheel_hold[switched] = here[switched]
        prev_mode = modes
        world.integral[WHEEL_SLOTS[modes != WHEEL_DRIVE]] = 0.0  # (and stay 0: no gain)
        ref = np.empty((end - first, 2, N_JOINTS))  # (q_ref', qd_ref): see law_gains
        ref[:, 0] = table.q[first:end]
        held = modes == WHEEL_HOLD
        ref[:, 0, WHEEL_SLOTS[held]] += wheel_hold[held]
        ref[:, 1] = table.qd[first:end]
        drive = modes == WHEEL_DRIVE
        bias = None
        if drive.any():
            bias = motor.wheel_tau_ff * np.sign(table.qd[first:end, WHEEL_SLOTS]) * drive
        ki_dt = integral_gains(motor, modes, ki) * dt
        loop.steps(first, ref, bias, law_gains(motor, modes), ki_dt, state, tau_run, bases)
    world.integral[WHEEL_SLOTS] = 0.0
    meter.add_run(tau_run, state[1:, 1], table.charged, world.k_cu, dt)
    jumps = (np.diff(np.array(bases), axis=0) ** 2).sum(axis=1)
    world.max_tick_jump_m = math.sqrt(float(jumps.max()))
    return state[n, 0].copy(), state[n, 1].copy()


class _Loop:
    """The per-step loop of one run, its buffers and the world's handles bound once."""

    def __init__(
        self,
        world: PhysicsWorld,
        monitor: Monitor | None,
        force_n: Callable[[float], float] | None,
    ) -> None:
        self.world = world
        self.monitor = monitor
        self.force_n = force_n
        self.due = 0.0 if monitor is not None else math.inf
        self.i_hi = integral_limits(world.config.motor)  # arrays: scalars are slower
        self.i_lo = -self.i_hi
        self.err = np.empty((2, N_JOINTS))  # the angle and rate errors, then the PD terms
        self.tmp = np.empty((2, N_JOINTS))

    def steps(
        self,
        first: int,
        ref: np.ndarray,
        bias: np.ndarray | None,
        gains: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        ki_dt: np.ndarray,
        state: np.ndarray,
        tau_run: np.ndarray,
        bases: list,
    ) -> None:
        """Step one segment (constant wheel laws) from tick ``first`` (``len(ref)`` steps).

        ``pd_torques`` written out for the stacked errors: ``err = ref - (q, qd)``; the
        integral takes ``ki_dt[0] err_q + ki_dt[1] err_qd`` (``motor.integrate``: the
        limbs' angle errors, the driven wheels' speed errors) and its clip; then
        ``err *= (kp, kd)`` and
        ``tau = clip(err_q + err_qd + integral [+ bias], lo, hi)``.
        """
        w = self.world
        p, c, robot, joints, dt = w._p, w.cid, w.robot, w.joints, w.config.dt
        set_motors, step = p.setJointMotorControlArray, p.stepSimulation
        get_joints, get_base = p.getJointStates, p.getBasePositionAndOrientation
        torque_control = p.TORQUE_CONTROL
        sub, mul, add, cap_lo, cap_hi = np.subtract, np.multiply, np.add, np.maximum, np.minimum
        kp, kd, lo, hi = gains
        pd_gains = np.stack((kp, kd))
        i_lo, i_hi, integral = self.i_lo, self.i_hi, w.integral
        err, tmp = self.err, self.tmp
        tmp_q, tmp_qd = tmp[0], tmp[1]
        err_q, err_qd = err[0], err[1]
        force_n, monitor, due = self.force_n, self.monitor, self.due
        inside, t_world = w.physics_wall_s, w.t
        for j in range(len(ref)):
            i = first + j
            sub(ref[j], state[i], out=err)
            mul(ki_dt, err, out=tmp)
            add(integral, tmp_q, out=integral)
            add(integral, tmp_qd, out=integral)
            cap_hi(integral, i_hi, out=integral)
            cap_lo(integral, i_lo, out=integral)
            mul(pd_gains, err, out=err)
            tau = tau_run[i]
            add(err_q, err_qd, out=tau)
            add(tau, integral, out=tau)
            if bias is not None:
                wheels = tau[7::8]
                add(wheels, bias[j], out=wheels)
            cap_lo(tau, lo, out=tau)
            cap_hi(tau, hi, out=tau)
            set_motors(robot, joints, torque_control, forces=tau.tolist(), physicsClientId=c)
            if force_n is not None:
                f = force_n(t_world)
                if f:
                    p.applyExternalForce(
                        robot, -1, (-f, 0.0, 0.0), (0.0, 0.0, 0.0), p.LINK_FRAME, physicsClientId=c
                    )
                w.external_force_n = f
            s0 = perf_counter()
            step(c)  # (positional client ids: keyword parsing costs more than the call)
            inside += perf_counter() - s0
            t_world += dt
            # (position, speed, reaction, torque) per joint: zip is lazy, so only the
            # positions and speeds are gathered
            by_field = zip(*get_joints(robot, joints, c))  # noqa: B905 - 4 fields each
            after = state[i + 1]
            after[0] = next(by_field)
            after[1] = next(by_field)
            bases.append(get_base(robot, c)[0])
            if monitor is not None:
                t = (i + 1) * dt
                if t + MONITOR_SLACK_S >= due:
                    due = monitor(t, tau)
        w.physics_wall_s, w.t, self.due = inside, t_world, due
