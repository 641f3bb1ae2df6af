"""Posture tracking and resource flight rules, with golden figures computed by hand.

The hand computations use ``tests/bad_sequences/graphs/parked.yaml`` (figures written
in this repository's tests, so a recalibrated shipped graph cannot move them):
DRIVE_STEP 0.1 m / 2 s / 1.2 J, INCHWORM_STEP 0.2 m / 6 s / 9 J, UNPARK 10 s / 30 J,
PARK 10 s / 20 J, DRIVE_TO_INCHWORM and back 8 s / 24 J each.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from rstar_exec.dictionary import load_dictionary
from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph import FeasibilityGraph, Posture, Primitive, load_graph
from rstar_exec.sequence import check_document, load_sequence, make_plan, validate
from rstar_exec.yamlio import load_text

PARKED = Path(__file__).parent / "bad_sequences" / "graphs" / "parked.yaml"
HEAD = "sequence: t\nsol: 5\ndictionary: {name: robosimian, version: 1}\n"
GOLDEN = (
    HEAD
    + """commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
  - cmd: TRAVERSE
    args: {distance_m: 0.5, mode: INCHWORM}
  - cmd: GOTO_POSTURE
    args: {posture: PARKED}
  - cmd: WAIT
    args: {duration_s: 100.0}
"""
)


@pytest.fixture(scope="module")
def dictionary():
    # GOTO_POSTURE's enum must hold PARKED for the golden sequence: extend a copy.
    d = load_dictionary()
    goto = d.commands["GOTO_POSTURE"]
    posture = goto.args["posture"].model_copy(
        update={"values": (*goto.args["posture"].values, "PARKED")}
    )
    new_goto = goto.model_copy(update={"args": {"posture": posture}})
    return d.model_copy(update={"commands": {**d.commands, "GOTO_POSTURE": new_goto}})


@pytest.fixture(scope="module")
def parked():
    return load_graph(PARKED)


def _check(text: str, dictionary, graph):
    return check_document(load_text(text, "t.yaml"), dictionary, graph)


def test_golden_estimate(dictionary, parked) -> None:
    result = _check(GOLDEN, dictionary, parked)
    assert result.diagnostics == ()
    plan = result.plan
    # energy: UNPARK 30 + 10 drive steps 12 + D->I 24 + ceil(0.5/0.2)=3 inch steps 27
    #         + I->D 24 + PARK 20 = 137 J
    assert plan.estimated_energy_j == pytest.approx(137.0)
    # time: 10 + 20 + 8 + 18 + 8 + 10 + WAIT 100 = 174 s
    assert plan.estimated_duration_s == pytest.approx(174.0)
    assert plan.start_posture == "PARKED"


@pytest.mark.parametrize(("budget", "ok"), [(137.0, True), (136.9, False)])
def test_energy_budget_edge_and_location(dictionary, parked, budget: float, ok: bool) -> None:
    text = GOLDEN.replace("commands:", f"budgets: {{energy_j: {budget}}}\ncommands:", 1)
    result = _check(text, dictionary, parked)
    assert result.ok is ok
    if not ok:
        (d,) = result.diagnostics
        # 93 J before the GOTO, 137 J after it: first exceeded at the GOTO (line 10)
        assert (d.rule, d.line) == ("energy-budget", 10)
        assert "the sequence's" in d.message and "137 J" in d.message


def test_duration_budget_counts_wait(dictionary, parked) -> None:
    text = GOLDEN.replace("commands:", "budgets: {duration_s: 173.5}\ncommands:", 1)
    (d,) = _check(text, dictionary, parked).diagnostics
    assert (d.rule, d.line) == ("duration-budget", 12)  # the WAIT pushes 74 s to 174 s


def test_default_budget_is_the_dictionarys(dictionary, parked) -> None:
    consts = dictionary.constants.model_copy(update={"sol_energy_budget_j": 100.0})
    small = dictionary.model_copy(update={"constants": consts})
    (d,) = _check(GOLDEN, small, parked).diagnostics
    assert d.rule == "energy-budget" and "dictionary's default" in d.message


def test_start_posture_changes_the_estimate(dictionary, parked) -> None:
    text = GOLDEN.replace("commands:", "start_posture: DRIVE_STANCE\ncommands:", 1)
    plan = _check(text, dictionary, parked).plan
    assert plan.estimated_energy_j == pytest.approx(137.0 - 30.0)  # no UNPARK
    assert plan.start_posture == "DRIVE_STANCE"


def test_shipped_graph_figures_come_from_the_graph() -> None:
    # One home for the nominal figures: the estimate equals the graph's own numbers.
    d, g = load_dictionary(), load_graph()
    text = (
        HEAD + "commands:\n  - {cmd: TRAVERSE, args: {distance_m: 3.0, mode: WALK}}\n"
        "  - {cmd: IMU_CALIBRATE, args: {duration_s: 60.0}}\n"
    )
    plan = _check(text, d, g).plan
    walk = g.mobility_primitive("WALK")
    steps = round(3.0 / walk.distance_m)
    to_walk = g.path_to_mode(g.safe_posture, "WALK")
    back = g.shortest_path(g.mode_posture("WALK"), "STOWED")  # IMU_CALIBRATE needs STOWED
    assert plan.estimated_energy_j == pytest.approx(
        to_walk.energy_j + steps * walk.energy_j + back.energy_j
    )
    assert plan.estimated_duration_s == pytest.approx(
        to_walk.duration_s + steps * walk.duration_s + back.duration_s + 60.0
    )


def test_precondition_already_met_costs_nothing() -> None:
    d, g = load_dictionary(), load_graph()
    text = HEAD + "commands:\n  - {cmd: IMU_CALIBRATE, args: {duration_s: 60.0}}\n"
    plan = _check(text, d, g).plan
    assert (plan.estimated_energy_j, plan.estimated_duration_s) == (0.0, 60.0)


def test_posture_is_tracked_through_the_sequence(dictionary, parked) -> None:
    # WALK_STANCE is unknown to the parked graph: the GOTO fails, the robot stays put,
    # and the next command is checked from where it really is (no cascade).
    text = (
        HEAD
        + """commands:
  - {cmd: GOTO_POSTURE, args: {posture: INCHWORM_STANCE}}
  - {cmd: GOTO_POSTURE, args: {posture: WALK_STANCE}}
  - {cmd: TRAVERSE, args: {distance_m: 0.2, mode: WALK}}
  - {cmd: TRAVERSE, args: {distance_m: 0.2, mode: INCHWORM}}
  - {cmd: IMU_CALIBRATE, args: {duration_s: 5.0}}
