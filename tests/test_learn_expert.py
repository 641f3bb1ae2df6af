"""The expert: hand-built profiles, the table's verdicts, shipped plans, its sequence."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.learn.expert import (
    _merge_short_runs,
    load_expert_config,
    most_capable,
    plan_course,
    trusted,
    window_figures,
)
from rstar_exec.sim.capability import AxisFigure, Cell, load_default, obstacles
from rstar_exec.sim.scenario import TEST_OBSTACLES, TRAINING_OBSTACLES, load_scenario

RSTAR = [str(Path(sys.executable).with_name("rstar"))]
CFG = load_expert_config()
GRAPH = load_graph()
TABLE = load_default()
SHIPPED = TRAINING_OBSTACLES + tuple(sorted(TEST_OBSTACLES))


def _profiles(h):
    return (h, np.zeros_like(h), h)


def test_a_riser_is_a_rise_and_a_ditch_a_drop():
    x = np.arange(0.0, 3.0, 0.04)
    step = np.where(x >= 1.5, 0.144, 0.0)
    f = window_figures(x, _profiles(step), 0.0, 3.0, CFG)
    assert f.rise_m == pytest.approx(0.144) and f.drop_m == 0.0
    # over the 1.2 m wheelbase run the riser is atan(0.144 / 1.2)
    assert f.slope_deg == pytest.approx(math.degrees(math.atan(0.144 / 1.2)), abs=0.5)
    ditch = np.where((x >= 1.0) & (x < 1.4), -0.2, 0.0)
    g = window_figures(x, _profiles(ditch), 0.0, 3.0, CFG)
    assert g.drop_m == pytest.approx(0.2) and g.rise_m == pytest.approx(0.2)


def test_a_ramp_is_a_slope_not_a_step_and_a_cross_slope_is_cross():
    x = np.arange(0.0, 4.0, 0.04)
    ramp = np.clip((x - 1.0) * math.tan(math.radians(10)), 0, None)
    f = window_figures(x, _profiles(ramp), 0.0, 4.0, CFG)
    assert f.slope_deg == pytest.approx(10.0, abs=0.3)
    assert f.rise_m < 0.04  # 0.15 m of a 10 deg ramp rises 0.026 m
    right, left = np.zeros_like(x), np.full_like(x, 0.2)
    g = window_figures(x, (right, np.zeros_like(x), left), 0.0, 4.0, CFG)
    assert g.cross_deg == pytest.approx(math.degrees(math.atan(0.2 / 1.06)))


def _fig(*cells):
    return AxisFigure(cells=tuple(Cell(size=z, outcome=o) for z, o in cells))


def test_trusted_up_to_what_was_seen_over_and_a_margin_below_the_first_failure():
    # golden: over to 0.2, failing at 0.22 -> trusted to 0.8 x 0.22 = 0.176 only
    f = _fig((0.1, "over"), (0.2, "over"), (0.22, "stuck"))
    assert trusted(f, 0.17, 0.8) and not trusted(f, 0.18, 0.8)
    # over to 0.1, failing at 0.2: 0.8 x 0.2 = 0.16 > 0.1, so what was seen over binds
    g = _fig((0.1, "over"), (0.2, "fall"))
    assert trusted(g, 0.1, 0.8) and not trusted(g, 0.11, 0.8)
    # over at every measured size: trusted to the largest measured, never beyond
    h = _fig((3.0, "over"), (6.0, "over"))
    assert trusted(h, 6.0, 0.8) and not trusted(h, 6.5, 0.8)
    # never over, or never measured: not trusted; no obstacle (size 0): trusted
    assert not trusted(_fig((0.08, "stuck")), 0.05, 0.8)
    assert not trusted(AxisFigure(cells=()), 0.05, 0.8)
    assert trusted(_fig((0.08, "stuck")), 0.0, 0.8)


_OUTCOME = st.sampled_from(["over", "over", "stuck", "fall", "joint-tracking"])


@given(
    # a table's sizes along an axis are distinct (the sweep measures each once)
    st.lists(
        st.tuples(st.floats(0.01, 1.0), _OUTCOME), min_size=1, max_size=6, unique_by=lambda t: t[0]
    ),
    st.floats(0.0, 1.2),
    st.floats(0.0, 1.2),
    st.floats(0.1, 1.0),
)
def test_trust_is_monotone_and_never_beyond_what_was_seen(cells, s1, s2, margin):
    f = _fig(*sorted(cells))
    lo, hi = sorted((s1, s2))
    if trusted(f, hi, margin):
        assert trusted(f, lo, margin)
    if hi > 1e-9 and trusted(f, hi, margin):
        assert f.max_over is not None and hi <= f.max_over + 1e-9
        # and a margin below every failure above what was seen over
        assert all(
            hi <= margin * c.size + 1e-9 for c in f.cells if c.outcome != "over" and c.size > hi
        )


def _verdict_over(mode, o):
    return TABLE.verdict(mode, o.axis, o.size) is None


@pytest.mark.parametrize("name", SHIPPED)
def test_the_expert_is_consistent_with_the_capability_table(name):
    """Every mode he permits, the table measured over everything in view, with his margin."""
    sc = load_scenario(name)
    plan = plan_course(sc, GRAPH)
    obs = obstacles(sc.terrain, CFG.track_half_m)
    for p in plan.pieces:
        lo, hi = p.start_m - CFG.wheelbase_half_m, p.end_m + CFG.wheelbase_half_m + CFG.lookahead_m
        seen = [o for o in obs if o.near_m <= hi and o.far_m >= lo]
        for m in GRAPH.modes:
            ok = all(trusted(TABLE.figure(m, o.axis), o.size, CFG.margin) for o in seen)
            assert (m in p.permitted) == ok, (name, p.start_m, m)
            if m in p.permitted:
                assert all(_verdict_over(m, o) for o in seen), (name, p.start_m, m)
        if p.permitted:
            assert p.mode in p.permitted
            assert not plan.dangerous(p.start_m, p.mode)


@pytest.mark.parametrize("name", SHIPPED)
def test_where_the_table_lets_a_mode_over_the_expert_picks_one_that_gets_over(name):
    sc = load_scenario(name)
    obs = obstacles(sc.terrain, CFG.track_half_m)
    able = [m for m in GRAPH.modes if all(_verdict_over(m, o) for o in obs)]
    plan = plan_course(sc, GRAPH)
    if able:
        assert plan.impassable_from() is None, name
        chosen = {p.mode for p in plan.pieces}
        for p in plan.pieces:
            lo = p.start_m - CFG.wheelbase_half_m
            hi = p.end_m + CFG.wheelbase_half_m + CFG.lookahead_m
            seen = [o for o in obs if o.near_m <= hi and o.far_m >= lo]
            assert all(_verdict_over(p.mode, o) for o in seen), (name, p.start_m, p.mode)
        assert chosen & set(able) or not obs
    else:
        assert plan.impassable_from() is not None, name


def test_the_shipped_plans_today():
    """Golden, against the sweep of 2026-12-15 (docs/terrain.md, the shipped obstacles).

    The pallet over by INCHWORM (measured over, 13,668 J), the shoal by DRIVE (422 J), the
    rock field by INCHWORM (22,306 J); no mode over the other test obstacles (2026-12-22).
    """
    pallet = plan_course(load_scenario("train-pallet"), GRAPH)
    assert pallet.impassable_from() is None
    # the pallet (1.5-2.7 m, under the left track) is in view of a body at 0.4-3.4 m:
    # the front wheels (0.6 m) plus the look-ahead (0.4 m), and the rear wheels (0.6 m)
    modes = [(p.start_m, p.mode) for p in pallet.pieces]
    assert all(m == "INCHWORM" for x, m in modes if 0.4 - 1e-9 <= x < 3.4 - 1e-9)
    assert all(m == "DRIVE" for x, m in modes if x < 0.4 - 1e-9 or x >= 3.4 - 1e-9)
    assert pallet.dangerous(2.0, "DRIVE") and pallet.dangerous(2.0, "SCULL")
    assert pallet.dangerous(2.0, "WALK")  # the walk faulted on the 0.144 m track-box cell
    shoal = plan_course(load_scenario("train-shoal"), GRAPH)
    assert {p.mode for p in shoal.pieces} == {"DRIVE"} and shoal.impassable_from() is None
    rocks = plan_course(load_scenario("test-rock-field"), GRAPH)
    assert rocks.impassable_from() is None and rocks.mode_at(2.5) == "INCHWORM"
    for name in ("test-ditch", "test-logs", "test-parallel-logs", "test-mound-side-slope"):
        assert plan_course(load_scenario(name), GRAPH).impassable_from() is not None, name
    assert most_capable(tuple(GRAPH.modes), TABLE) == "INCHWORM"


def test_the_expert_reads_the_table_not_a_copy_of_it(tmp_path):
    """One home: the expert's plan follows the table he is given.

    Where INCHWORM never gets over a box under one track and WALK does (over at 0.144 m,
    failing at 0.25 m: 0.144 <= 0.8 x 0.25), WALK takes the pallet; where WALK's box is
    stuck too, nothing does.
    """
    inch = dict(TABLE.INCHWORM)
    inch["track-box"] = _fig((0.144, "stuck"), (0.25, "stuck"))
    walk1 = dict(TABLE.WALK)
    walk1["track-box"] = _fig((0.144, "over"), (0.25, "implausible-motion"))
    t1 = TABLE.model_copy(update={"INCHWORM": inch, "WALK": walk1})
    p1 = plan_course(load_scenario("train-pallet"), GRAPH, table=t1)
    assert p1.mode_at(2.0) == "WALK"
    walk = dict(TABLE.WALK)
    walk["track-box"] = _fig((0.144, "stuck"))
    t2 = t1.model_copy(update={"WALK": walk})
    p2 = plan_course(load_scenario("train-pallet"), GRAPH, table=t2)
    assert p2.impassable_from() == pytest.approx(0.4)


def test_short_runs_merge_into_the_mode_before_when_it_is_permitted():
    allp = ("DRIVE", "WALK")
    modes = ["DRIVE", "DRIVE", "WALK", "DRIVE", "DRIVE"]
    assert _merge_short_runs(modes, [allp] * 5, 3) == ["DRIVE"] * 5
    only = [allp, allp, ("WALK",), allp, allp]
    assert _merge_short_runs(modes, only, 3)[2] == "WALK"


def test_manual_sequence_is_accepted_by_rstar_validate(tmp_path):
    out = tmp_path / "manual-shoal.yaml"
    cmd = [*RSTAR, "learn", "manual-sequence", "train-shoal"]
    r = subprocess.run([*cmd, "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "train-shoal: DRIVE 0.0-4.6 m" in r.stdout
    text = out.read_text()
    assert text.count("cmd: SET_DISTANCE_GOAL") == 1 and "distance_m: 4.6}" in text
    v = subprocess.run(
        [*RSTAR, "validate", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert v.returncode == 0, v.stdout + v.stderr
    again = subprocess.run([*cmd, "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert again.returncode == 1 and "exists" in again.stderr


def test_manual_sequence_stops_before_impassable_ground(tmp_path):
    out = tmp_path / "manual-logs.yaml"
    r = subprocess.run(
        [*RSTAR, "learn", "manual-sequence", "test-logs"] + ["--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    # the 0.1 m log is walked (the table's WALK log cell is over since the borne-square
    # footholds); the 0.18 m one, seen from 1.4 m, no mode gets over
    assert "DRIVE 0.0-0.4 m, WALK 0.4-1.4 m" in r.stdout
    assert "impassable from 1.40 m" in r.stdout
    text = out.read_text()
    assert text.count("cmd: SET_DISTANCE_GOAL") == 2
    assert "{mode: DRIVE, distance_m: 0.4}" in text and "{mode: WALK, distance_m: 1.0}" in text
    v = subprocess.run([*RSTAR, "validate", str(out)], capture_output=True, timeout=120)
    assert v.returncode == 0


def test_a_bad_rules_file_is_located(tmp_path):
    bad = tmp_path / "expert.yaml"
    bad.write_text("expert:\n  version: 1\n  margin: 2.0\n")
    from rstar_exec.errors import InputError

    with pytest.raises(InputError) as exc:
        load_expert_config(bad)
    text = "\n".join(d.format() for d in exc.value.diagnostics)
    assert str(bad) in text and "margin" in text
