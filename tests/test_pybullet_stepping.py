"""The vectorised stepping loop's pure parts: reference tables, the 32-wide law, the meter.

Each is held to the per-tick code it replaces (``Motion.reference``, ``pd_torques``,
``EnergyMeter.add``), which stays as the readable statement of the law.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet import gaits
from rstar_exec.sim.pybullet.motor import (
    CLIMBING_MOTOR,
    WHEEL_DRIVE,
    WHEEL_FREE,
    WHEEL_HOLD,
    WHEEL_SLOTS,
    EnergyMeter,
    MotorModel,
    copper_coefficients,
    integral_gains,
    integral_limits,
    integrate,
    law_gains,
    pd_torques,
)
from rstar_exec.sim.pybullet.reference import ReferenceTable, sample, segments

GRAPH = load_graph()
DT = 0.002
MOTOR = MotorModel()


def _motions() -> dict[str, gaits.Motion]:
    out = {}
    for name, prim in sorted(GRAPH.primitives.items()):
        q0 = np.array(GRAPH.postures[prim.from_posture].joints)
        q1 = np.array(GRAPH.postures[prim.to_posture].joints)
        if prim.kind == "transition":
            out[name] = gaits.transition(q0, q1, prim.duration_s)
        else:
            make = {"DRIVE": gaits.drive, "INCHWORM": gaits.inchworm, "SCULL": gaits.scull}
            if prim.mode in make:  # (the crawl's footholds take seconds of IK: below)
                out[name] = make[prim.mode](q0, prim.distance_m, prim.duration_s)
    return out


MOTIONS = _motions()


def _same_as_reference(motion: gaits.Motion, dt: float, n: int) -> None:
    table = motion.reference_table(dt, n)
    assert len(table) == n
    for i in range(n):
        q, qd, modes, charged = motion.reference(i * dt)
        assert np.array_equal(table.q[i], q), i
        assert np.array_equal(table.qd[i], qd), i
        assert np.array_equal(table.wheel_mode[i], modes), i
        assert np.array_equal(table.charged[i], charged), i


@pytest.mark.parametrize("name", sorted(MOTIONS))
def test_reference_table_is_the_reference_tick_by_tick(name: str) -> None:
    # bit for bit (a stronger claim than 1e-12), and past the end (the last phase holds)
    motion = MOTIONS[name]
    _same_as_reference(motion, DT, int(round(motion.duration_s / DT)) + 25)


def test_reference_table_of_a_crawl_stride_and_at_other_time_steps() -> None:
    prim = GRAPH.mobility_primitive("WALK")
    q = np.array(GRAPH.postures[prim.from_posture].joints)
    walk = gaits.walk(q, prim.distance_m, prim.duration_s)
    _same_as_reference(walk, DT, int(round(walk.duration_s / DT)))
    drive = MOTIONS["DRIVE_STEP"]
    for dt in (0.0002, 0.0013, 0.004):
        _same_as_reference(drive, dt, int(round(drive.duration_s / dt)) + 3)


def test_reference_table_by_hand() -> None:
    # one phase of 1 s from 0 to 1 on every joint, wheels driven at 2 rad/s, then a hold:
    # at t = 0.5 the smooth step is 0.5 and its rate 1.5 /s; the ramp is at its cruise
    ph = gaits.Phase(
        1.0,
        np.zeros(32),
        np.ones(32),
        np.full(4, WHEEL_DRIVE),
        np.full(4, 2.0),
        np.ones(32, bool),
    )
    hold = gaits.Phase(
        0.5, np.ones(32), np.ones(32), np.full(4, WHEEL_HOLD), np.zeros(4), np.zeros(32, bool)
    )
    table = gaits.Motion((ph, hold), np.ones(32)).reference_table(0.125, 14)
    assert table.q[0:14:2, 0].tolist() == [0.0, 0.15625, 0.5, 0.84375, 1.0, 1.0, 1.0]
    assert table.qd[4, 0] == 1.5 and table.qd[4, 7] == 2.0
    assert table.qd[0, 7] == 0.0  # the ramp starts from rest
    assert table.qd[1, 7] == 2.0 * 0.125 / gaits.RAMP_UP_S
    assert table.qd[6, 7] == 2.0  # 0.25 s left: the ramp down (0.24 s) has not begun
    assert table.qd[7, 7] == 2.0 * 0.125 / gaits.RAMP_DOWN_S
    assert table.wheel_mode[:, 0].tolist() == [WHEEL_DRIVE] * 8 + [WHEEL_HOLD] * 6
    assert table.charged[:, 0].tolist() == [True] * 8 + [False] * 6
    assert segments(table) == [(0, 8), (8, 14)]


def test_segments_cut_where_modes_or_charged_change() -> None:
    n = 6
    modes = np.full((n, 4), WHEEL_HOLD)
    modes[2:, 1] = WHEEL_FREE
    charged = np.zeros((n, 32), bool)
    charged[4:, 0] = True
    table = ReferenceTable(np.zeros((n, 32)), np.zeros((n, 32)), modes, charged)
    assert segments(table) == [(0, 2), (2, 4), (4, 6)]
    one = ReferenceTable(np.zeros((1, 32)), np.zeros((1, 32)), modes[:1], charged[:1])
    assert segments(one) == [(0, 1)]


def test_sampled_callable_equals_its_values_and_a_seized_wheel_is_held() -> None:
    motion = MOTIONS["DRIVE_TO_SCULL"]
    n = int(round(motion.duration_s / DT))
    a, b = sample(motion.reference, DT, n), motion.reference_table(DT, n)
    for f in ("q", "qd", "wheel_mode", "charged"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    held = b.with_wheel_held(0, WHEEL_HOLD)
    assert (held.wheel_mode[:, 0] == WHEEL_HOLD).all()
    assert np.array_equal(held.wheel_mode[:, 1:], b.wheel_mode[:, 1:])
    assert (b.wheel_mode[:, 0] != WHEEL_HOLD).any()  # the original is untouched


def test_a_table_of_inconsistent_shapes_is_refused() -> None:
    with pytest.raises(ValueError, match="inconsistent shapes"):
        ReferenceTable(np.zeros((3, 32)), np.zeros((2, 32)), np.zeros((3, 4)), np.zeros((3, 32)))
    with pytest.raises(ValueError, match="inconsistent shapes"):
        ReferenceTable(np.zeros((0, 32)), np.zeros((0, 32)), np.zeros((0, 4)), np.zeros((0, 32)))


def _fused(
    modes: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    q_ref: np.ndarray,
    qd_ref: np.ndarray,
    integral: np.ndarray,
    hold: np.ndarray,
) -> np.ndarray:
    """The stepping loop's law (world.py ``_steps``), written out the same way."""
    kp, kd, lo, hi = law_gains(MOTOR, modes)
    q_eff = q_ref.copy()
    held = modes == WHEEL_HOLD
    q_eff[WHEEL_SLOTS[held]] += hold[held]
    bias = MOTOR.wheel_tau_ff * np.sign(qd_ref[WHEEL_SLOTS]) * (modes == WHEEL_DRIVE)
    integral = integral.copy()
    integral[WHEEL_SLOTS[modes != WHEEL_DRIVE]] = 0.0  # the stepping loop's segment start
    tau = kp * (q_eff - q)
    tau += kd * (qd_ref - qd)
    tau += integral
    tau[7::8] += bias
    return np.minimum(np.maximum(tau, lo), hi)


