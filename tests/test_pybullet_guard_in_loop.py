"""A tabled primitive's guard sampled by the stepping loop gives the live-guarded run.

On shaped ground every primitive is guarded (``transition_guard``). The guard around a
table used to make the run a live reference (asked tick by tick); the loop now samples
it at its ticks and keeps the table, switching to the guard's stop only when it trips.
The same guard either way gives the same run, bit for bit: the same samples at the same
ticks, the same trip, the same stop, energies and end state; tripping at the first tick,
mid-segment and never, at a sampling period that does and one that does not fall on
the segments' first ticks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import numpy as np
import pybullet as p
import pytest
from test_pybullet_transition_guard import _narrow

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet.motor import EnergyMeter
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.pybullet.reference import segments
from rstar_exec.sim.pybullet.transition_guard import GuardedReference, load_limits
from rstar_exec.sim.scenario import load_scenario

GRAPH = load_graph()


def _placed(sc, posture: str, y: float, yaw: float) -> PybulletPlant:  # noqa: ANN001
    pl = PybulletPlant(sc, GRAPH, 0, posture=posture)
    state = pl.world.full_state()
    state["base"][0:2] = [0.0, y]
    state["base"][3:7] = list(p.getQuaternionFromEuler((0.0, 0.0, yaw)))
    state["base"][7:13] = [0.0] * 6
    pl.world.set_full_state(state)
    return pl


@pytest.fixture(scope="module")
def shoal() -> Iterator[tuple[PybulletPlant, int]]:
    # HIGH_TO_DRIVE: the body drifts 0.32 m sideways (one segment: the rear pair held)
    pl = _placed(load_scenario("train-shoal", plant="pybullet"), "HIGH_STANCE", 0.0, 0.0)
    yield pl, pl.world.save()  # every case starts from the saved state
    pl.close()


@pytest.fixture(scope="module")
def narrow(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[PybulletPlant, int]]:
    # a drive step (driven, then held: two segments) towards the map's side, 0.07 m short
    # of the guard's margin (test_pybullet_transition_guard: it trips at 1.24 s)
    pl = _placed(
        load_scenario(_narrow(tmp_path_factory.mktemp("narrow"))), "DRIVE_STANCE", 0.40, math.pi / 2
    )
    yield pl, pl.world.save()
    pl.close()


def _run(pl: PybulletPlant, saved: int, primitive: str, limits, tabled: bool) -> dict:  # noqa: ANN001
    w = pl.world
    w.restore(saved)
    prim = GRAPH.primitives[primitive]
    motion, _ = pl._motion(prim)
    n = w.ticks(motion.duration_s)
    table = motion.reference_table(pl.config.dt, n)
    transition = prim.kind == "transition"
    guard = GuardedReference(table, w, pl.config.dt, transition=transition, limits=limits)
    meter, hold, seen = EnergyMeter(), np.zeros(4), []

    def monitor(t: float, tau: np.ndarray) -> float:
        seen.append((t, tau.tolist()))
        return t + 0.1

    kwargs = {"guard": guard} if tabled else {}
    q, qd = w.run(
        table if tabled else guard,
        motion.duration_s,
        meter,
        hold,
        None,
        motion.ki,
        monitor,
        **kwargs,
    )
    return {
        "q": q.tolist(),
        "qd": qd.tolist(),
        "hold": hold.tolist(),
        "meter": [meter.positive_work_j, meter.net_work_j, meter.copper_loss_j],
        "jump": w.max_tick_jump_m,
        "monitor": seen,
        "state": w.full_state(),
        "trace": guard.trace,
        "fault": (guard.fault, guard.message, guard.fault_t_s),
        "segments": len(segments(table)),
    }


def _both(at: tuple[PybulletPlant, int], primitive: str, limits) -> dict:  # noqa: ANN001
    live = _run(*at, primitive, limits, tabled=False)
    tabled = _run(*at, primitive, limits, tabled=True)
    assert tabled == live
    assert len(live["trace"]) > 10
    return live


@pytest.mark.parametrize("every", [10, 7])
@pytest.mark.parametrize("drift_m", [-1.0, 0.1, 10.0])
def test_a_transitions_guard_in_the_loop_is_the_live_guard_bit_for_bit(
    shoal: tuple[PybulletPlant, int], drift_m: float, every: int
) -> None:
    limits = dataclasses.replace(load_limits(), every_ticks=every, lateral_drift_m=drift_m)
    live = _both(shoal, "HIGH_TO_DRIVE", limits)
    assert (live["fault"][0] == "transition-drift") == (drift_m < 1.0)
    if drift_m < 0.0:
        assert live["fault"][2] == 0.0  # at the first sample, before the first step


@pytest.mark.parametrize("every", [10, 7])
@pytest.mark.parametrize("margin_m", [5.0, None, -5.0])
def test_a_drives_guard_in_the_loop_is_the_live_guard_bit_for_bit(
    narrow: tuple[PybulletPlant, int], margin_m: float | None, every: int
) -> None:
    limits = load_limits()
    margin = limits.off_map_margin_m if margin_m is None else margin_m
    limits = dataclasses.replace(limits, every_ticks=every, off_map_margin_m=margin)
    live = _both(narrow, GRAPH.mobility_primitive("DRIVE").name, limits)
    assert live["segments"] > 1
    assert (live["fault"][0] == "off-map") == (margin_m != -5.0)
    if margin_m is None:  # mid-run, in the driven segment
        assert 0.5 < live["fault"][2] < 2.0


def test_a_guard_with_a_live_reference_is_refused(shoal: tuple[PybulletPlant, int]) -> None:
    pl, _ = shoal
    w = pl.world
    motion, _ = pl._motion(GRAPH.primitives["HIGH_TO_DRIVE"])
    table = motion.reference_table(pl.config.dt, w.ticks(motion.duration_s))
    guard = GuardedReference(table, w, pl.config.dt, transition=True)
    with pytest.raises(ValueError, match="samples its own guard"):
        w.run(guard, motion.duration_s, EnergyMeter(), np.zeros(4), guard=guard)
