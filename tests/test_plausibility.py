"""The implausible-motion rule: hand-computed bounds, its decision, and what the books count."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.dictionary import load_dictionary
from rstar_exec.executive import session
from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.faults import (
    MOTION_LIMITS,
    MotionBound,
    check_motion,
    motion_bound,
)
from rstar_exec.executive.telemetry import read_telemetry
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import check_file
from rstar_exec.sim.plant import Outcome
from rstar_exec.sim.pybullet.kinematics import posture_shift_m
from rstar_exec.sim.scenario import load_scenario
from rstar_exec.sim.surrogate import SurrogatePlant

DICT = load_dictionary()
GRAPH = load_graph()
FLAT = load_scenario("flat")


def test_mobility_bound_by_hand() -> None:
    # DRIVE_STEP: 0.1 m in 2.083 s -> forward 2.5 x 0.1, back 0.1 m/s x 2.083 s,
    # shift the larger of the two plus the 0.05 m floor, 1 m/s between ticks
    b = motion_bound("mobility", 0.1, 2.083, 0.0)
    assert b.forward_m == pytest.approx(0.25)
    assert b.back_m == pytest.approx(0.2083)
    assert b.shift_m == pytest.approx(0.30)
    assert b.speed_mps == pytest.approx(1.0)
    # WALK_STEP: 0.1 m in 10 s: the slide allowance (1.0 m) exceeds the forward one
    w = motion_bound("mobility", 0.1, 10.0, 0.0)
    assert (w.forward_m, w.back_m, w.shift_m) == pytest.approx((0.25, 1.0, 1.05))


def test_transition_bound_from_the_postures_geometry() -> None:
    # UNSTOW: every wheel centre moves 0.1378 m along x and 0.328 m down in the torso
    # frame (hand: from the STOWED and CROUCH joint vectors' forward kinematics) = 0.356 m
    unstow = GRAPH.primitives["UNSTOW"]
    g = posture_shift_m(
        np.array(GRAPH.postures["STOWED"].joints), np.array(GRAPH.postures["CROUCH"].joints)
    )
    assert g == pytest.approx(0.356, abs=1e-3)
    b = motion_bound("transition", unstow.distance_m, unstow.duration_s, g)
    assert b.shift_m == pytest.approx(2 * 0.356 + 0.05, abs=2e-3)
    assert b.forward_m == b.back_m == b.shift_m


BOUND = MotionBound(forward_m=0.25, back_m=0.2, shift_m=0.3, speed_mps=1.0)


@pytest.mark.parametrize(
    ("distance", "telemetry", "beyond"),
    [
        (0.1, {}, set()),
        (0.25, {}, set()),  # at the bound: believed
        (0.2501, {}, {"distance_m"}),
        (-0.2, {}, set()),
        (-0.21, {}, {"distance_m"}),
        (0.1, {"body_shift_m": 0.31}, {"body_shift_m"}),
        # 2.4 mm in one 2 ms tick is 1.2 m/s > 1 m/s
        (0.1, {"max_tick_jump_m": 0.0024, "tick_s": 0.002}, {"max_tick_jump_m"}),
        (0.1, {"max_tick_jump_m": 0.0019, "tick_s": 0.002}, set()),
        # the -30 deg slope's UNSTOW as measured: every figure beyond
        (45.4, {"body_shift_m": 45.4, "max_tick_jump_m": 0.024, "tick_s": 0.002}, None),
        (float("nan"), {}, set()),  # not finite: check_outcome's business
    ],
)
def test_rule_by_hand(distance: float, telemetry: dict, beyond: set | None) -> None:
    fault = check_motion(Outcome(distance, 1.0, 1.0, telemetry), "P", BOUND)
    if beyond is None:
        beyond = {"distance_m", "body_shift_m", "max_tick_jump_m"}
    if not beyond:
        assert fault is None
    else:
        assert fault is not None and fault.kind == "implausible-motion"
        assert set(fault.details["beyond"]) == beyond
        assert fault.details["primitive"] == "P"


@given(
    forward=st.floats(0.0, 10.0),
    back=st.floats(0.0, 10.0),
    d=st.floats(-1e6, 1e6, allow_nan=False),
)
def test_a_believed_distance_is_always_within_the_bound(forward, back, d) -> None:
    bound = MotionBound(forward, back, 1e9, 1e9)
    if check_motion(Outcome(d, 1.0, 1.0), "P", bound) is None:
        assert -back <= d <= forward


class SlidingPlant(SurrogatePlant):
    """The surrogate, with each mobility step's measured distance scaled by a drawn factor."""

    def __init__(self, *a, factors: list[float], **kw) -> None:
        super().__init__(*a, **kw)
        self.factors = list(factors)

    def execute(self, primitive):  # noqa: ANN001, ANN201
        out = super().execute(primitive)
        if primitive.kind != "mobility" or not self.factors:
            return out
        k = self.factors.pop(0)
        return Outcome(out.distance_m * k, out.energy_j, out.duration_s, out.telemetry)


