"""The executive's functional core: decisions, fault rules, closed dispatch, declared events."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from rstar_exec.dictionary import load_dictionary
from rstar_exec.executive import decisions as dec
from rstar_exec.executive import faults as fl
from rstar_exec.executive.eventlog import Event, render
from rstar_exec.executive.handlers import HANDLERS
from rstar_exec.executive.telemetry import columns
from rstar_exec.sim.plant import Outcome

PKG = Path(dec.__file__).parent
DICT = load_dictionary()
MODES = ("DRIVE", "INCHWORM", "SCULL", "WALK")


# -- closed dispatch and declared events ---------------------------------------------------
def test_handler_tables_equal_the_dictionary() -> None:
    by_category: dict[str, set[str]] = {}
    for name, cmd in DICT.commands.items():
        by_category.setdefault(cmd.category, set()).add(name)
    assert set(HANDLERS) == set(by_category)
    for category, table in HANDLERS.items():
        assert set(table) == by_category[category], category


def test_every_event_member_is_declared() -> None:
    assert {e.value for e in Event} <= set(DICT.events)


def _emitted_names() -> set[str]:
    """Every ``Event.X`` the executive's code mentions, and every emit's first argument."""
    found: set[str] = set()
    for path in PKG.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id == "Event"
            ):
                found.add(node.attr)
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr in ("emit", "Emit")
                and node.args
            ):
                first = node.args[0]
                # The first argument is always an Event member, never a string from data.
                assert isinstance(first, ast.Attribute) or (
                    isinstance(first, ast.Name) and first.id in ("event",)
                ), f"{path.name}:{node.lineno}: emit with a non-Event first argument"
    return found


def test_code_emits_only_declared_events() -> None:
    emitted = _emitted_names()
    assert emitted, "the scan found nothing: it is broken"
    assert emitted <= set(DICT.events), emitted - set(DICT.events)
    assert emitted <= {e.value for e in Event}


def test_telemetry_columns_are_declared_channels() -> None:
    header = columns(MODES, DICT.telemetry)
    bookkeeping = {"sol", "command", "attempt", "step", "primitive", "kind"}
    assert set(header) - bookkeeping == set(DICT.telemetry)


def test_render_fills_plain_fields_only() -> None:
    assert render(
        "mode {mode} at {distance_m:.3f} m", {"mode": "DRIVE", "distance_m": 1.23456}
    ) == ("mode DRIVE at 1.235 m")
    assert render("{missing} {x.__class__}", {"x": 1}) == "{missing} {x.__class__}"


# -- decisions ------------------------------------------------------------------------------
def test_unit_cost_golden() -> None:
    assert dec.unit_cost(1.2, 0.1, 0.005) == pytest.approx(12.0)
    assert dec.unit_cost(1.2, 0.0, 0.005) == pytest.approx(240.0)  # no progress: ξ_min
    assert dec.unit_cost(1.2, -0.05, 0.005) == pytest.approx(240.0)  # dragged back: ξ_min


@given(st.floats(0, 1e4), st.floats(-10, 10), st.floats(1e-4, 1))
def test_unit_cost_is_finite_and_nonnegative(energy: float, xi: float, xi_min: float) -> None:
    c = dec.unit_cost(energy, xi, xi_min)
    assert math.isfinite(c) and c >= 0.0
    assert c <= energy / xi_min + 1e-9


def _view(action: str, q: dict[str, float], lb: dict[str, float]) -> dec.PolicyView:
    return dec.PolicyView(action, q, lb)


LB = {"DRIVE": 12.0, "INCHWORM": 45.0, "SCULL": 70.0, "WALK": 140.0}


def test_policy_effects_latch_release_golden() -> None:
    before = _view("DRIVE", {"DRIVE": 1.0, "INCHWORM": 0.0, "SCULL": 0.0, "WALK": 0.0}, LB)
    after = _view("INCHWORM", {"DRIVE": 2.0, "INCHWORM": 0.0, "SCULL": 0.0, "WALK": 0.0}, LB)
    effects = dec.policy_effects(
        before, after, reference="DRIVE", cost=80.0, odometer_m=1.0, traverse_m=1.0
    )
    assert [e.event for e in effects] == [Event.MODE_SWITCH, Event.LATCH_RELEASE]
    assert effects[0].args["q"]["DRIVE"] == 2.0
    assert effects[0].args["lower_bounds"] == LB


def test_policy_effects_return_and_bound_golden() -> None:
    lb_after = dict(LB, INCHWORM=44.0)
    before = _view("INCHWORM", {"DRIVE": 0.5, "INCHWORM": 0.4, "SCULL": 0, "WALK": 0}, LB)
    after = _view("DRIVE", {"DRIVE": -0.1, "INCHWORM": 0.3, "SCULL": 0, "WALK": 0}, lb_after)
    effects = dec.policy_effects(
        before, after, reference="DRIVE", cost=25.0, odometer_m=2.0, traverse_m=2.0
    )
    assert [e.event for e in effects] == [
        Event.LOWER_BOUND_UPDATE,
        Event.MODE_SWITCH,
        Event.RETURN_TO_REFERENCE,
    ]
    assert effects[0].args["old"] == 45.0 and effects[0].args["new"] == 44.0
    # Between two non-reference modes: a switch, neither a release nor a return.
    b = _view("INCHWORM", before.q, LB)
    a = _view("SCULL", after.q, LB)
    assert [
        e.event
        for e in dec.policy_effects(
            b, a, reference="DRIVE", cost=80.0, odometer_m=2.0, traverse_m=2.0
        )
    ] == [Event.MODE_SWITCH]


def test_policy_effects_nothing_when_nothing_changed() -> None:
    v = _view("DRIVE", {"DRIVE": -5.0, "INCHWORM": 0, "SCULL": 0, "WALK": 0}, LB)
    assert (
        dec.policy_effects(v, v, reference="DRIVE", cost=12.5, odometer_m=0.1, traverse_m=0.1) == ()
    )


@given(st.lists(st.floats(0.0, 400.0), min_size=1, max_size=120), st.sampled_from(MODES))
@example([12.0] * 3 + [240.0] * 30 + [45.0] * 60, "DRIVE")  # a release, then a return
def test_effects_agree_with_policy_step_info(costs: list[float], reference: str) -> None:
    """The executive's events and the policy's own StepInfo tell the same story."""
    from rstar_exec.policy import RStar, RStarConfig

    agent = RStar(LB, reference, RStarConfig(alpha=0.1, delta=3.0, lam=5.0, rho=0.05))
    for cost in costs:
        before = _view(agent.action, dict(agent.q), dict(agent.lower_bounds))
        info = agent.step(cost)
        after = _view(agent.action, dict(agent.q), dict(agent.lower_bounds))
        kinds = {
            e.event
            for e in dec.policy_effects(
                before, after, reference=reference, cost=cost, odometer_m=0.0, traverse_m=0.0
            )
        }
        assert (Event.MODE_SWITCH in kinds) == info.switched
        assert (Event.LATCH_RELEASE in kinds) == info.latch_released
        assert (Event.RETURN_TO_REFERENCE in kinds) == info.returned_to_reference
        assert (Event.LOWER_BOUND_UPDATE in kinds) == (info.previous_bound is not None)


def test_step_cap_exceeds_nominal_steps() -> None:
    assert dec.max_unit_steps(3.0, 0.1, 120.0, 2.083) > 30 * 10


# -- fault rules ----------------------------------------------------------------------------
def test_check_outcome_classes() -> None:
    ok = Outcome(0.1, 1.2, 2.0)
    assert fl.check_outcome(ok, "DRIVE_STEP") is None
    assert fl.check_outcome(Outcome(math.nan, 1.2, 2.0), "P").kind == "bad-measurement"
    assert fl.check_outcome(Outcome(0.1, math.nan, 2.0), "P").kind == "bad-measurement"
    assert fl.check_outcome(Outcome(0.1, math.inf, 2.0), "P").kind == "bad-measurement"
    assert fl.check_outcome(Outcome(0.1, -1.0, 2.0), "P").kind == "bad-measurement"
    assert fl.check_outcome(Outcome(0.1, 1.0, 0.0), "P").kind == "bad-measurement"
    f = fl.check_outcome(Outcome(0.0, 1.2, 2.0, fault="locked-wheel"), "P")
    assert f.kind == "primitive-fault" and f.details["code"] == "locked-wheel"

    class Partial:  # a plant that forgot a field: missing measurement
        distance_m = 0.1
        energy_j = None
        duration_s = 2.0
        fault = None

    assert fl.check_outcome(Partial(), "P").kind == "bad-measurement"


def test_no_progress_window_golden() -> None:
    mark = fl.ProgressMark(0.0, 0.0)
    mark, f = fl.check_progress(mark, 60.0, 0.04, 0.05, 120.0)
    assert f is None and mark == fl.ProgressMark(0.0, 0.0)
    mark, f = fl.check_progress(mark, 100.0, 0.06, 0.05, 120.0)
    assert f is None and mark == fl.ProgressMark(100.0, 0.06)
    mark, f = fl.check_progress(mark, 220.0, 0.10, 0.05, 120.0)
    assert f is None  # exactly the window: not yet
    _, f = fl.check_progress(mark, 220.5, 0.10, 0.05, 120.0)
    assert f is not None and f.kind == "no-progress"


@given(st.lists(st.tuples(st.floats(0.1, 10), st.floats(-0.2, 0.3)), max_size=60))
def test_no_progress_fires_only_after_a_stalled_window(steps: list[tuple[float, float]]) -> None:
    mark, t, d = fl.ProgressMark(0.0, 0.0), 0.0, 0.0
    for dt, dd in steps:
        t, d = t + dt, d + dd
        mark, f = fl.check_progress(mark, t, d, 0.05, 30.0)
        if f is not None:
            assert t - mark.time_s > 30.0 and d < mark.distance_m + 0.05
            break
        assert t - mark.time_s <= 30.0 or d >= mark.distance_m + 0.05


def test_budgets_golden() -> None:
    assert fl.check_budgets(100.0, 10.0, 100.0, 10.0) is None
    assert fl.check_budgets(100.1, 10.0, 100.0, 10.0).kind == "energy-budget"
    assert fl.check_budgets(1.0, 10.1, 100.0, 10.0).kind == "time-budget"


def test_goal_reached_despite_float_sums() -> None:
    d = 0.0
    for _ in range(10):
        d += 0.1
    assert d < 1.0 and dec.traverse_done(d, 1.0)  # 0.9999999999999999 is 1 m
    assert not dec.traverse_done(0.999, 1.0)


def _emission_sites() -> list[tuple[str, int, str, set[str]]]:
    """(file, line, event, argument names) of every emission written in the executive."""
    sites = []
    for path in PKG.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if not (
                isinstance(node, ast.Call)
                and node.args
                and isinstance(node.args[0], ast.Attribute)
                and isinstance(node.args[0].value, ast.Name)
                and node.args[0].value.id == "Event"
            ):
                continue
            keys = {k.arg for k in node.keywords if k.arg}
            if len(node.args) > 1 and isinstance(node.args[1], ast.Dict):
                keys |= {k.value for k in node.args[1].keys if isinstance(k, ast.Constant)}
            keys -= {"time_s", "cmd_index"} if len(node.args) > 1 else set()
            sites.append((path.name, node.lineno, node.args[0].attr, keys))
    return sites


def test_every_emission_supplies_its_format_fields() -> None:
    sites = _emission_sites()
    assert len(sites) >= 15
    for name, line, event, keys in sites:
        missing = set(DICT.events[event].fields) - keys
        assert not missing, f"{name}:{line}: {event} lacks {sorted(missing)}"
