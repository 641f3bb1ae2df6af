"""The capability table, the obstacles it judges, and the surrogate on shaped terrain."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from rstar_exec.errors import InputError
from rstar_exec.executive.faults import check_outcome
from rstar_exec.executive.traverse import traverse
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.capability import (
    AXES,
    TRAVERSE_RULE,
    AxisFigure,
    Cell,
    footprint,
    load_capability,
    obstacles,
)
from rstar_exec.sim.plant import Outcome
from rstar_exec.sim.scenario import MODES, SCENARIO_DIR, load_scenario
from rstar_exec.sim.surrogate import BatchSurrogate, SurrogatePlant
from rstar_exec.sim.terrain import FAULT_CODES

GRAPH = load_graph()


def _table_text(overrides: dict[tuple[str, str], str] | None = None) -> str:
    """A table where every mode gets over everything up to 100, with some cells replaced."""
    lines = ["source: test"]
    for m in MODES:
        lines.append(f"{m}:")
        for a in AXES:
            cells = (overrides or {}).get((m, a), "[{size: 100.0, outcome: over}]")
            lines.append(f"  {a}: {{cells: {cells}}}")
    return "\n".join(lines) + "\n"


def _table(tmp_path: Path, overrides=None):
    p = tmp_path / "cap.yaml"
    p.write_text(_table_text(overrides), encoding="utf-8")
    return load_capability(p)


def _scenario(tmp_path: Path, features: list[dict], name: str = "probe") -> object:
    base = yaml.safe_load((SCENARIO_DIR / "train-pallet.yaml").read_text(encoding="utf-8"))
    base["scenario"] = name
    base["terrain"] = {"x_max_m": 6.0, "features": features}
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(base), encoding="utf-8")
    return load_scenario(p)


# -- the verdict rule ------------------------------------------------------------------------


def test_verdict_golden_cases():
    fig = AxisFigure(
        cells=(
            Cell(size=0.1, outcome="over"),
            Cell(size=0.2, outcome="over"),
            Cell(size=0.3, outcome="stuck"),
            Cell(size=0.4, outcome="over"),  # a later over does not lift the limit
            Cell(size=0.6, outcome="fall"),
        )
    )
    assert fig.max_over == 0.2
    assert fig.verdict(0.05) is None and fig.verdict(0.2) is None
    assert fig.verdict(0.25) == "stuck"  # the next measured failure
    assert fig.verdict(0.35) == "fall"
    assert fig.verdict(0.9) == "fall"  # beyond the range: the largest failure
    assert AxisFigure(cells=(Cell(size=0.1, outcome="over"),)).verdict(0.2) == "stuck"
    assert AxisFigure(cells=(Cell(size=0.1, outcome="tip-over"),)).verdict(0.01) == "tip-over"
    assert AxisFigure(cells=()).verdict(5.0) is None  # not measured: no capability figure


def test_the_spatial_rule():
    foot = footprint(GRAPH, "DRIVE")  # RoboSimian's footprint: wheelbase 0.926, track 1.486
    assert foot.rear_m == pytest.approx(0.463, abs=1e-3)
    assert foot.front_m == pytest.approx(0.463 + 0.12, abs=1e-3)  # + the wheel radius
    assert foot.track_half_m == pytest.approx(0.743, abs=1e-3)
    assert TRAVERSE_RULE.goal_m(2.0, foot) == pytest.approx(2.0 + 0.463 + 0.05, abs=1e-3)
    assert TRAVERSE_RULE.budget(1.0, 0.1) == 30 + 3
    assert TRAVERSE_RULE.stalled([0.1, 0.01, 0.005, 0.01], 0.1)
    assert not TRAVERSE_RULE.stalled([0.01, 0.01], 0.1)  # window not full
    assert not TRAVERSE_RULE.stalled([0.01, 0.01, 0.02], 0.1)


# -- the obstacles of the shipped terrains ------------------------------------------------


def test_shipped_obstacles_golden():
    (pallet,) = obstacles(load_scenario("train-pallet").terrain)
    assert (pallet.axis, pallet.size, pallet.near_m, pallet.far_m) == ("track-box", 0.144, 1.5, 2.7)
    stairs = obstacles(load_scenario("train-pallet-stairs").terrain)
    assert [(o.axis, round(o.size, 3)) for o in stairs] == [
        ("step-up", 0.144),
        ("step-up", 0.144),
        ("step-up", 0.144),
        ("step-down", 0.432),  # three stacked boxes end in one 0.432 m drop at 3.9 m
    ]
    mound = [o for o in obstacles(load_scenario("test-mound-side-slope").terrain)]
    flank = math.degrees(math.atan(math.pi * 0.25 / (2 * 0.9)))
    assert [(o.axis, round(o.size, 4)) for o in mound] == [
        ("side-slope", 12.0),
        ("ramp", round(flank, 4)),
    ]
    assert [o.size for o in obstacles(load_scenario("test-logs").terrain)] == [0.10, 0.18, 0.12]


def test_a_log_between_the_tracks_is_no_obstacle(tmp_path):
    sc = _scenario(tmp_path, [{"kind": "log", "at_m": 2.0, "diameter_m": 0.2, "length_m": 0.6}])
    assert obstacles(sc.terrain) == ()


# -- the file door ---------------------------------------------------------------------------


def test_the_shipped_table_loads():
    table = load_capability()
    for m in MODES:
        for a in AXES:
            cells = table.figure(m, a).cells
            assert [c.size for c in cells] == sorted(c.size for c in cells)
    assert table.figure("DRIVE", "step-up").cells  # the drive's row is measured


@pytest.mark.parametrize(
    ("text", "where"),
    [
        (_table_text().replace("  ramp:", "  rampe:", 1), ":"),
        (_table_text().replace("outcome: over", "outcome: flying", 1), ":"),
        (_table_text().replace("size: 100.0", "size: -1.0", 1), ":"),
        ("\n".join(ln for ln in _table_text().splitlines() if "ditch" not in ln) + "\n", ":"),
    ],
    ids=["unknown-axis", "unknown-outcome", "negative-size", "missing-axis"],
)
def test_a_bad_table_is_refused_located(tmp_path, text, where):
    p = tmp_path / "cap.yaml"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_capability(p)
    msg = str(exc.value)
    assert "capability-schema" in msg and str(p) + where in msg


# -- the surrogate follows ------------------------------------------------------------------


def _run(plant, mode: str, n: int) -> list[Outcome]:
    prim = GRAPH.mobility_primitive(mode)
    return [plant.execute(prim) for _ in range(n)]


def test_stuck_stops_where_the_front_wheels_meet_the_step(tmp_path):
    table = _table(tmp_path, {("DRIVE", "step-up"): "[{size: 0.1, outcome: stuck}]"})
    sc = _scenario(tmp_path, [{"kind": "step", "at_m": 2.0, "height_m": 0.3}])
    plant = SurrogatePlant(
        sc, GRAPH, np.random.default_rng(0), posture="DRIVE_STANCE", capability=table
    )
    outs = _run(plant, "DRIVE", 20)
    contact = 2.0 - footprint(GRAPH, "DRIVE").front_m
    faults = [o.fault for o in outs]
    first = faults.index("stuck")
    assert all(f is None for f in faults[:first]) and set(faults[first:]) == {"stuck"}
    assert plant.position_m == pytest.approx(contact, abs=1e-12)
    assert all(o.telemetry["true_distance_m"] == 0.0 for o in outs[first:])
    fault = check_outcome(outs[first], "DRIVE_STEP")
    assert fault is not None and fault.kind == "stuck"  # as the executive names PyBullet's
    # another mode gets over it: normal progress
    walk = SurrogatePlant(
        sc, GRAPH, np.random.default_rng(0), posture="WALK_STANCE", capability=table
    )
    assert all(o.fault is None for o in _run(walk, "WALK", 40))
    assert walk.position_m == pytest.approx(40 * 0.1)


def test_a_fault_outcome_comes_on_the_step_that_meets_it(tmp_path):
    table = _table(tmp_path, {("DRIVE", "ditch"): "[{size: 0.1, outcome: fall}]"})
    sc = _scenario(tmp_path, [{"kind": "ditch", "at_m": 2.0, "width_m": 0.4, "depth_m": 0.2}])
    plant = SurrogatePlant(
        sc, GRAPH, np.random.default_rng(0), posture="DRIVE_STANCE", capability=table
    )
    res = traverse(plant, GRAPH.mobility_primitive("DRIVE"), 3.5)
    assert (res.outcome, res.code) == ("faulted", "fall")
    contact = 2.0 - footprint(GRAPH, "DRIVE").front_m
    assert contact < res.reached_m <= contact + 0.1 + 1e-9


def test_off_map_is_an_outcome_the_surrogate_reports_as_the_guard_does(tmp_path):
    # the walk slides across a 20° side slope to the map's edge (the 2026-12-22 sweep):
    # the table takes the guard's off-map like any fault, and the surrogate raises it
    cells = "[{size: 5.0, outcome: over}, {size: 10.0, outcome: off-map}]"
    table = _table(tmp_path, {("DRIVE", "side-slope"): cells})
    assert table.verdict("DRIVE", "side-slope", 5.0) is None
    assert table.verdict("DRIVE", "side-slope", 15.0) == "off-map"
    sc = _scenario(
        tmp_path, [{"kind": "side-slope", "at_m": 2.0, "length_m": 1.0, "angle_deg": 15.0}]
    )
    plant = SurrogatePlant(
        sc, GRAPH, np.random.default_rng(0), posture="DRIVE_STANCE", capability=table
    )
    res = traverse(plant, GRAPH.mobility_primitive("DRIVE"), 4.0)
    assert (res.outcome, res.code) == ("faulted", "off-map")


def _drive_energies(sc, table, n: int = 40) -> list[float]:
    plant = SurrogatePlant(
        sc, GRAPH, np.random.default_rng(0), posture="DRIVE_STANCE", capability=table
    )
    return [o.energy_j for o in _run(plant, "DRIVE", n)]


def test_climb_energy_is_weight_times_rise_over_efficiency(tmp_path):
    table = _table(tmp_path)

    def ramp(angle: float, name: str):
        feature = {"kind": "ramp", "at_m": 1.0, "length_m": 2.0, "angle_deg": angle}
        return _scenario(tmp_path, [feature], name=name)

    # a box between the tracks: terrain, but nothing under the wheels
    box = {"kind": "box", "at_m": 5.0, "width_m": 0.2, "length_m": 0.2, "height_m": 0.1}
    e_flat = _drive_energies(_scenario(tmp_path, [box], name="nearly-flat"), table)
    e_up = _drive_energies(ramp(10.0, "up"), table)
    e_down = _drive_energies(ramp(-10.0, "down"), table)
    n = 16  # 1.6 m of driving: the rear wheels are on the ramp from x = 1.56 m
    window = slice(n, n + 5)  # 0.5 m with all four wheels on the ramp
    extra = sum(e_up[window]) - sum(e_flat[window])
    w = 1215.0 / 0.5  # the robot's weight over the climb efficiency (scenario defaults)
    rise = 0.5 * math.tan(math.radians(10))  # the map's heights rise by tan per metre of x
    assert extra == pytest.approx(w * rise, rel=0.03)
    assert e_down == e_flat  # a descent costs nothing (no regeneration)
    assert sum(e_flat[:n]) == pytest.approx(n * e_flat[0])  # no climb on the flat


@pytest.mark.parametrize("name", ["train-shoal", "test-ditch", "train-pallet-stairs"])
def test_batch_equals_scalar_on_terrain(tmp_path, name):
    table = _table(
        tmp_path,
        {
            ("DRIVE", "ditch"): "[{size: 0.1, outcome: fall}]",
            ("INCHWORM", "step-up"): "[{size: 0.1, outcome: stuck}]",
            ("SCULL", "ramp"): "[{size: 5.0, outcome: stuck}]",
        },
    )
    sc = load_scenario(name)
    n, steps = 4, 45
    mode = np.array([0, 1, 2, 3])
    batch = BatchSurrogate(
        sc, GRAPH, [np.random.default_rng(i) for i in range(n)], capability=table
    )
    scalars = [
        SurrogatePlant(
            sc, GRAPH, np.random.default_rng(i), posture=GRAPH.mode_posture(m), capability=table
        )
        for i, m in enumerate(MODES)
    ]
    active = np.ones(n, dtype=bool)
    for _ in range(steps):
        out = batch.mobility(mode, active)
        for i, p in enumerate(scalars):
            if not active[i]:
                continue
            o = p.execute(GRAPH.mobility_primitive(MODES[i]))
            assert o.distance_m == out.distance_m[i] and o.energy_j == out.energy_j[i]
            assert o.fault == FAULT_CODES[out.fault[i]]
        active &= out.fault == 0
    assert np.array_equal(batch.position_m, [p.position_m for p in scalars])