def _sol(tmp: Path, factors: list[float]) -> session.SolReport:
    seq = tmp / "seq.yaml"
    seq.write_text(
        "sequence: t\nsol: 7\ndictionary: {name: robosimian, version: 1}\ncommands:\n"
        "  - cmd: TRAVERSE\n    args: {distance_m: 0.6, mode: DRIVE}\n"
    )
    plan = check_file(seq, DICT, GRAPH).plan
    assert plan is not None

    def make(s: int, posture: str) -> SurrogatePlant:
        return SlidingPlant(FLAT, GRAPH, np.random.default_rng(s), posture=posture, factors=factors)

    req = session.SolRequest(
        sequence_sha256=session.file_sha256(seq),
        plant="surrogate",
        scenario="flat",
        seed=0,
        out_dir=tmp / "out",
        state_path=None,
        plot=False,
    )
    return session.run_sol(
        plan=plan,
        dictionary=DICT,
        graph=GRAPH,
        request=req,
        loaded=session.open_state(None, DICT.sha256),
        make_plant=make,
    )


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-300.0, 300.0, allow_nan=False), min_size=1, max_size=8))
def test_no_counted_step_exceeds_its_bound(factors: list[float]) -> None:
    unit = GRAPH.primitives["DRIVE_STEP"]
    bound = motion_bound("mobility", unit.distance_m, unit.duration_s, 0.0)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        report = _sol(tmp, factors)
        rows = [r for r in read_telemetry(tmp / "out" / "telemetry.csv") if r["kind"] == "mobility"]
        counted = np.diff([0.0] + [float(r["odometer_m"]) for r in rows])
        assert np.all(counted <= bound.forward_m + 1e-12)
        assert np.all(counted >= -bound.back_m - 1e-12)
        events = read_events(tmp / "out" / "events.jsonl")
        used = (factors + [1.0] * len(rows))[: len(rows)]
        inside = [-bound.back_m <= unit.distance_m * k <= bound.forward_m for k in used]
        fault = report.summary["fault"]
        if fault is not None and fault["kind"] == "implausible-motion":
            # the first thrown step faults: every earlier one was inside, it is not counted
            assert inside[:-1] == [True] * (len(used) - 1) and not inside[-1]
            assert counted[-1] == 0.0
            assert report.exit_code == 3 and events[-1]["event"] == "SAFE_STOP"
            assert events[-1]["args"]["reached_safe_posture"] is False  # held, not moved
        else:
            assert all(inside)


def test_the_limits_table_is_the_documented_one() -> None:
    assert (
        MOTION_LIMITS.forward_units,
        MOTION_LIMITS.slide_mps,
        MOTION_LIMITS.transition_factor,
        MOTION_LIMITS.transition_floor_m,
        MOTION_LIMITS.body_speed_mps,
        MOTION_LIMITS.walk_stride_m,
    ) == (2.5, 0.1, 2.0, 0.05, 1.0, 0.32)