@pytest.mark.parametrize("modes", list(itertools.product((0, 1, 2), repeat=4)))
def test_the_32_wide_law_is_pd_torques_for_every_wheel_mode(modes: tuple[int, ...]) -> None:
    rng = np.random.default_rng(sum(m * 3**k for k, m in enumerate(modes)))
    wm = np.array(modes)
    for _ in range(20):
        q, q_ref = rng.normal(0, 0.5, 32), rng.normal(0, 0.5, 32)
        qd, qd_ref = rng.normal(0, 3, 32), rng.normal(0, 3, 32)
        qd_ref[WHEEL_SLOTS[:2]] = 0.0  # sign(0) = 0: no feed-forward
        integral = rng.uniform(-100, 100, 32)
        hold = rng.normal(0, 2, 4)
        integral_wheels_zero = integral.copy()  # a held or free wheel's slot is 0
        integral_wheels_zero[WHEEL_SLOTS[wm != WHEEL_DRIVE]] = 0.0
        integral_wheels_zero[WHEEL_SLOTS] = np.clip(integral_wheels_zero[WHEEL_SLOTS], -60, 60)
        integral[WHEEL_SLOTS] = integral_wheels_zero[WHEEL_SLOTS]
        want = pd_torques(MOTOR, q, qd, q_ref, qd_ref, integral_wheels_zero, wm, hold)
        got = _fused(wm, q, qd, q_ref, qd_ref, integral, hold)
        assert np.array_equal(got, want)  # bit for bit (-0.0 == 0.0)
    assert (np.abs(want) <= MOTOR.tau_max).all()


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 40), st.integers(0, 2**32 - 1))
def test_metering_a_run_at_once_equals_metering_each_step(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    tau, omega = rng.normal(0, 50, (n, 32)), rng.normal(0, 2, (n, 32))
    charged = rng.random((n, 32)) < 0.6
    k_cu = copper_coefficients(MOTOR)
    one, each = EnergyMeter(1.0, -2.0, 3.0, 4.0), EnergyMeter(1.0, -2.0, 3.0, 4.0)
    one.add_run(tau, omega, charged, k_cu, DT)
    for i in range(n):
        each.add(tau[i], omega[i], charged[i], k_cu, DT)
    for f in ("positive_work_j", "net_work_j", "copper_loss_j", "braked_work_j"):
        assert getattr(one, f) == pytest.approx(getattr(each, f), rel=1e-12, abs=1e-12), f


def test_metering_by_hand() -> None:
    # two steps of 0.5 s: joint 0 charged, 10 N m at 2 rad/s then -10 N m at 2 rad/s
    tau = np.zeros((2, 32))
    omega = np.zeros((2, 32))
    tau[:, 0], omega[:, 0] = (10.0, -10.0), (2.0, 2.0)
    tau[:, 1], omega[:, 1] = 5.0, 1.0  # a braked joint: recorded, not charged
    charged = np.zeros((2, 32), bool)
    charged[:, 0] = True
    m = EnergyMeter()
    m.add_run(tau, omega, charged, np.full(32, 0.01), 0.5)
    assert m.positive_work_j == 10.0  # 20 W for 0.5 s; the regenerating step is not recovered
    assert m.net_work_j == 0.0
    assert m.copper_loss_j == 1.0  # 0.01 x 100 W x 1 s
    assert m.braked_work_j == 5.0


def test_the_integral_by_hand_limbs_on_angle_driven_wheels_on_speed() -> None:
    # one step of 0.01 s: joint 1 (ki 1000) 0.02 rad short, the FR wheel (driven, k_i 280)
    # 0.5 rad/s slow, the RR wheel (held) and every rate error of a limb joint ignored
    modes = np.array([WHEEL_DRIVE, WHEEL_HOLD, WHEEL_FREE, WHEEL_DRIVE])
    gains = integral_gains(CLIMBING_MOTOR, modes, np.array(([0.0, 1000.0] + [0.0] * 6) * 4)) * 0.01
    err = np.zeros((2, 32))
    err[0, 1], err[1, 1] = 0.02, 7.0
    err[1, WHEEL_SLOTS] = (0.5, 3.0, 3.0, -0.25)
    err[0, WHEEL_SLOTS] = 9.0  # a wheel's angle error is no speed loop's
    integral = np.zeros(32)
    integral[WHEEL_SLOTS[3]] = -59.5
    integrate(integral, gains, err, integral_limits(CLIMBING_MOTOR))
    assert integral[1] == pytest.approx(0.2)
    assert integral[WHEEL_SLOTS].tolist() == pytest.approx([1.4, 0.0, 0.0, -60.0])  # clamped
    assert np.count_nonzero(integral) == 3


def test_a_stalled_driven_wheel_pushes_up_to_its_stall_torque_and_no_further() -> None:
    # a wheel held at 0 rad/s against a 0.4 rad/s reference: the voltage drive alone gives
    # k_b 0.4 + tau_ff = 7.1 N m; the integral adds k_i 0.4 N m a second up to the clamp
    modes = np.full(4, WHEEL_DRIVE)
    gains = integral_gains(CLIMBING_MOTOR, modes, np.zeros(32)) * DT
    integral, limit = np.zeros(32), integral_limits(CLIMBING_MOTOR)
    qd_ref = np.zeros(32)
    qd_ref[WHEEL_SLOTS] = 0.4
    err = np.stack((np.zeros(32), qd_ref))
    zeros, hold = np.zeros(32), np.zeros(4)
    first = pd_torques(CLIMBING_MOTOR, zeros, zeros, zeros, qd_ref, integral, modes, hold)
    assert first[WHEEL_SLOTS] == pytest.approx(16.0 * 0.4 + 0.73)
    for _ in range(int(round(0.25 / DT))):
        integrate(integral, gains, err, limit)
    quarter = pd_torques(CLIMBING_MOTOR, zeros, zeros, zeros, qd_ref, integral, modes, hold)
    assert quarter[WHEEL_SLOTS] == pytest.approx(16.0 * 0.4 + 0.73 + 280.0 * 0.4 * 0.25)
    for _ in range(int(round(2.0 / DT))):
        integrate(integral, gains, err, limit)
    assert pd_torques(CLIMBING_MOTOR, zeros, zeros, zeros, qd_ref, integral, modes, hold)[
        WHEEL_SLOTS
    ] == pytest.approx(CLIMBING_MOTOR.wheel_tau_max)
    assert integral[WHEEL_SLOTS] == pytest.approx(CLIMBING_MOTOR.wheel_tau_max)  # anti-windup