"""
    )
    diags = _check(text, dictionary, parked).diagnostics
    assert [(x.rule, x.line) for x in diags] == [
        ("posture-unreachable", 6),
        ("mode-unreachable", 7),
        ("precondition-unreachable", 9),
    ]
    assert "WALK_STANCE is not a posture of the graph" in diags[0].message


def _one_way_graph() -> FeasibilityGraph:
    # Built directly, skipping load_graph's rule that every posture returns to safe: the
    # checker must still refuse to end a sequence in a posture with no way back.
    z = (0.0,) * 32
    postures = [
        Posture(name="STOWED", safe=True, joints=z),
        Posture(name="DRIVE_STANCE", mode="DRIVE", joints=z),
        Posture(name="LEDGE", joints=z),
    ]
    prims = [
        Primitive(
            name="DRIVE_STEP",
            kind="mobility",
            mode="DRIVE",
            from_posture="DRIVE_STANCE",
            to_posture="DRIVE_STANCE",
            distance_m=0.1,
            duration_s=2.0,
            energy_j=1.2,
            lower_bound_j_per_m=12.0,
        ),
        Primitive(
            name="UP",
            kind="transition",
            from_posture="STOWED",
            to_posture="DRIVE_STANCE",
            duration_s=1.0,
            energy_j=1.0,
        ),
        Primitive(
            name="DOWN",
            kind="transition",
            from_posture="DRIVE_STANCE",
            to_posture="STOWED",
            duration_s=1.0,
            energy_j=1.0,
        ),
        Primitive(
            name="JUMP",
            kind="transition",
            from_posture="DRIVE_STANCE",
            to_posture="LEDGE",
            duration_s=1.0,
            energy_j=1.0,
        ),
    ]
    return FeasibilityGraph("oneway", 1, ("DRIVE",), postures, prims)


def test_unsafe_end() -> None:
    d = load_dictionary()
    goto = d.commands["GOTO_POSTURE"]
    arg = goto.args["posture"].model_copy(update={"values": ("STOWED", "DRIVE_STANCE", "LEDGE")})
    d = d.model_copy(
        update={
            "commands": {
                **d.commands,
                "GOTO_POSTURE": goto.model_copy(update={"args": {"posture": arg}}),
            }
        }
    )
    text = (
        HEAD + "commands:\n  - {cmd: TRAVERSE, args: {distance_m: 1.0, mode: DRIVE}}\n"
        "  - {cmd: GOTO_POSTURE, args: {posture: LEDGE}}\n"
    )
    (diag,) = _check(text, d, _one_way_graph()).diagnostics
    assert (diag.rule, diag.line) == ("unsafe-end", 6)
    text_ok = text + "  - {cmd: DOWNLINK}\n"
    assert _check(text_ok, d, _one_way_graph()).diagnostics[0].line == 7  # at the last one


def test_plan_is_frozen_and_typed(tmp_path: Path) -> None:
    d, g = load_dictionary(), load_graph()
    path = tmp_path / "p.yaml"
    path.write_text(
        HEAD
        + """budgets: {energy_j: 50000.0}
