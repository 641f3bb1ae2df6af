"""The in-primitive guards' pure rules (transition_guard.py): sideways drift, off the map."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.executive import faults
from rstar_exec.sim.heightmap import HeightMap
from rstar_exec.sim.pybullet import transition_guard as tg

LIMITS = tg.GuardLimits(every_ticks=10, lateral_drift_m=0.45, off_map_margin_m=0.1, unloaded_n=20)
# a 2 m x 3 m map: x -1 .. 1, y -1.5 .. 1.5
MAP = HeightMap(-1.0, -1.5, 0.5, np.zeros((7, 5)), np.full((7, 5), -1, np.int16), ())

coord = st.floats(-5.0, 5.0, allow_nan=False)
drift = st.lists(st.floats(-2.0, 2.0, allow_nan=False), min_size=1, max_size=50)


def test_the_shipped_limits_are_read_from_their_yaml() -> None:
    limits = tg.load_limits()
    assert limits.lateral_drift_m == 0.475 and limits.off_map_margin_m == 0.1
    assert limits.every_ticks == 10 and limits.unloaded_n == 20.0


def test_the_executive_names_every_guard_kind() -> None:
    assert set(tg.GUARD_KINDS) == set(faults.GUARD_KINDS)


def test_sideways_drift_golden() -> None:
    assert tg.verdict(np.array([]), LIMITS) is None
    assert tg.verdict(np.array([0.0, 0.2, -0.44]), LIMITS) is None
    kind, message = tg.verdict(np.array([0.0, 0.3, -0.46, 0.1]), LIMITS)  # type: ignore[misc]
    assert kind == "transition-drift" and "0.460 m sideways" in message


@given(drift)
def test_drift_trips_exactly_beyond_the_limit(lateral: list[float]) -> None:
    got = tg.verdict(np.array(lateral), LIMITS)
    assert (got is not None) == (max(abs(v) for v in lateral) > LIMITS.lateral_drift_m)
    # a history that tripped stays tripped as it grows (the guard is monotone)
    if got is not None:
        assert tg.verdict(np.array([*lateral, 0.0]), LIMITS) is not None


def test_unloaded_run_golden() -> None:
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    assert tg.unloaded_s(t, np.array([50, 0, 0, 50, 0]), 20.0) == 0.0  # last sample alone
    assert abs(tg.unloaded_s(t, np.array([50, 0, 50, 0, 0]), 20.0) - 0.1) < 1e-12
    assert tg.unloaded_s(t, np.array([50, 50, 50, 50, 50]), 20.0) == 0.0
    assert abs(tg.unloaded_s(t, np.array([0, 0, 0, 0, 0]), 20.0) - 0.4) < 1e-12
    assert tg.unloaded_s(np.array([]), np.array([]), 20.0) == 0.0


def test_edge_distance_golden() -> None:
    assert tg.edge_distance(np.array([[0.0, 0.0]]), MAP) == 1.0  # x edges 1 m away
    assert abs(tg.edge_distance(np.array([[0.0, 0.0], [0.5, 1.2]]), MAP) - 0.3) < 1e-12
    assert abs(tg.edge_distance(np.array([[-1.2, 0.0]]), MAP) + 0.2) < 1e-12  # beyond x_min
    assert not tg.off_map(np.array([[0.0, 1.35]]), MAP, 0.1)
    assert tg.off_map(np.array([[0.0, 1.45]]), MAP, 0.1)


@given(st.lists(st.tuples(coord, coord), min_size=1, max_size=6), st.floats(0.0, 0.5))
def test_off_map_is_the_map_shrunk_by_the_margin(pts: list[tuple[float, float]], m: float) -> None:
    a = np.array(pts)
    inside = (
        (a[:, 0] >= MAP.x_min + m)
        & (a[:, 0] <= MAP.x_max - m)
        & (a[:, 1] >= MAP.y_min + m)
        & (a[:, 1] <= MAP.y_max - m)
    )
    assert tg.off_map(a, MAP, m) == (not inside.all()) or np.isclose(tg.edge_distance(a, MAP), m)


def test_the_executive_answers_a_guard_fault_by_its_own_kind() -> None:
    out = SimpleNamespace(
        fault="off-map",
        telemetry={"guard_trip_s": 4.6},
        distance_m=0.1,
        energy_j=10.0,
        duration_s=6.0,
    )
    fault = faults.check_outcome(out, "HIGH_TO_DRIVE")
    assert fault is not None and fault.kind == "off-map"
    assert "4.60 s into it" in fault.message and fault.details["trip_s"] == 4.6
    out.fault = "transition-drift"
    fault = faults.check_outcome(out, "HIGH_TO_DRIVE")
    assert fault is not None and fault.kind == "transition-drift"
    out.fault = "joint-tracking"  # the late posture check stays a primitive fault
    fault = faults.check_outcome(out, "HIGH_TO_DRIVE")
    assert fault is not None and fault.kind == "primitive-fault"
