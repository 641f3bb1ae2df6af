"""The crawl on perceived ground: the memory of DEM cells, footholds, keyframes (pure)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim import dem as demlib
from rstar_exec.sim.pybullet import footing, gaits
from rstar_exec.sim.pybullet.footing import PerceivedGround, ProbingReference, stride_footing
from rstar_exec.sim.pybullet.kinematics import wheel_centres

GRAPH = load_graph()
WALK = np.array(GRAPH.postures["WALK_STANCE"].joints)


def _memory_with_a_step(edge_m: float, rise_m: float) -> PerceivedGround:
    g = demlib.GRID
    lx, _ = g.centres()
    dem = np.where(lx >= edge_m, rise_m, 0.0)
    dem[:, 0] = np.nan  # a column never seen
    mem = PerceivedGround()
    mem.add(dem, demlib.Pose2(0.0, 0.0, 0.0), np.array([0.05, 0.0, 0.0]))  # plane at z 0.05
    return mem


def test_memory_holds_world_heights_of_seen_cells_only() -> None:
    mem = _memory_with_a_step(1.05, 0.2)
    # 2 cm memory cells over the 2.0 x 1.7 m seen (one 0.1 m column of 18 never seen)
    assert len(mem) * 0.02**2 == pytest.approx(2.0 * 1.7, rel=0.08)
    assert mem.height_at(0.42, 0.0) == pytest.approx(0.05)  # DEM 0 on a plane at 0.05
    assert mem.height_at(1.51, 0.3) == pytest.approx(0.25)
    assert math.isnan(mem.height_at(0.42, -0.85))  # the unseen column
    assert math.isnan(mem.height_at(0.1, 0.0))  # behind the DEM
    # the top's memory cells start at 1.06 (the first DEM cell above the edge spans
    # [1.05, 1.15]): a wheel at 1.05 rests on the one 2 cm ahead, at
    # 0.2 - 0.12 + sqrt(0.12^2 - 0.02^2) above the plane
    assert mem.foothold_at(1.05, 0.0, 0.0) == pytest.approx(
        0.05 + 0.2 - 0.12 + math.sqrt(0.12**2 - 0.02**2)
    )
    assert mem.foothold_at(0.62, 0.0, 0.0) == pytest.approx(0.05)  # far from it: the floor


def test_memory_keeps_the_lowest_sighting_so_an_edge_sharpens() -> None:
    # A DEM cell holds the highest point in it. A riser at 1.08: seen from x = 0 the
    # cell [1.05, 1.15] reads high, so the top seems to start at the memory cell of
    # 1.06; seen again from x = 0.02 the cell [0.97, 1.07] reads low, and the memory
    # cell [1.06, 1.08) takes the lower value: the top now starts at 1.08.
    g = demlib.GRID
    mem = PerceivedGround()
    lx, _ = g.centres()
    for x0 in (0.0, 0.02):
        high = lx + x0 + g.cell_m / 2 > 1.08  # the cell holds some of the top
        mem.add(np.where(high, 0.2, 0.0), demlib.Pose2(x0, 0.0, 0.0), np.zeros(3))
        if x0 == 0.0:
            assert mem.height_at(1.07, 0.0) == pytest.approx(0.2)
    assert mem.height_at(1.05, 0.0) == pytest.approx(0.0)
    assert mem.height_at(1.07, 0.0) == pytest.approx(0.0)
    assert mem.height_at(1.09, 0.0) == pytest.approx(0.2)


def test_footholds_keep_off_an_edge() -> None:
    # a 0.2 m riser at 1.05 seen on every line: a wheel stands a radius + margin short of
    # it, or past it by the top margin; nominal 0.1 m steps that would land between are
    # shortened, or, with no room left, lengthened over the zone in one step
    mem = _memory_with_a_step(1.05, 0.2)
    foot = np.array([0.70, 0.0, 0.05])
    safe = footing.safe_steps(mem, foot, 0.0, 0.4)
    xs = foot[0] + np.arange(len(safe)) * 0.01
    low_limit = 1.06 - footing.WHEEL_RADIUS - footing.EDGE_MARGIN_M  # the memory's edge
    assert safe[xs < low_limit - 0.021].all()
    assert not safe[(xs > low_limit + 0.021) & (xs < 1.06 + footing.TOP_MARGIN_M)].any()
    assert safe[xs > 1.06 + mem.cell_m + footing.TOP_MARGIN_M + 0.011].all()
    assert footing.choose_step(safe, 0.1) == pytest.approx(0.1)
    near = np.array([0.895, 0.0, 0.05])
    step = footing.choose_step(footing.safe_steps(mem, near, 0.0, 0.4), 0.1)
    assert 0.895 + step > 1.06 + footing.TOP_MARGIN_M  # over the zone in one step
    stride = stride_footing(np.array([near] * 4), 0.0, 0.1, mem)
    assert stride.step == pytest.approx((step,) * 4)
    assert stride.swing == pytest.approx((0.2,) * 4)  # the swing clears the top


def test_choose_step_rules() -> None:
    safe = np.array([True] * 5 + [False] * 20 + [True] * 6)  # 0..4 cm, then 25..30 cm
    assert footing.choose_step(safe, 0.1) == pytest.approx(0.04)  # shortened
    safe[3:5] = False
    assert footing.choose_step(safe, 0.1) == pytest.approx(0.25)  # too short: lengthened
    assert footing.choose_step(np.zeros(31, bool), 0.1) == pytest.approx(0.1)


def test_choose_step_falls_back_to_a_foothold_borne_square() -> None:
    # nothing in reach off edges (a log or a rock wider than a step and its margins):
    # the same rule over the borne-square advances (its top, or the floor short of it)
    nothing = np.zeros(33, bool)
    borne = np.array([True] * 3 + [False] * 11 + [True] * 7 + [False] * 12)  # 0-2, 14-20 cm
    assert footing.choose_step(nothing, 0.1, lambda: borne) == pytest.approx(0.14)
    short = nothing.copy()
    short[:2] = True  # only a 1 cm step is off edges: the borne top is taken instead
    assert footing.choose_step(short, 0.1, lambda: borne) == pytest.approx(0.14)
    assert footing.choose_step(short, 0.1, lambda: nothing) == pytest.approx(0.01)
    assert footing.choose_step(nothing, 0.1, lambda: nothing) == pytest.approx(0.1)
    assert footing.choose_step(nothing, 0.1) == pytest.approx(0.1)
    safe = nothing.copy()
    safe[:6] = True  # a safe step of 5 cm: the borne fallback is not asked
    assert footing.choose_step(safe, 0.1, lambda: 1 / 0) == pytest.approx(0.05)


def test_a_wheel_on_an_obstacles_flank_is_not_borne_square() -> None:
    # a 0.1 m high, 0.2 m long block (a log as the DEM sees it): a wheel whose rest is
    # on its flank is not borne square; on the floor short of it and on its top it is
    g = demlib.GRID
    lx, _ = g.centres()
    dem = np.where((lx >= 1.05) & (lx < 1.25), 0.1, 0.0)
    mem = PerceivedGround()
    mem.add(dem, demlib.Pose2(0.0, 0.0, 0.0), np.zeros(3))
    xs = np.arange(0.8, 1.6, 0.01)
    top = xs[[mem.height_at(x, 0.0) > 0.05 for x in xs]]
    near, far = float(top.min()), float(top.max())
    foot = np.array([0.8, 0.0, 0.0])
    borne = footing.borne_steps(mem, foot, 0.0, 0.6)
    at = foot[0] + np.arange(len(borne)) * 0.01

    def ok(x: float) -> bool:
        return bool(borne[int(np.argmin(np.abs(at - x)))])

    assert ok(near - footing.WHEEL_RADIUS - 0.03)  # the floor short of it
    assert not ok(near - 0.05)  # the flank: the wheel rests on the block's edge
    assert ok(0.5 * (near + far))  # its top
    assert not ok(far + 0.05)  # the far flank
    assert ok(far + footing.WHEEL_RADIUS + 0.03)  # the floor past it


def test_stride_footing_is_relative_to_the_ground_under_the_body() -> None:
    mem = _memory_with_a_step(1.05, 0.2)
    contacts = np.array([[1.4, -0.5, 0.25], [0.4, -0.5, 0.05], [0.4, 0.5, 0.05], [1.4, 0.5, 0.25]])
    f = stride_footing(contacts, 0.0, 0.1, mem)
    assert f.now == pytest.approx((0.1, -0.1, -0.1, 0.1))
    assert f.next == pytest.approx((0.1, -0.1, -0.1, 0.1))
    assert f.felt == (False,) * 4


def test_level_footing_walk_is_the_flat_walk_exactly() -> None:
    flat = gaits.walk(WALK, 0.1, 10.0)
    assert flat.probes == () and np.array_equal(flat.target, WALK)
    rough = gaits.walk(WALK, 0.1, 10.0, gaits.Footing((0.0,) * 4, (0.0,) * 4))
    # every set-down guarded: each leg's in WALK_SETDOWN_STEPS consecutive phases
    legs = [leg for _, leg in rough.probes]
    assert legs == [leg for leg in (1, 0, 2, 3) for _ in range(gaits.WALK_SETDOWN_STEPS)]
    for k in range(0, len(rough.probes), gaits.WALK_SETDOWN_STEPS):
        phases = [ph for ph, _ in rough.probes[k : k + gaits.WALK_SETDOWN_STEPS]]
        assert phases == list(range(phases[0], phases[0] + gaits.WALK_SETDOWN_STEPS))
    assert rough.duration_s == pytest.approx(flat.duration_s)


@pytest.mark.parametrize("rise", [0.1, 0.2, -0.2])
def test_stepping_up_and_down_keeps_the_feet_on_their_footholds(rise: float) -> None:
    footing = gaits.Footing((0.0,) * 4, (rise, 0.0, 0.0, rise), felt=(True,) * 4)
    frames, probes = gaits._walk_keyframes(tuple(WALK.tolist()), 0.1, footing)
    last = wheel_centres(frames[-1][0])
    stance = wheel_centres(WALK)
    # the front feet stand ``rise`` above the rear ones, the body above their mean
    # less the crouch; one stride forward of the stance
    dz = last[:, 2] - stance[:, 2]
    assert dz[0] - dz[1] == pytest.approx(rise, abs=2e-3)
    assert dz[3] - dz[2] == pytest.approx(rise, abs=2e-3)
    assert dz[1] == pytest.approx(-rise / 2 + footing.crouch_m, abs=2e-3)
    assert [leg for _, leg in probes[:: gaits.WALK_SETDOWN_STEPS]] == [1, 0, 2, 3]


@pytest.mark.parametrize("seen", [True, False])
def test_a_guarded_set_down_goes_straight_down_over_its_foothold(seen: bool) -> None:
    # The set-down's keyframes lie on the vertical through the foothold (torso frame,
    # the body still during it): a joint-space phase from the lifted foot to its end
    # bent the wheel off it (measured 0.8-1.3 cm seen, 7-13 cm unseen), and the felt
    # re-plan then dragged the loaded foot back to it in one tick
    ahead = 0.0 if seen else float("nan")
    footing = gaits.Footing((0.0,) * 4, (ahead,) * 4)
    frames, probes = gaits._walk_keyframes(tuple(WALK.tolist()), 0.1, footing)
    for k in range(0, len(probes), gaits.WALK_SETDOWN_STEPS):
        first, leg = probes[k]
        down = [wheel_centres(frames[f][0])[leg] for f in range(first - 1, first + 4)]
        xy = np.array([c[:2] for c in down])
        # on the line to a few mm (the deepest keyframe of an unseen one is near the
        # limb's reach, where the IK's residual grows: 2.3 mm) against 7-13 cm before
        assert np.abs(xy - xy[-1]).max() < 5e-3, (leg, xy)
        z = np.array([c[2] for c in down])
        assert np.all(np.diff(z) < 0.0)  # and going down all the way


def test_a_set_downs_consecutive_guarded_phases_are_one_probe_window() -> None:
    footing = gaits.Footing((0.0,) * 4, (0.0,) * 4)
    motion = gaits.walk(WALK, 0.1, 10.0, footing)
    probe = ProbingReference(motion, footing, lambda f: motion, lambda _leg: (0.0, 0.0), 0.0)
    starts = np.cumsum([0.0] + [ph.duration_s for ph in motion.phases])
    n = gaits.WALK_SETDOWN_STEPS
    expect = [
        (starts[motion.probes[k][0]], starts[motion.probes[k + n - 1][0] + 1], motion.probes[k][1])
        for k in range(0, len(motion.probes), n)
    ]
    assert [leg for *_, leg in probe._windows] == [leg for *_, leg in expect] == [1, 0, 2, 3]
    assert np.allclose([w[:2] for w in probe._windows], [e[:2] for e in expect])


def test_a_step_beyond_reach_is_refused() -> None:
    with pytest.raises(ValueError, match="out of reach"):
        gaits._walk_keyframes(
            tuple(WALK.tolist()), 0.1, gaits.Footing((0.0,) * 4, (-0.4, 0.0, 0.0, -0.4))
        )


def test_a_felt_foothold_out_of_reach_holds_the_stride_instead_of_raising() -> None:
    # A guarded set-down feels the ground where no stride can reach it: the re-plan
    # refuses (ValueError), and the reference must hold where it is, flag it and return,
    # never raise out of the physics loop (it crashed `rstar learn collect`).
    footing = gaits.Footing((0.0,) * 4, (0.0,) * 4)
    motion = gaits.walk(WALK, 0.1, 10.0, footing)
    (phase, leg), *_ = motion.probes
    start = float(sum(ph.duration_s for ph in motion.phases[:phase]))

    def replan(_f: gaits.Footing) -> gaits.Motion:
        raise ValueError("RL: foothold out of reach")

    probe = ProbingReference(motion, footing, replan, lambda _leg: (100.0, -0.9), 0.0)
    held = probe(start + 1e-3)  # contact felt at once: freeze and re-plan
    assert probe.unreachable and not probe.missing
    later = probe(motion.duration_s - 1e-3)
    assert np.array_equal(later[0], held[0]) and not later[1].any()  # held, at rest


def _probing(dt: float | None, ticks: int) -> tuple[ProbingReference, list]:
    footing = gaits.Footing((0.0,) * 4, (0.0,) * 4)
    motion = gaits.walk(WALK, 0.1, 10.0, footing)
    asked: list = []

    def felt(leg: int) -> tuple[float, float]:
        # each foot touches on its 40th tick inside its window, 2 cm below the plan
        asked.append(leg)
        return (100.0 if asked.count(leg) == 40 else 0.0), -0.02

    def replan(f: gaits.Footing) -> gaits.Motion:
        return gaits.walk(WALK, 0.1, 10.0, f)

    return ProbingReference(motion, footing, replan, felt, 0.0, dt=dt, ticks=ticks), asked


def test_a_probing_reference_served_from_its_table_is_the_motions_bit_for_bit() -> None:
    # Outside its set-down windows the probing walk serves the rows of its motion's
    # table (re-computed after each re-plan) instead of asking Motion.reference at every
    # tick: the same reference at every tick of the run, through the four felt feet and
    # their re-plans, as the one that asks the motion.
    dt = 0.002
    ticks = int(round(10.0 / dt))
    asking, asked_a = _probing(None, ticks)
    tabled, asked_t = _probing(dt, ticks)
    for i in range(ticks):
        a, b = asking(i * dt), tabled(i * dt)
        for x, y in zip(a, b, strict=True):
            x, y = np.asarray(x), np.asarray(y)
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), i
    assert asked_a == asked_t and len(tabled.felt_m) == 4
    assert tabled.felt_m == asking.felt_m and not tabled.missing and not asking.missing
    assert tabled._table_of is tabled.motion  # the last re-plan's table was the one served


def test_a_replanned_strides_stored_solutions_are_the_ik_bit_for_bit() -> None:
    # A stride re-planned on a felt left foot solves the right side's poses again with
    # the same targets and seeds: the stored solutions make the same keyframes, bit for
    # bit, as solving all of them afresh.
    key = tuple(WALK.tolist())
    planned = gaits.Footing((0.0,) * 4, (0.01, -0.02, 0.03, 0.0))
    felt = dataclasses.replace(
        planned, next=(0.01, -0.02, -0.01, 0.0), felt=(True, True, True, False)
    )

    def frames(f: gaits.Footing) -> list[bytes]:
        gaits._walk_keyframes.cache_clear()
        return [q.tobytes() for q, _ in gaits._walk_keyframes(key, 0.1, f)[0]]

    gaits._ROUGH_IK.clear()
    frames(planned)
    stored = len(gaits._ROUGH_IK)
    warm = frames(felt)
    assert len(gaits._ROUGH_IK) - stored < stored  # some of its poses were stored ones
    gaits._ROUGH_IK.clear()
    assert frames(felt) == warm
