"""The executive in-process on the real surrogate: dispatch semantics and the R* loop's books."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rstar_exec.dictionary import load_dictionary
from rstar_exec.executive import session
from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.telemetry import read_telemetry
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import check_file
from rstar_exec.sim.plant import Outcome
from rstar_exec.sim.scenario import load_scenario
from rstar_exec.sim.surrogate import SurrogatePlant

DICT = load_dictionary()
GRAPH = load_graph()


class BrokenPlant(SurrogatePlant):
    """The surrogate, except that from mobility step ``k`` on everything misbehaves."""

    def __init__(self, *a, mode: str, k: int = 1, **kw) -> None:
        super().__init__(*a, **kw)
        self.mode, self.k, self.n, self.broken = mode, k, 0, False

    def execute(self, primitive):  # noqa: ANN001, ANN201
        if primitive.kind == "mobility":
            self.n += 1
            self.broken = self.broken or self.n >= self.k
        if self.broken and self.mode == "raise":
            raise RuntimeError("motor controller does not answer")
        if self.broken and self.mode == "stuck-everywhere":
            return Outcome(0.0, 1.0, 1.0, fault="joint-tracking")
        if self.broken and self.mode == "lost":
            self.posture = "LIMBO"  # a posture the graph does not know
            return Outcome(0.0, 1.0, 1.0, fault="joint-tracking")
        return super().execute(primitive)


def run(
    tmp: Path,
    body: str,
    *,
    scenario: str = "flat",
    plant_mode: str | None = None,
    seed: int = 0,
    state: Path | None = None,
    k: int = 1,
) -> session.SolReport:
    seq = tmp / "seq.yaml"
    seq.write_text(
        "sequence: t\nsol: 7\ndictionary: {name: robosimian, version: 1}\ncommands:\n" + body
    )
    result = check_file(seq, DICT, GRAPH)
    assert result.plan is not None, result.diagnostics
    world = load_scenario(scenario)

    def make(s: int, posture: str) -> SurrogatePlant:
        rng = np.random.default_rng(s)
        if plant_mode is None:
            return SurrogatePlant(world, GRAPH, rng, posture=posture)
        return BrokenPlant(world, GRAPH, rng, posture=posture, mode=plant_mode, k=k)

    req = session.SolRequest(
        sequence_sha256=session.file_sha256(seq),
        plant="surrogate",
        scenario=scenario,
        seed=seed,
        out_dir=tmp / "out",
        state_path=state,
        plot=False,
    )
    return session.run_sol(
        plan=result.plan,
        dictionary=DICT,
        graph=GRAPH,
        request=req,
        loaded=session.open_state(state, DICT.sha256),
        make_plant=make,
    )


TRAVERSE = "  - cmd: TRAVERSE\n    args: {distance_m: 1.0, mode: DRIVE}\n"


def test_plant_exception_is_a_fault_not_a_crash(tmp_path: Path) -> None:
    report = run(tmp_path, TRAVERSE, plant_mode="raise", k=3)
    assert report.exit_code == 3
    assert report.summary["fault"]["kind"] == "plant-error"
    assert "does not answer" in report.summary["fault"]["message"]
    safe = read_events(tmp_path / "out" / "events.jsonl")[-1]
    # The plant keeps raising, so the safe stop cannot finish: it says so, never raises.
    assert safe["event"] == "SAFE_STOP" and safe["args"]["reached_safe_posture"] is False
    assert safe["args"]["problem"]


def test_safe_stop_that_cannot_move_is_recorded(tmp_path: Path) -> None:
    report = run(tmp_path, TRAVERSE, plant_mode="stuck-everywhere", k=2)
    assert report.exit_code == 3 and report.summary["fault"]["kind"] == "primitive-fault"
    safe = read_events(tmp_path / "out" / "events.jsonl")[-1]
    assert safe["args"]["reached_safe_posture"] is False
    assert safe["args"]["posture"] == "DRIVE_STANCE"


def test_stop_ends_the_sequence_with_exit_0(tmp_path: Path) -> None:
    report = run(tmp_path, TRAVERSE + "  - cmd: STOP\n")
    assert report.exit_code == 0 and report.summary["status"] == "stopped"
    events = read_events(tmp_path / "out" / "events.jsonl")
    assert events[-1]["event"] == "SEQUENCE_COMPLETE"
    assert events[-1]["args"]["status"] == "stopped"


def test_precondition_posture_is_reached_first(tmp_path: Path) -> None:
    body = TRAVERSE + "  - cmd: IMU_CALIBRATE\n    args: {duration_s: 30.0}\n"
    report = run(tmp_path, body)
    assert report.exit_code == 0
    assert report.summary["final_state"]["posture"] == "STOWED"
    events = read_events(tmp_path / "out" / "events.jsonl")
    reached = [e for e in events if e["event"] == "POSTURE_REACHED" and e["command"] == 2]
    assert reached and reached[-1]["args"]["posture"] == "STOWED"


def test_params_and_bounds_commands_take_effect(tmp_path: Path) -> None:
    body = (
        "  - cmd: RSTAR_SET_PARAMS\n    args: {lambda: 9.0}\n"
        "  - cmd: RSTAR_SET_LOWER_BOUND\n    args: {mode: WALK, value_j_per_m: 130.0}\n" + TRAVERSE
    )
    report = run(tmp_path, body)
    assert report.summary["final_state"]["params"]["lam"] == 9.0
    assert report.summary["final_state"]["lower_bounds"]["WALK"] == 130.0
    rows = [
        r for r in read_telemetry(tmp_path / "out" / "telemetry.csv") if r["kind"] == "mobility"
    ]
    # Latched (eq. 15) with λ = 9: q(DRIVE) starts at -9 and, within δ, decays toward 0.
    q0 = float(rows[0]["q_DRIVE"])
    assert q0 == pytest.approx(-9.0 * 0.9)
    assert float(rows[0]["lb_WALK"]) == 130.0


def test_books_balance_and_transitions_are_not_fed_to_update(tmp_path: Path) -> None:
    report = run(
        tmp_path,
        "  - cmd: TRAVERSE\n    args: {distance_m: 3.0, mode: DRIVE}\n",
        scenario="slip-rope",
        seed=1,
    )
    s = report.summary
    assert s["rstar_switches"] >= 1
    rows = read_telemetry(tmp_path / "out" / "telemetry.csv")
    energies = [float(r["energy_j"]) for r in rows]
    assert energies == sorted(energies)  # energy only accumulates
    assert energies[-1] == pytest.approx(s["energy_j"], abs=0.05)  # summary: to 0.1 J
    mobility = [r for r in rows if r["kind"] == "mobility"]
    transitions = [r for r in rows if r["kind"] == "transition"]
    assert all(r["cost_j_per_m"] for r in mobility)
    assert not any(r["cost_j_per_m"] for r in transitions)  # never a cost fed to R*
    assert len(mobility) == s["unit_steps"] == sum(m["steps"] for m in s["by_mode"].values())
    # Every switch is followed by the graph's path between the two modes' postures.
    events = read_events(tmp_path / "out" / "events.jsonl")
    for i, e in enumerate(events):
        if e["event"] == "MODE_SWITCH":
            nxt = next(x for x in events[i:] if x["event"] == "POSTURE_REACHED")
            assert nxt["args"]["posture"] == GRAPH.mode_posture(e["args"]["to_mode"])
            path = GRAPH.shortest_path(
                GRAPH.mode_posture(e["args"]["from_mode"]), GRAPH.mode_posture(e["args"]["to_mode"])
            )
            assert nxt["args"]["primitives"] == list(path.names)


def test_every_event_message_is_fully_rendered(tmp_path: Path) -> None:
    body = (
        "  - cmd: RSTAR_SET_PARAMS\n    args: {alpha: 0.2}\n"
        + TRAVERSE
        + "  - cmd: DOWNLINK\n    args: {product: ALL, priority: 2}\n"
    )
    run(tmp_path, body, scenario="slip-rope")
    (tmp_path / "b").mkdir()
    run(
        tmp_path / "b",
        "  - cmd: TRAVERSE\n    args: {distance_m: 3.0, mode: DRIVE}\n",
        scenario="locked-wheel",
    )
    for out in (tmp_path / "out", tmp_path / "b" / "out"):
        events = read_events(out / "events.jsonl")
        assert len({e["event"] for e in events}) >= 6
        for e in events:
            assert "{" not in e["message"], e  # every format field supplied


def test_unrestorable_plant_snapshot_refuses_the_state(tmp_path: Path) -> None:
    import hashlib
    import json

    from rstar_exec.executive.state import canonical_json

    state = tmp_path / "state.json"
    first = run(tmp_path, TRAVERSE, state=state)
    doc = json.loads(state.read_text())
    ck = doc["payload"]["checkpoint"]
    ck["status"], ck["next_index"], ck["counters"]["executed"] = "running", 0, 0
    ck["plant_snapshot"] = {"kind": "own", "state": {"armed": "not a list"}}
    doc["sha256"] = hashlib.sha256(canonical_json(doc["payload"])).hexdigest()
    state.write_text(json.dumps(doc))
    (tmp_path / "again").mkdir()
    again = run(tmp_path / "again", TRAVERSE, state=state)
    # The hash holds but the snapshot fits no plant: refused (kept aside), cold start.
    assert again.exit_code == 0 and again.resumed_at is None
    assert "refused" in again.state_note and "snapshot" in again.state_note
    assert (tmp_path / "state.json.refused").exists()
    assert again.summary["distance_m"] == first.summary["distance_m"]


def test_a_bug_in_a_handler_still_safes_the_robot(tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    from rstar_exec.executive import handlers

    def broken(ex, step):  # noqa: ANN001, ANN202
        raise ZeroDivisionError("a bug")

    monkeypatch.setitem(handlers.HANDLERS["system"], "DOWNLINK", broken)
    report = run(tmp_path, TRAVERSE + "  - cmd: DOWNLINK\n")
    assert report.exit_code == 3
    assert report.summary["fault"]["kind"] == "internal-error"
    assert report.summary["final_state"]["posture"] == "STOWED"


def test_safe_stop_from_an_unknown_posture_brakes_in_place_never_raises(tmp_path: Path) -> None:
    report = run(tmp_path, TRAVERSE, plant_mode="lost", k=2, state=tmp_path / "s.json")
    assert report.exit_code == 3
    assert report.summary["final_state"]["posture"] == "LIMBO"
    safe = read_events(tmp_path / "out" / "events.jsonl")[-1]
    assert safe["event"] == "SAFE_STOP" and safe["args"]["brakes_on"] is True
    assert safe["args"]["reached_safe_posture"] is False and "brakes-on" in safe["args"]["problem"]