commands:
  - cmd: DOWNLINK
  - cmd: RSTAR_SET_PARAMS
    args: {lambda: 2.5}
  - cmd: RSTAR_RESET_BOUNDS
    ack_hazard: "bounds from sol 4 were on ice"
  - cmd: TRAVERSE
    args: {distance_m: 2, mode: SCULL}
"""
    )
    seq = load_sequence(path, d)
    assert validate(seq, d, g) == []
    plan = make_plan(seq, d, g)
    assert (plan.sequence, plan.sol, plan.source) == ("t", 5, str(path))
    assert (plan.dictionary_name, plan.dictionary_version, plan.dictionary_sha256) == (
        "robosimian",
        1,
        d.sha256,
    )
    assert (plan.energy_budget_j, plan.duration_budget_s) == (
        50000.0,
        d.constants.sol_duration_budget_s,
    )
    c = plan.commands
    assert [x.name for x in c] == ["DOWNLINK", "RSTAR_SET_PARAMS", "RSTAR_RESET_BOUNDS", "TRAVERSE"]
    assert [x.line for x in c] == [6, 7, 9, 11]
    assert dict(c[0].args) == {"product": "SUMMARY", "priority": 5, "label": ""}
    assert dict(c[1].args) == {"alpha": None, "delta": None, "lambda": 2.5, "rho": None}
    assert c[2].ack_hazard == "bounds from sol 4 were on ice"
    assert c[3].args["distance_m"] == 2 and c[3].opcode == 0x0101
    assert type(c[3].args["distance_m"]) is float  # typed: an int written for a float
    assert c[3].category == "mobility"
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.sol = 6  # type: ignore[misc]
    with pytest.raises(TypeError):
        c[3].args["distance_m"] = 50.0  # type: ignore[index]
    assert plan.to_dict()["commands"][3] == {
        "index": 3,
        "line": 11,
        "cmd": "TRAVERSE",
        "args": {"distance_m": 2.0, "mode": "SCULL"},
    }


def test_make_plan_refuses_an_invalid_sequence(tmp_path: Path) -> None:
    d, g = load_dictionary(), load_graph()
    path = tmp_path / "p.yaml"
    path.write_text(HEAD + "commands:\n  - cmd: RSTAR_RESET_BOUNDS\n")
    seq = load_sequence(path, d)
    with pytest.raises(InputError) as exc:
        make_plan(seq, d, g)
    assert [x.rule for x in exc.value.diagnostics] == ["hazard-unacknowledged"]


def test_load_sequence_raises_every_type_problem(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(HEAD + "commands:\n  - {cmd: WAIT}\n  - {cmd: TRAVERS}\n")
    with pytest.raises(InputError) as exc:
        load_sequence(path, load_dictionary())
    assert [x.rule for x in exc.value.diagnostics] == ["missing-argument", "unknown-command"]


def test_graph_rules_skipped_when_commands_failed(dictionary, parked) -> None:
    # a broken entry would make the walk's figures wrong: only the type error is reported
    text = (
        GOLDEN.replace("commands:", "budgets: {energy_j: 1.0}\ncommands:", 1)
        + "  - {cmd: WAIT, args: {duration_s: -1.0}}\n"
    )
    assert [x.rule for x in _check(text, dictionary, parked).diagnostics] == ["out-of-range"]


def test_custom_dictionary_reusing_a_mnemonic_does_not_crash() -> None:
    # a dictionary whose WAIT takes 'seconds' instead of 'duration_s': no walk effect, no KeyError
    from rstar_exec.dictionary import DEFAULT_DICTIONARY_PATH, load_dictionary_text

    text = DEFAULT_DICTIONARY_PATH.read_text().replace(
        "      duration_s: {type: float, min: 0.0, max: 86400.0, units: s}",
        "      seconds: {type: float, min: 0.0, max: 86400.0, units: s}",
        1,
    )
    d = load_dictionary_text(text)
    plan = _check(HEAD + "commands:\n  - {cmd: WAIT, args: {seconds: 5.0}}\n", d, load_graph()).plan
    assert plan is not None and plan.estimated_duration_s == 0.0