def test_a_walk_step_may_gain_the_crawls_longest_stride() -> None:
    # WALK_STEP: 0.1 m in 10 s; the crawl lengthens a step over an edge zone up to
    # WALK_MAX_STEP_M and ends over its footholds' mean, so its forward bound is 0.32 m,
    # not 2.5 x 0.1; every other mode, and the back and shift bounds, as before
    from rstar_exec.sim.pybullet.footing import WALK_MAX_STEP_M

    assert MOTION_LIMITS.walk_stride_m == WALK_MAX_STEP_M
    walk = GRAPH.primitives["WALK_STEP"]
    w = motion_bound("mobility", walk.distance_m, walk.duration_s, 0.0, mode="WALK")
    assert (w.forward_m, w.back_m, w.shift_m) == pytest.approx((0.32, 1.0, 1.05))
    for name in ("DRIVE_STEP", "INCHWORM_STEP", "SCULL_STEP"):
        p = GRAPH.primitives[name]
        assert motion_bound("mobility", p.distance_m, p.duration_s, 0.0, mode=p.mode) == (
            motion_bound("mobility", p.distance_m, p.duration_s, 0.0)
        )
    # a measured 0.255 m climbing stride is believed; 0.33 m is not
    assert check_motion(Outcome(0.255, 1.0, 1.0, {}), "WALK_STEP", w) is None
    fault = check_motion(Outcome(0.33, 1.0, 1.0, {}), "WALK_STEP", w)
    assert fault is not None and fault.kind == "implausible-motion"


@pytest.mark.parametrize(
    ("segment", "slip", "refused"),
    [
        ("slope_deg: 10.0", "", False),
        ("slope_deg: -10.0", "", False),
        ("slope_deg: 10.5", "", True),
        ("slope_deg: -30.0", "", True),
        ("slope_deg: 0.0", "force_n: 350.0", False),
        ("slope_deg: 0.0", "force_n: 351.0", True),
    ],
)
def test_scenario_files_beyond_the_measured_limits_are_refused(
    tmp_path: Path, segment: str, slip: str, refused: bool
) -> None:
    from rstar_exec.errors import InputError

    text = (
        "scenario: t\nlength_m: 5.0\nsurfaces:\n  g:\n    friction: 0.8\n    modes:\n"
        + "".join(f"      {m}: {{cost_factor: 1.0, speed_factor: 1.0}}\n" for m in GRAPH.modes)
        + f"segments:\n  - {{from_m: 0.0, surface: g, {segment}}}\n"
    )
    if slip:
        text += (
            f"slips:\n  - {{kind: pull, at_m: 1.0, {slip}, duration_s: 3.0, progress: "
            "{DRIVE: 0.1, INCHWORM: 0.1, SCULL: 0.1, WALK: 0.1}}\n"
        )
    path = tmp_path / "t.yaml"
    path.write_text(text)
    if not refused:
        load_scenario(path)
        return
    with pytest.raises(InputError) as info:
        load_scenario(path)
    (d,) = info.value.diagnostics
    line = 12 if not slip else 14  # the flow mapping holding the value
    assert (d.rule, d.line) == ("scenario-beyond-capability", line)
    assert "beyond" in d.message and "measured" in d.message


def test_a_patch_slip_is_refused_for_pybullet_only(tmp_path: Path) -> None:
    from rstar_exec.errors import InputError

    path = tmp_path / "patch.yaml"
    path.write_text(
        "scenario: t\nlength_m: 5.0\nsurfaces:\n  g:\n    friction: 0.8\n    modes:\n"
        + "".join(f"      {m}: {{cost_factor: 1.0, speed_factor: 1.0}}\n" for m in GRAPH.modes)
        + "segments:\n  - {from_m: 0.0, surface: g}\n"
        + "slips:\n  - {kind: patch, at_m: 1.0, length_m: 1.0, progress: "
        "{DRIVE: 0.1, INCHWORM: 0.1, SCULL: 0.1, WALK: 0.1}}\n"
    )
    load_scenario(path, "surrogate")
    with pytest.raises(InputError) as info:
        load_scenario(path, "pybullet")
    (d,) = info.value.diagnostics
    assert (d.rule, d.line) == ("scenario-plant-unsupported", 14)
