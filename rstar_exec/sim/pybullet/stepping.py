"""The stepping loop: PD torque control of the 32 joints at every physics step, metered.

This is the plant's hot path: a run of thousands of steps, each one command, one
``stepSimulation`` and one joint-state query. Everything that does not need the physics
in between is taken out of the loop (docs/robot.md, Speed):

- the reference comes as a :class:`ReferenceTable` (one vectorised pass per primitive),
  or, for a *live* reference (one that reads the world as it runs: the walk's guarded
  set-down, ``footing.ProbingReference``), is asked tick by tick between the steps;
- the run is cut into segments of constant wheel laws, inside which ``pd_torques`` is
  one 32-wide law (``motor.law_gains``) evaluated in preallocated arrays with the
  angle and rate errors stacked, so each operation covers both: the same operations
  in the same order as ``pd_torques`` (the same torques, bit for bit; tests). A table
  is cut before the run (``reference.segments``); a live reference's segment ends at
  the tick its wheel modes change;
- the torques and joint speeds of each step are written into the run's arrays and
  metered once at the end (``EnergyMeter.add_run``); the body positions are kept and
  the largest tick-to-tick move taken at the end;
- the senses' monitor is called only at the steps it asked for (its 10 Hz samples);
- a tabled primitive's in-primitive guard (``transition_guard``) is sampled by the loop
  every ``every_ticks`` ticks, before that tick's step (as a live reference would be
  asked there); the table stays a table, and only when the guard trips does the rest of
  the run become its frozen row (a new segment from that tick on).

The joint-state query (~9 us for 32 joints), the torque command (~3 us) and the body
position (~2 us) are what remains of PyBullet's API around each step.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from time import perf_counter
from typing import TYPE_CHECKING, Protocol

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


class TableGuard(Protocol):
    """A guard of a tabled run, sampled by the loop (``transition_guard.GuardedReference``)."""

    every_ticks: int  # sampled at ticks 0, every_ticks, 2 every_ticks, ...

    def tick(self, i: int) -> bool:
        """Sample the world at tick ``i`` (before its step); True: it tripped now."""
        ...

    def frozen(self, table: ReferenceTable, i: int) -> ReferenceTable:
        """Return ``table`` with its rows from tick ``i`` on the guard's stop."""
        ...


def is_live(reference: object) -> bool:
    """Return whether ``reference`` must be asked tick by tick (its ``live`` flag)."""
    return not isinstance(reference, ReferenceTable) and bool(getattr(reference, "live", False))


