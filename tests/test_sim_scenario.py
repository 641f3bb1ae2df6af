"""Scenarios: shipped files, figures agreeing with the graph, lookups, located refusals."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.scenario import (
    MODES,
    PatchSlip,
    PullSlip,
    load_scenario,
    nominal_lower_bound,
    shipped_scenarios,
)
from rstar_exec.sim.terrain import resolve

GRAPH = load_graph()
SCEN_DIR = Path(load_scenario.__code__.co_filename).with_name("scenarios")


def test_shipped_scenarios_load_and_default_is_flat() -> None:
    assert {"flat", "slip-rope", "mixed-terrain"} <= set(shipped_scenarios())
    for name in shipped_scenarios():
        assert load_scenario(name).scenario == name
    assert load_scenario(None).scenario == "flat"


def test_firm_ground_costs_equal_the_graph_lower_bounds() -> None:
    # one home per figure: firm ground at factor 1.0 IS the graph's C-bar
    for name in ("flat", "slip-rope", "mixed-terrain"):
        sc = load_scenario(name)
        tables = resolve(sc, GRAPH)
        seg = sc.segment_index(0.0)
        assert sc.segments[seg].surface == "firm"
        for j, mode in enumerate(MODES):
            assert tables.cost_j_per_m[seg, j] == GRAPH.lower_bounds()[mode]
            assert sc.mode_cost_j_per_m(GRAPH, mode, 0.0) == nominal_lower_bound(GRAPH, mode)
    assert [GRAPH.lower_bounds()[m] for m in MODES] == [30.8, 2640.0, 1150.0, 9230.0]


def test_mixed_terrain_lookups_by_hand() -> None:
    sc = load_scenario("mixed-terrain")
    assert [sc.segment_at(x).surface for x in (0.0, 1.99, 2.0, 3.5, 6.0, 7.0, 9.9, 50.0)] == [
        "firm",
        "firm",
        "ice",
        "loose-regolith",
        "rubble",
        "firm-slope",
        "firm",
        "firm",
    ]
    assert sc.surface_at(2.5).friction == 0.1
    # regolith: driving 150 x 30.8 = 4620 J/m is dearer than inch-worming 1.2 x 2640 = 3168 J/m
    assert sc.mode_cost_j_per_m(GRAPH, "DRIVE", 4.0) == pytest.approx(4620.0)
    assert sc.mode_cost_j_per_m(GRAPH, "INCHWORM", 4.0) == pytest.approx(3168.0)
    # 2 degree climb: 1215 N x sin(2 deg) / 0.5 = 84.8 J/m on top of every mode
    assert sc.climb_cost_j_per_m(2.0) == pytest.approx(84.80, abs=0.01)
    assert sc.climb_cost_j_per_m(-2.0) == 0.0


def test_slip_rope_has_pulls_in_newtons_mid_drive() -> None:
    sc = load_scenario("slip-rope")
    pulls = [s for s in sc.slips if isinstance(s, PullSlip)]
    assert 2 <= len(pulls) <= 3 and sc.length_m == 3.0
    assert all(0.5 < p.at_m < 2.5 and p.force_n > 0 and p.duration_s > 0 for p in pulls)
    # driving is dragged back, inch-worming keeps progressing (one wheel pair holds)
    assert all(p.progress["DRIVE"] < 0 < p.progress["INCHWORM"] for p in pulls)
    assert sc.slips_at(0.5) == () and len(sc.slips_at(1.0)) == 1 and len(sc.slips_at(2.0)) == 3


def test_patch_slip_is_active_inside_its_length_only(tmp_path: Path) -> None:
    text = (
        Path(load_scenario.__code__.co_filename).with_name("scenarios") / "flat.yaml"
    ).read_text()
    text += (
        "slips:\n  - {kind: patch, at_m: 1.0, length_m: 0.5, progress: "
        "{DRIVE: 0.2, INCHWORM: 0.9, SCULL: 0.5, WALK: 1.0}}\n"
    )
    p = tmp_path / "patch.yaml"
    p.write_text(text)
    sc = load_scenario(p)
    assert isinstance(sc.slips[0], PatchSlip)
    assert [len(sc.slips_at(x)) for x in (0.99, 1.0, 1.49, 1.5)] == [0, 1, 1, 0]


@given(st.floats(min_value=-5.0, max_value=20.0, allow_nan=False))
def test_segment_at_is_the_last_segment_starting_at_or_before_x(x: float) -> None:
    sc = load_scenario("mixed-terrain")
    seg = sc.segment_at(x)
    i = sc.segments.index(seg)
    assert seg.from_m <= max(x, 0.0)
    if i + 1 < len(sc.segments):
        assert x < sc.segments[i + 1].from_m


BAD = {
    "unknown-surface": (
        "segments:\n  - {from_m: 0.0, surface: mud}\n",
        "scenario-unknown-surface",
        "surface: mud",
    ),
    "not-from-zero": (
        "segments:\n  - {from_m: 0.5, surface: firm}\n",
        "scenario-segments-start",
        "{from_m: 0.5",
    ),
    "unordered": (
        "segments:\n  - {from_m: 0.0, surface: firm}\n  - {from_m: 2.0, surface: firm}"
        "\n  - {from_m: 1.0, surface: firm}\n",
        "scenario-segments-order",
        "{from_m: 1.0",
    ),
    "extra-key": (
        "segments:\n  - {from_m: 0.0, surface: firm, slope: 3}\n",
        "scenario-schema",
        "slope: 3",
    ),
    "negative-force": (
        "segments:\n  - {from_m: 0.0, surface: firm}\nslips:\n  - {kind: pull, "
        "at_m: 1.0, force_n: -5.0, duration_s: 2.0, progress: {DRIVE: 0.1, "
        "INCHWORM: 1.0, SCULL: 1.0, WALK: 1.0}}\n",
        "scenario-schema",
        "- {kind: pull",
    ),
    "slip-missing-mode": (
        "segments:\n  - {from_m: 0.0, surface: firm}\nslips:\n  - {kind: pull, "
        "at_m: 1.0, force_n: 5.0, duration_s: 2.0, progress: {DRIVE: 0.1}}\n",
        "scenario-slip-modes",
        "- {kind: pull",
    ),
    "nan": ("segments:\n  - {from_m: .nan, surface: firm}\n", "yaml-non-finite", "{from_m: .nan"),
}

HEAD = """scenario: bad
length_m: 10.0
surfaces:
  firm:
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
"""


@pytest.mark.parametrize("case", sorted(BAD))
def test_malformed_scenario_is_refused_at_its_line(tmp_path: Path, case: str) -> None:
    body, rule, marker = BAD[case]
    text = HEAD + body
    p = tmp_path / f"{case}.yaml"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_scenario(p)
    diags = info.value.diagnostics
    assert any(d.rule == rule for d in diags), diags
    want_line = next(i for i, line in enumerate(text.splitlines(), 1) if marker in line)
    assert any(d.line == want_line and d.path == str(p) for d in diags if d.rule == rule), diags


def test_missing_mode_figures_are_located(tmp_path: Path) -> None:
    text = HEAD.replace("      WALK: {cost_factor: 1.0, speed_factor: 1.0}\n", "")
    text += "segments:\n  - {from_m: 0.0, surface: firm}\n"
    p = tmp_path / "s.yaml"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_scenario(p)
    (d,) = info.value.diagnostics
    assert d.rule == "scenario-surface-modes" and "WALK" in d.message and d.line == 6


def test_unknown_shipped_name_is_refused() -> None:
    with pytest.raises(InputError) as info:
        load_scenario("moon")
    assert info.value.diagnostics[0].rule == "scenario-unknown"
    assert "flat" in info.value.diagnostics[0].message


TOKENS = [
    "-1",
    "0",
    "1e400",
    ".nan",
    "[]",
    "{}",
    "null",
    "yes",
    "'x'",
    "3.5",
    "2",
    "DRIVE",
    "&a x",
    "*a",
    "!!python/object x",
    "1:30",
    "999999999999999999999",
    "-0.0",
    "firm",
]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["slip-rope", "mixed-terrain", "locked-wheel"]), st.data())
def test_mutated_scenarios_are_refused_cleanly_or_load(tmp_path_factory, name: str, data) -> None:
    lines = (SCEN_DIR / f"{name}.yaml").read_text().splitlines()
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(lines) - 1))
        if ":" in lines[i]:
            lines[i] = f"{lines[i].split(':', 1)[0]}: {data.draw(st.sampled_from(TOKENS))}"
    p = tmp_path_factory.mktemp("s") / "s.yaml"
    p.write_text("\n".join(lines) + "\n")
    try:
        sc = load_scenario(p)
    except InputError as exc:
        assert exc.diagnostics and all(d.line >= 1 for d in exc.diagnostics)
    else:  # whatever loads must be usable by the plants
        resolve(sc, GRAPH)
