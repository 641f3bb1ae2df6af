"""PD torque control and the motor/energy model (pure numpy: no simulator in here).

Every joint runs in ``TORQUE_CONTROL`` with this PD, so the torque integrated for energy
is exactly the torque applied (docs/robot.md: the built-in motors' reported torques move
with the solver settings).

Motor model, per joint, a voltage-driven DC motor behind its gearbox: electrical power
is mechanical power plus copper loss, ``P = tau * omega + k_cu * tau**2``, where
``k_cu = R / (k_t G)^2``. Regeneration is not recovered: the energy charged is
``sum_j integral (max(tau_j omega_j, 0) + k_cu_j tau_j^2) dt`` (positive work + copper loss);
net work ``integral tau omega dt`` is reported beside it. A joint whose brake is engaged
(RoboSimian's limbs carry brakes; seed 002's operators switched "active articulation" on
and off) holds with the brake, which costs nothing: its torque is applied but not charged.

A driven wheel runs a PI speed loop on its motor's voltage. The motor's own response to a
voltage set for a speed omega* is ``k_b (omega* - omega)``, with its back-EMF damping
``k_b = (k_t G)^2 / R = 1 / k_cu``; on that the drive adds the rolling resistance's
feed-forward and an integral of the speed error, and its current limit caps the torque at
the stall torque ``wheel_tau_max``::

    tau = clip(k_b (omega* - omega) + tau_ff sign(omega*) + I, -tau_stall, tau_stall)
    I  <- clip(I + k_i dt (omega* - omega), -tau_stall, tau_stall)   (anti-windup)

The integral of the speed error is the wheel's angle lag behind its reference, so a
wheel stopped by a riser or a pull raises its torque at ``k_i omega*`` per second until
it turns or the drive saturates: it climbs what its torque and the contact's friction
allow and stalls or slips where they do not. The voltage drive alone pushes a stalled
wheel with ``k_b omega* + tau_ff`` = 7.1 N m at the drive's 0.4 rad/s, a quarter of what a
5 cm riser takes. ``k_i`` = 280 N m/rad puts the loop's poles at a damping ratio of ~0.7
for the inertia a wheel drives (a quarter of the robot's mass at the wheel radius, ~0.46
kg m^2): ``J s^2 + k_b s + k_i``. The integral lives in the driven wheels' slots of the
shared integral state, starts at 0 with each primitive and is reset when a wheel changes
law (a held wheel has the brake's law, a free one none). Its torque is applied and
charged like any other.

**The shipped model keeps** ``wheel_ki = 0`` (the voltage drive alone): with the loop on
(:data:`CLIMBING_MOTOR`) a rope pull of 350 N no longer drags the driving robot back
(its four wheels push up to 2,000 N, the ground holds 970 N), so seed 002's slip-rope
switch is gone, and DRIVE's firm-ground cost moves from 30.8 to 40.2 J/m
(docs/robot.md, Driven wheels: the measurements and what turning it on changes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rstar_exec.sim.pybullet.model import JOINTS_PER_LIMB, N_JOINTS

WHEEL_SLOTS = np.arange(JOINTS_PER_LIMB - 1, N_JOINTS, JOINTS_PER_LIMB)
LIMB_SLOTS = np.array([i for i in range(N_JOINTS) if i % JOINTS_PER_LIMB != 7])


@dataclass(frozen=True, slots=True)
class MotorModel:
    """Gains and motor constants (one frozen set for the whole robot).

    Attributes:
        kp: limb joint stiffness, N m/rad.
        kd: limb joint damping by joint j1..j7, N m s/rad. Explicit damping wants
            dt < 2 I / kd with I the inertia the joint moves: the hip joints move the whole
            limb and take high damping (the body's weight swings on them), the wrist roll
            j7 only the wheel and its mount.
        ki: integral gain by joint j1..j7, N m/(rad s): removes the sag of the pitch joints
            under the body's weight. The roll joints get little or none: with wheels on the
            ground the stance is a closed loop, and integrators on the twist axes wind up
            against each other through the ground (measured with 300 on every joint: an
            inch-worm step cost 1.6x the copper of this setting).
        i_limit: cap of the integral term, N m.
        tau_max: limb joint torque limit, N m (the URDF effort).
        wheel_kb: wheel motor damping k_b = (k_t G)^2 / R, N m s/rad (the proportional
            part of its speed loop: the motor's own response to a voltage).
        wheel_ki: integral gain of the driven wheel's speed loop, N m/rad (per radian of
            angle lag: the integral of the speed error). 0 ships: the voltage drive
            alone, on which the graph's C-bar and the slip-rope pulls are calibrated;
            :data:`CLIMBING_MOTOR` has the loop on (docs/robot.md, Driven wheels).
        wheel_tau_ff: feed-forward torque of a driven wheel, N m: the expected rolling
            resistance (0.02 x 1215 N x 0.12 m / 4 wheels), so the unit step rolls its
            distance instead of drooping 10 % below the commanded speed.
        wheel_kp_hold: stiffness of a braked wheel about its held angle, N m/rad.
        wheel_tau_max: the wheel drive's current limit as a torque, N m: its stall
            torque, and the integral's anti-windup clamp.
        brake_tau_max: holding limit of a brake, N m.
        k_cu_limb: limb copper-loss coefficient R / (k_t G)^2, W/(N m)^2.
    """

    kp: float = 3000.0
    kd: tuple[float, ...] = (60.0, 60.0, 45.0, 45.0, 30.0, 30.0, 25.0)
    ki: tuple[float, ...] = (0.0, 1000.0, 100.0, 1000.0, 100.0, 1000.0, 0.0)
    i_limit: float = 100.0
    tau_max: float = 1000.0
    wheel_kb: float = 16.0
    wheel_ki: float = 0.0
    wheel_tau_ff: float = 0.73
    wheel_kp_hold: float = 400.0
    wheel_tau_max: float = 60.0
    brake_tau_max: float = 1000.0
    k_cu_limb: float = 0.001

    @property
    def k_cu_wheel(self) -> float:
        """Return the wheel copper-loss coefficient, 1 / k_b (same motor constants)."""
        return 1.0 / self.wheel_kb


# the driven wheels' PI speed loop on: k_i by the loop's poles (module docstring)
CLIMBING_MOTOR = MotorModel(wheel_ki=280.0)

# wheel control modes (per wheel, per phase of a gait)
WHEEL_DRIVE, WHEEL_HOLD, WHEEL_FREE = 0, 1, 2


def pd_torques(
    motor: MotorModel,
    q: np.ndarray,
    qd: np.ndarray,
    q_ref: np.ndarray,
    qd_ref: np.ndarray,
    integral: np.ndarray,
    wheel_mode: np.ndarray,
    wheel_hold: np.ndarray,
    kd: np.ndarray | None = None,
) -> np.ndarray:
    """Return the 32 commanded torques.

    Args:
        motor: gains and limits.
        q: measured joint angles (32).
        qd: measured joint speeds (32).
        q_ref: reference angles (32; wheel slots unused).
        qd_ref: reference speeds (32).
        integral: the integral-term state (32), already updated (:func:`integrate`):
            the limb joints' and the driven wheels' (a held or free wheel's slot is 0).
        wheel_mode: per wheel (4) one of WHEEL_DRIVE, WHEEL_HOLD, WHEEL_FREE.
        wheel_hold: per wheel (4) the anchor angle of a held wheel.
        kd: the 32 damping gains (None: from ``motor``; the stepping loop passes them
            precomputed).
    """
    kd = kd_vector(motor) if kd is None else kd
    tau = motor.kp * (q_ref - q) + kd * (qd_ref - qd) + integral
    np.clip(tau, -motor.tau_max, motor.tau_max, out=tau)
    wq, wqd = q[WHEEL_SLOTS], qd[WHEEL_SLOTS]
    w_ref = qd_ref[WHEEL_SLOTS]
    drive = np.clip(
        motor.wheel_kb * (w_ref - wqd)
        + integral[WHEEL_SLOTS]
        + motor.wheel_tau_ff * np.sign(w_ref),
        -motor.wheel_tau_max,
        motor.wheel_tau_max,
    )
    # a held wheel keeps its anchor plus the gait's counter-rotation of the wheel link's
    # pitch (q_ref's wheel slots), so it stays put on the ground while its limb moves
    hold = np.clip(
        motor.wheel_kp_hold * (wheel_hold + q_ref[WHEEL_SLOTS] - wq)
        + motor.wheel_kb * (qd_ref[WHEEL_SLOTS] - wqd),
        -motor.brake_tau_max,
        motor.brake_tau_max,
    )
    tau[WHEEL_SLOTS] = np.where(
        wheel_mode == WHEEL_DRIVE, drive, np.where(wheel_mode == WHEEL_HOLD, hold, 0.0)
    )
    return tau


def law_gains(
    motor: MotorModel, wheel_mode: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return :func:`pd_torques` as one 32-wide law for fixed wheel modes: kp, kd, lo, hi.

    With these, ``clip(kp * (q_ref' - q) + kd * (qd_ref - qd) + integral + bias, lo, hi)``
    is :func:`pd_torques`, operation for operation, when ``q_ref'`` carries the held
    wheels' anchors in their slots (``wheel_hold + q_ref``), ``bias`` is
    ``wheel_tau_ff * sign(qd_ref)`` in the driven wheels' slots and zero elsewhere, and
    the integral's held and free wheels' slots are zero: a driven wheel has no stiffness,
    the motor's damping and its speed loop's integral, a held one the brake's stiffness
    and the motor's damping, a free one nothing. (The zero terms add exact zeros; only
    the sign of a zero torque can differ.)
    """
    kp = np.full(N_JOINTS, motor.kp)
    kd = kd_vector(motor)
    hi = np.full(N_JOINTS, motor.tau_max)
    for w, mode in zip(WHEEL_SLOTS, wheel_mode, strict=True):
        if mode == WHEEL_DRIVE:
            kp[w], kd[w], hi[w] = 0.0, motor.wheel_kb, motor.wheel_tau_max
        elif mode == WHEEL_HOLD:
            kp[w], kd[w], hi[w] = motor.wheel_kp_hold, motor.wheel_kb, motor.brake_tau_max
        else:
            kp[w], kd[w], hi[w] = 0.0, 0.0, 0.0
    return kp, kd, -hi, hi


@dataclass(slots=True)
class EnergyMeter:
    """Integrates power of the torques commanded over one primitive (the mutable shell)."""

    positive_work_j: float = 0.0
    net_work_j: float = 0.0
    copper_loss_j: float = 0.0
    braked_work_j: float = 0.0  # net work done by brakes (not charged; for the record)

    @property
    def energy_j(self) -> float:
        """Return the charged electrical energy: positive work + copper loss."""
        return self.positive_work_j + self.copper_loss_j

    def add(
        self, tau: np.ndarray, omega: np.ndarray, charged: np.ndarray, k_cu: np.ndarray, dt: float
    ) -> None:
        """Add one step: torque ``tau`` held for ``dt`` while the joints turned at ``omega``.

        ``omega`` is the speed after the step: with the semi-implicit integrator the angle
        advanced by ``omega * dt``, so ``tau * omega * dt`` is the work the torque did.
        """
        p = tau * omega
        on = charged.astype(float)  # dot products: the stepping loop's hot path
        net = float(p @ on)
        self.positive_work_j += float(np.maximum(p, 0.0) @ on) * dt
        self.net_work_j += net * dt
        self.copper_loss_j += float((k_cu * tau * tau) @ on) * dt
        self.braked_work_j += (float(p.sum()) - net) * dt

    def add_run(
        self, tau: np.ndarray, omega: np.ndarray, charged: np.ndarray, k_cu: np.ndarray, dt: float
    ) -> None:
        """Add a run of steps at once: row ``i`` of each (n, 32) array is step ``i``.

        The same sums as ``n`` calls of :meth:`add`, the steps added in order (a row's
        32 terms may be summed in another order: equal to ~1e-15 relative).
        """
        p = tau * omega
        on = charged.astype(float)
        net = (p * on).sum(axis=1)
        self.positive_work_j = _accumulate(
            self.positive_work_j, (np.maximum(p, 0.0) * on).sum(axis=1) * dt
        )
        self.net_work_j = _accumulate(self.net_work_j, net * dt)
        self.copper_loss_j = _accumulate(
            self.copper_loss_j, (k_cu * tau * tau * on).sum(axis=1) * dt
        )
        self.braked_work_j = _accumulate(self.braked_work_j, (p.sum(axis=1) - net) * dt)


def _accumulate(total: float, terms: np.ndarray) -> float:
    """Return ``total`` plus ``terms`` added one after the other (as a running sum does)."""
    return float(np.add.accumulate(np.concatenate(([total], terms)))[-1])


def kd_vector(motor: MotorModel) -> np.ndarray:
    """Return the 32 damping gains (wheel slots 0: the wheels have their own law)."""
    return np.array([*motor.kd, 0.0] * 4)


def ki_vector(motor: MotorModel) -> np.ndarray:
    """Return the 32 integral gains (wheel slots 0)."""
    return np.array([*motor.ki, 0.0] * 4)


def integral_gains(motor: MotorModel, wheel_mode: np.ndarray, ki: np.ndarray) -> np.ndarray:
    """Return the (2, 32) integral gains for fixed wheel modes, on the stacked errors.

    Row 0 multiplies the angle errors (the limb joints' ``ki``, wheel slots 0), row 1 the
    rate errors (the driven wheels' speed loop ``wheel_ki``, every other slot 0):
    :func:`integrate` adds both rows to the integral state.

    Args:
        motor: gains and limits.
        wheel_mode: per wheel (4) its law.
        ki: the 32 angle-error gains of this run (:func:`ki_vector` or a motion's own).
    """
    gains = np.zeros((2, N_JOINTS))
    gains[0] = ki
    gains[0, WHEEL_SLOTS] = 0.0
    gains[1, WHEEL_SLOTS] = np.where(wheel_mode == WHEEL_DRIVE, motor.wheel_ki, 0.0)
    return gains


def integral_limits(motor: MotorModel) -> np.ndarray:
    """Return the 32 caps of the integral state (limbs ``i_limit``, wheels the stall torque)."""
    hi = np.full(N_JOINTS, motor.i_limit)
    hi[WHEEL_SLOTS] = motor.wheel_tau_max
    return hi


def integrate(
    integral: np.ndarray, gains_dt: np.ndarray, err: np.ndarray, limit: np.ndarray
) -> None:
    """Advance the integral state in place by one step, then clamp it (anti-windup).

    ``integral + gains_dt[0] err[0] + gains_dt[1] err[1]``, clipped to ``+-limit``: the
    stepping loop does the same operations in the same order.

    Args:
        integral: the 32 integral terms, N m (updated).
        gains_dt: :func:`integral_gains` times the time step.
        err: (2, 32) the angle errors and the rate errors, reference minus measured.
        limit: :func:`integral_limits`.
    """
    integral += gains_dt[0] * err[0]
    integral += gains_dt[1] * err[1]
    np.minimum(integral, limit, out=integral)
    np.maximum(integral, -limit, out=integral)


def copper_coefficients(motor: MotorModel) -> np.ndarray:
    """Return the 32 copper-loss coefficients (limb joints, then wheels by slot)."""
    k = np.full(N_JOINTS, motor.k_cu_limb)
    k[WHEEL_SLOTS] = motor.k_cu_wheel
    return k
