"""A live reference (asked tick by tick, between the steps) runs the same loop as a table.

``stepping.run`` steps a ``live`` reference (the walk's guarded set-down reads the world
as it runs) in the loop that steps a tabled one, its segments ending where the wheel
modes change: the same reference given either way gives the same run, bit for bit (the
energy sums aside: added in the same order here too). The monitor's due steps, kept as
tick indices, are the steps the float comparison picks.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet import gaits, kinematics, stepping
from rstar_exec.sim.pybullet.motor import EnergyMeter
from rstar_exec.sim.pybullet.world import PhysicsWorld, WorldConfig

GRAPH = load_graph()


class _Live:
    """A motion's reference flagged live, recording the times it is asked at."""

    live = True

    def __init__(self, motion: gaits.Motion) -> None:
        self.motion = motion
        self.asked: list[float] = []

    def __call__(self, t: float):  # noqa: ANN204 - the reference tuple
        self.asked.append(t)
        return self.motion.reference(t)


def _run(world: PhysicsWorld, saved: int, reference, duration_s: float) -> dict:  # noqa: ANN001
    world.restore(saved)
    meter, hold, seen = EnergyMeter(), np.zeros(4), []

    def monitor(t: float, tau: np.ndarray) -> float:
        seen.append((t, tau.tolist()))
        return t + 0.1

    q, qd = world.run(reference, duration_s, meter, hold, monitor=monitor)
    return {
        "q": q.tolist(),
        "qd": qd.tolist(),
        "hold": hold.tolist(),
        "meter": [meter.positive_work_j, meter.net_work_j, meter.copper_loss_j],
        "jump": world.max_tick_jump_m,
        "monitor": seen,
        "state": world.full_state(),
    }


def test_a_live_reference_gives_the_tabled_run() -> None:
    posture = GRAPH.postures["DRIVE_STANCE"]
    world = PhysicsWorld(WorldConfig(), 1.0, np.array(posture.joints))
    try:
        saved = world.save()
        q0 = np.array(posture.joints)
        drive = gaits.drive(q0, 0.1, 2.084)  # driven, then held: the anchors are taken
        inch = gaits.inchworm(q0, 0.1, 5.882)  # the wheel modes change six times
        for motion, duration in ((drive, drive.duration_s), (inch, 3.0)):
            n = world.ticks(duration)
            table = _run(world, saved, motion.reference_table(world.config.dt, n), duration)
            live_ref = _Live(motion)
            live = _run(world, saved, live_ref, duration)
            assert live == table
            # asked once a tick, in order, before each step (never twice at a tick)
            assert live_ref.asked == [i * world.config.dt for i in range(n)]
            assert len(table["monitor"]) > 3
    finally:
        world.close()


@settings(max_examples=300, deadline=None)
@given(
    st.floats(0.0, 50.0, allow_nan=False),
    st.sampled_from((0.002, 0.001, 0.0013, 0.004)),
)
def test_the_due_tick_is_the_first_step_the_time_comparison_picks(due: float, dt: float) -> None:
    i = stepping._due_tick(due, dt)
    assert (i + 1) * dt + stepping.MONITOR_SLACK_S >= due
    assert i == 0 or i * dt + stepping.MONITOR_SLACK_S < due
    assert stepping._due_tick(math.inf, dt) == math.inf


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_the_ik_rotation_error_written_out_is_np_cross_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    want = sum(np.cross(a[:, k], b[:, k]) for k in range(3))
    assert np.array_equal(kinematics._columns_cross_sum(a, b), want)