def run(
    world: PhysicsWorld,
    reference: Reference | ReferenceTable,
    duration_s: float,
    meter: EnergyMeter,
    wheel_hold: np.ndarray,
    force_n: Callable[[float], float] | None = None,
    ki: np.ndarray | None = None,
    monitor: Monitor | None = None,
    guard: TableGuard | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Step ``world`` for ``duration_s`` tracking ``reference``; meter; return the end (q, qd).

    Args:
        world: the world to step (its clock ``t``, integral state, ``physics_wall_s``
            and ``max_tick_jump_m`` are updated).
        reference: the reference at each tick: a table of ``world.ticks(duration_s)``
            rows, or a function t (since the start of this run) -> q_ref, qd_ref, wheel
            modes, charged: sampled at every tick before the first step, or, when it
            is ``live`` (:func:`is_live`), called at each tick just before its step
            (after the step before it and its monitor call), so it may read the world.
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
        guard: for a tabled ``reference`` only: sampled at every ``guard.every_ticks``-th
            tick before its step (after the step before it and its monitor call, where
            a live reference would be asked); once it trips, the rest of the run tracks
            ``guard.frozen`` of the table.

    Raises:
        ValueError: a reference table whose length is not the run's ticks, or a guard
            given with a live reference (a live reference samples its own guard).
    """
    dt = world.config.dt
    n = world.ticks(duration_s)
    ki = ki_vector(world.config.motor) if ki is None else ki
    if callable(reference) and is_live(reference):
        if guard is not None:
            raise ValueError("a live reference samples its own guard")
        loop = _Loop(world, n, ki, monitor, force_n)
        charged = _Live(loop, reference, wheel_hold).run()
    else:
        table = sample(reference, dt, n) if callable(reference) else reference
        if len(table) != n:
            raise ValueError(f"reference table of {len(table)} ticks for a run of {n}")
        loop = _Loop(world, n, ki, monitor, force_n, guard)
        charged = _run_table(loop, table, wheel_hold)
    world.integral[WHEEL_SLOTS] = 0.0
    state = loop.state
    meter.add_run(loop.tau, state[1:, 1], charged, world.k_cu, dt)
    world.max_tick_jump_m = loop.max_tick_jump()
    return state[n, 0].copy(), state[n, 1].copy()


def _run_table(loop: _Loop, table: ReferenceTable, wheel_hold: np.ndarray) -> np.ndarray:
    """Step a tabled run: its segments' laws and reference rows set up before each.

    A segment that a guard's trip ends early (``_Loop.steps``) is followed by one
    segment of the guard's stop to the end of the run. Returns the run's (n, 32) charged
    joints (the stop's from the trip on).
    """
    prev_mode = np.full(4, WHEEL_FREE)
    cuts = segments(table)
    k = 0
    while k < len(cuts):
        first, end = cuts[k]
        if loop.guard_at(first):  # tripped at a segment's first tick: the stop begins there
            table = loop.guard.frozen(table, first)  # type: ignore[union-attr]
            cuts, k = [(first, loop.n)], 0
            continue
        modes = table.wheel_mode[first]
        loop.begin_segment(first, modes, prev_mode, table.q[first], wheel_hold)
        loop.write_rows(first, end, table.q[first:end], table.qd[first:end])
        reached = loop.steps(first, end)
        prev_mode = modes
        if reached < end and loop.guard is not None:  # tripped before tick ``reached``
            table = loop.guard.frozen(table, reached)
            cuts, k = [(reached, loop.n)], 0
        else:
            k += 1
    return table.charged


class _Live:
    """A live reference stepped tick by tick: a segment ends where its wheel modes change."""

    def __init__(self, loop: _Loop, reference: Reference, wheel_hold: np.ndarray) -> None:
        self.loop = loop
        self.reference = reference
        self.wheel_hold = wheel_hold
        self.dt = loop.world.config.dt
        self.charged = np.empty((loop.n, N_JOINTS), bool)
        self.modes: list[int] = []  # the wheel modes of the segment being stepped
        self.pending: tuple = ()  # the reference at the tick that ends a segment

    def run(self) -> np.ndarray:
        """Step the whole run; return the (n, 32) charged joints, tick by tick."""
        loop, i, prev_mode = self.loop, 0, np.full(4, WHEEL_FREE)
        q, qd, modes, charged = self.reference(0.0)
        while i < loop.n:
            modes = np.asarray(modes)
            loop.begin_segment(i, modes, prev_mode, q, self.wheel_hold)
            self.modes, prev_mode = modes.tolist(), modes
            loop.write_rows(i, i + 1, q, qd)
            self.charged[i] = charged
            i = loop.steps(i, loop.n, self.tick)
            if i < loop.n:
                q, qd, modes, charged = self.pending
        return self.charged

    def tick(self, i: int) -> bool:
        """Ask the reference at tick ``i`` (> a segment's first); True: a new law begins."""
        q, qd, modes, charged = self.reference(i * self.dt)
        if np.asarray(modes).tolist() != self.modes:
            self.pending = (q, qd, modes, charged)
            return True
        self.loop.write_rows(i, i + 1, q, qd)
        self.charged[i] = charged
        return False


class _Loop:
    """One run's per-step loop: its arrays, the world's handles, the law of the segment."""

    def __init__(
        self,
        world: PhysicsWorld,
        n: int,
        ki: np.ndarray,
        monitor: Monitor | None,
        force_n: Callable[[float], float] | None,
        guard: TableGuard | None = None,
    ) -> None:
        self.world = world
        self.n = n
        self.guard = guard
        self.guard_due = 0 if guard is not None else n  # the next tick the guard samples
        self.motor = world.config.motor
        self.ki = ki  # the limbs' angle-error gains of this run (32)
        self.ki_dt = np.zeros((2, N_JOINTS))  # the segment's integral gains x dt (begin_segment)
        self.monitor = monitor
        self.force_n = force_n
        self.due = 0.0 if monitor is not None else math.inf
        self.i_hi = integral_limits(self.motor)  # arrays: scalars are slower
        self.i_lo = -self.i_hi
        self.err = np.empty((2, N_JOINTS))  # the angle and rate errors, then the PD terms
        self.tmp = np.empty((2, N_JOINTS))
        # row i: the joint angles and speeds before step i (row n: at the end)
        self.state = np.empty((n + 1, 2, N_JOINTS))
        self.state[0] = world.joint_state()
        self.tau = np.empty((n, N_JOINTS))  # row i: the torques of step i
        self.ref = np.empty((n, 2, N_JOINTS))  # row i: (q_ref', qd_ref) of step i: law_gains
        self.bias = np.zeros((n, N_JOINTS))  # row i: the driven wheels' feed-forward
        self.bases = [world.base_pose()[0].tolist()]  # the body's position before each step
        self.anchor = np.zeros(N_JOINTS)  # the held wheels' anchors in their slots
        self.drive = np.zeros(N_JOINTS)  # 1.0 in the driven wheels' slots
        self.gains = law_gains(self.motor, np.full(4, WHEEL_FREE))
        world.integral[WHEEL_SLOTS] = 0.0  # each run's driven wheels start their speed loops

    def begin_segment(
        self,
        first: int,
        modes: np.ndarray,
        prev_mode: np.ndarray,
        q_ref: np.ndarray,
        wheel_hold: np.ndarray,
    ) -> None:
        """Set the law of the wheel ``modes`` from tick ``first`` on (``q_ref``: its row)."""
        switched = (modes != prev_mode) & (modes != WHEEL_FREE)
        if switched.any():
            # a held wheel's target is its anchor plus the gait's counter-rotation
            # (q_ref's wheel slots): anchor it so the target is where it is now; a wheel
            # held from the first step holds where it is now, not where an earlier
            # primitive last held it (it may have rolled since)
            here = self.state[first, 0, WHEEL_SLOTS] - q_ref[WHEEL_SLOTS]
            wheel_hold[switched] = here[switched]
        self.anchor[:] = 0.0
        held = modes == WHEEL_HOLD
        self.anchor[WHEEL_SLOTS[held]] = wheel_hold[held]
        self.drive[:] = 0.0
        self.drive[WHEEL_SLOTS[modes == WHEEL_DRIVE]] = 1.0
        self.gains = law_gains(self.motor, modes)
        # the limbs' angle-error integrals and the driven wheels' speed loops
        # (motor.integral_gains); a wheel not driven has no integral (and keeps 0)
        self.ki_dt = integral_gains(self.motor, modes, self.ki) * self.world.config.dt
        self.world.integral[WHEEL_SLOTS[modes != WHEEL_DRIVE]] = 0.0

    def write_rows(self, first: int, end: int, q_ref: np.ndarray, qd_ref: np.ndarray) -> None:
        """Write the law's reference rows of ticks ``first .. end-1`` (``law_gains``).

        ``q_ref'`` carries the held wheels' anchors (``q_ref + anchor``: adding 0 keeps
        the other slots), and the bias is ``wheel_tau_ff * sign(qd_ref)`` in the driven
        wheels' slots (times 0 elsewhere).
        """
        np.add(q_ref, self.anchor, out=self.ref[first:end, 0])
        self.ref[first:end, 1] = qd_ref
        np.multiply(self.motor.wheel_tau_ff * np.sign(qd_ref), self.drive, out=self.bias[first:end])

    def guard_at(self, i: int) -> bool:
        """Sample the guard at tick ``i`` if it is due there; return whether it tripped."""
        if self.guard is None or i < self.guard_due:
            return False
        self.guard_due = i + self.guard.every_ticks
        return self.guard.tick(i)

    def max_tick_jump(self) -> float:
        """Return the largest distance the body moved between two ticks of the run."""
        pos = np.fromiter(itertools.chain.from_iterable(self.bases), float).reshape(-1, 3)
        return math.sqrt(float((np.diff(pos, axis=0) ** 2).sum(axis=1).max()))

    def steps(self, first: int, end: int, live: Callable[[int], bool] | None = None) -> int:
        """Step ticks ``first .. end-1`` under the segment's law; return the tick reached.

        ``live``: asked at every tick after the first (it writes the tick's reference
        rows); True ends the segment before that tick's step (it is returned). The
        table's guard, at its ticks: tripped, it ends the segment there too.

        ``pd_torques`` written out for the stacked errors: ``err = ref - (q, qd)``; the
        integral takes ``ki_dt[0] err_q + ki_dt[1] err_qd`` (``motor.integrate``: the
        limbs' angle errors, the driven wheels' speed errors; the second row is skipped
        when it is all zero, as it is with the speed loop's integral off) and its clip;
        then ``err *= (kp, kd)`` and ``tau = clip(err_q + err_qd + integral + bias, lo, hi)``.
        """
        w = self.world
        p, c, robot, joints, dt = w._p, w.cid, w.robot, w.joints, w.config.dt
        set_motors, step = p.setJointMotorControlArray, p.stepSimulation
        get_joints, get_base = p.getJointStates, p.getBasePositionAndOrientation
        torque_control = p.TORQUE_CONTROL
        sub, mul, add, cap_lo, cap_hi = np.subtract, np.multiply, np.add, np.maximum, np.minimum
        kp, kd, lo, hi = self.gains
        pd_gains = np.stack((kp, kd))
        ki_dt, i_lo, i_hi, integral = self.ki_dt, self.i_lo, self.i_hi, w.integral
        ki_q, ki_qd = ki_dt[0], (ki_dt[1] if ki_dt[1].any() else None)
        err, (tmp, tmp_qd), state, ref, tau_run, bases = (
            self.err,
            self.tmp,
            self.state,
            self.ref,
            self.tau,
            self.bases.append,
        )
        bias = self.bias if self.drive.any() else None
        err_q, err_qd = err[0], err[1]
        force_n, monitor = self.force_n, self.monitor
        due_tick = _due_tick(self.due, dt)
        guard, guard_due = self.guard, self.guard_due
        inside, t_world = w.physics_wall_s, w.t
        for i in range(first, end):
            if live is not None and i > first and live(i):
                end = i
                break
            if i >= guard_due:
                guard_due = i + guard.every_ticks  # type: ignore[union-attr]
                if guard.tick(i):  # type: ignore[union-attr]
                    end = i
                    break
            sub(ref[i], state[i], err)
            mul(ki_q, err_q, tmp)
            add(integral, tmp, integral)
            if ki_qd is not None:
                mul(ki_qd, err_qd, tmp_qd)
                add(integral, tmp_qd, integral)
            cap_hi(integral, i_hi, out=integral)
            cap_lo(integral, i_lo, out=integral)
            mul(pd_gains, err, err)
            tau = tau_run[i]
            add(err_q, err_qd, tau)
            add(tau, integral, tau)
            if bias is not None:
                add(tau, bias[i], tau)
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
            inside -= perf_counter()
            step(c)  # (positional client ids: keyword parsing costs more than the call)
            inside += perf_counter()
            t_world += dt
            # (position, speed, reaction, torque) per joint: zip is lazy, so only the
            # positions and speeds are gathered
            by_field = zip(*get_joints(robot, joints, c))  # noqa: B905 - 4 fields each
            state[i + 1] = (next(by_field), next(by_field))
            bases(get_base(robot, c)[0])
            if i >= due_tick:
                self.due = monitor((i + 1) * dt, tau)  # type: ignore[misc]
                due_tick = _due_tick(self.due, dt)
        w.physics_wall_s, w.t = inside, t_world
        self.guard_due = guard_due
        return end


def _due_tick(due: float, dt: float) -> float:
    """Return the step index after which a monitor due at ``due`` is called.

    The first ``i`` whose time after the step, ``(i + 1) * dt``, plus ``MONITOR_SLACK_S``
    reaches ``due`` (the same float comparison as asking at every step); inf: never.
    """
    if math.isinf(due):
        return math.inf
    i = max(math.ceil((due - MONITOR_SLACK_S) / dt) - 3, 0)  # (float noise: from below)
    while (i + 1) * dt + MONITOR_SLACK_S < due:
        i += 1
    return i
