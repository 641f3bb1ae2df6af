"""GUARDED, the QPDF-gated LEARNED and the operator call (exit 5), end to end.

Models are fitted in the test (tests/selector_products.py): ``forbid`` gives a mode a
negative Q everywhere, so the PWC model's deterministic gate (P(Q > 0) ∈ {0, 1}) never
permits it; forbidding every mode provokes the operator call. The surrogate plant cannot
see, so the decisions that need a DEM run on the PyBullet robot through the real CLI.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from selector_products import D, G, first_switch, fly_on_pybullet, selector_sequence, write_model
from test_sequence_bad_files import run_cli
from test_uplink_hardening import uplink

from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.operator_call import qpdf_png
from rstar_exec.executive.selection import activate, assess, learned_mode
from rstar_exec.learn.features import zero_observation

MODES = tuple(G.modes)
TRAVERSE = "  - cmd: TRAVERSE\n    args: {distance_m: 0.3, mode: DRIVE}\n"


def _active(tmp: Path, selector: str = "GUARDED", **kw: object):  # noqa: ANN202
    pin = write_model(tmp / "m.json", **kw)  # type: ignore[arg-type]
    active, fault = activate(tmp, {"selector": selector, "product": "m.json", "sha256": pin}, D, G)
    assert fault is None
    return active, pin


def test_the_pwc_gate_is_deterministic_and_ranks_by_mean(tmp_path: Path) -> None:
    active, _ = _active(tmp_path, favour="INCHWORM", forbid=("DRIVE",))
    seen, fault = assess(active, zero_observation("DRIVE", "DRIVE_STANCE"))
    assert fault is None and seen is not None
    assert set(seen.gate.p_positive) <= {0.0, 1.0}  # a zero-variance QPDF: P is 0 or 1
    assert seen.permitted == tuple(q > 0 for q in seen.q) == (False, True, True, True)
    assert seen.rank[0] == MODES.index("INCHWORM") and seen.rank[-1] == MODES.index("DRIVE")
    mode, fault = learned_mode(active, seen, "DRIVE", MODES)
    assert (mode, fault) == ("INCHWORM", None)


def test_nothing_permitted_is_no_choice_and_no_fault(tmp_path: Path) -> None:
    active, _ = _active(tmp_path, "LEARNED", forbid=MODES)
    seen, _ = assess(active, zero_observation("DRIVE", "DRIVE_STANCE"))
    assert seen is not None and seen.gate.operator_call
    assert learned_mode(active, seen, "DRIVE", MODES) == (None, None)
    record = seen.by_mode(MODES)
    assert set(record["p_positive"].values()) == {0.0} and all(
        v is not None and v < 0 for v in record["mean"].values()
    )


def test_guarded_validates_and_needs_a_product(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pin = write_model(tmp_path / "m.json")
    seq = selector_sequence(tmp_path, TRAVERSE, selector="GUARDED", product="m.json", pin=pin)
    assert run_cli(["validate", str(seq)], capsys)[0] == 0
    seq = selector_sequence(tmp_path, TRAVERSE, selector="GUARDED")
    code, out, _ = run_cli(["validate", str(seq), "--format", "json"], capsys)
    assert code == 1
    assert sorted(d["rule"] for d in json.loads(out)) == [
        "selector-product-name",
        "selector-sha256",
    ]


def test_the_qpdf_plot_is_a_png() -> None:
    png = qpdf_png(
        MODES,
        {"DRIVE": -3.0, "INCHWORM": -1.0, "SCULL": None, "WALK": -2.5},
        {"DRIVE": 0.0, "INCHWORM": 0.0, "SCULL": 0.0, "WALK": 0.0},
        "test",
    )
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000


def test_guarded_on_the_surrogate_faults_for_want_of_senses(tmp_path: Path) -> None:
    pin = write_model(tmp_path / "m.json")
    seq = selector_sequence(tmp_path, TRAVERSE, selector="GUARDED", product="m.json", pin=pin)
    r = uplink(seq, "--out", tmp_path / "out")
    assert r.returncode == 3, r.stderr
    events = read_events(tmp_path / "out" / "events.jsonl")
    faults = [e["args"]["code"] for e in events if e["event"] == "FAULT"]
    assert faults == ["selector-no-senses"]


def _sequence(tmp: Path, selector: str, pin: str, body: str = TRAVERSE) -> Path:
    seq = selector_sequence(tmp, body, selector=selector, product="m.json", pin=pin)
    text = seq.read_text().replace("commands:\n", "start_posture: DRIVE_STANCE\ncommands:\n")
    seq.write_text(text)
    return seq


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "telemetry.csv").open() as fh:
        return [r for r in csv.DictReader(fh) if r["kind"] == "mobility"]


def test_guarded_leaves_a_forbidden_reference_on_pybullet(tmp_path: Path) -> None:
    """A forbidden reference: GUARDED goes to the model's first permitted mode.

    DRIVE (the reference) forbidden: after the first, blind step GUARDED goes to INCHWORM
    and never takes DRIVE again (R* may still leave INCHWORM for another permitted mode:
    its latch is released by cost, as R*'s).
    """
    pin = write_model(tmp_path / "m.json", favour="INCHWORM", forbid=("DRIVE",))
    body = "  - cmd: TRAVERSE\n    args: {distance_m: 0.5, mode: DRIVE}\n"
    seq = _sequence(tmp_path, "GUARDED", pin, body)
    out = tmp_path / "out"
    r = fly_on_pybullet(seq, out)
    assert r.returncode == 0, r.stderr
    assert first_switch(out, "GUARDED") == ("DRIVE", "INCHWORM")
    rows = _rows(out)
    assert rows[0]["mode"] == "DRIVE" and rows[1]["mode"] == "INCHWORM"
    assert len(rows) >= 2 and "DRIVE" not in {row["mode"] for row in rows[1:]}
    # q_* telemetry: R*'s values on every step, the model's Q and P(Q > 0) once it has seen
    assert all(row["q_INCHWORM"] != "" for row in rows)
    assert rows[0]["qp_DRIVE"] == ""  # the first step was blind
    for row in rows[1:]:
        assert float(row["qp_DRIVE"]) == 0.0 and float(row["qm_DRIVE"]) < 0
        assert float(row["qp_INCHWORM"]) == 1.0 and float(row["qm_INCHWORM"]) > 0


@pytest.mark.slow
def test_a_traverse_after_sensing_is_gated_before_its_first_step(tmp_path: Path) -> None:
    """A second TRAVERSE in a forbidden DRIVE never takes a DRIVE step, not even its first.

    (Its transitions may pass through DRIVE_STANCE: the graph's hub posture.)
    """
    pin = write_model(tmp_path / "m.json", favour="INCHWORM", forbid=("DRIVE",))
    body = "".join(
        f"  - cmd: TRAVERSE\n    args: {{distance_m: {d}, mode: DRIVE}}\n" for d in (0.5, 0.1)
    )
    out = tmp_path / "out"
    r = fly_on_pybullet(_sequence(tmp_path, "GUARDED", pin, body), out)
    assert "Traceback" not in r.stderr
    second = [row for row in _rows(out) if row["command"] == "3"]
    assert second and second[0]["mode"] == "INCHWORM" and second[0]["qp_DRIVE"] == "0.0"
    assert "DRIVE" not in {row["mode"] for row in second}


@pytest.mark.slow
def test_learned_decides_before_walking_into_the_reference_posture(tmp_path: Path) -> None:
    """A second LEARNED TRAVERSE in DRIVE forbidden starts in INCHWORM, with no posture walk.

    The model decides on what the first TRAVERSE sensed, so the robot stays in its posture
    (no transition to DRIVE_STANCE and back) and the first step is INCHWORM.
    """
    pin = write_model(tmp_path / "m.json", favour="INCHWORM", forbid=("DRIVE",))
    body = "".join(
        f"  - cmd: TRAVERSE\n    args: {{distance_m: {d}, mode: DRIVE}}\n" for d in (0.5, 0.1)
    )
    out = tmp_path / "out"
    r = fly_on_pybullet(_sequence(tmp_path, "LEARNED", pin, body), out)
    assert r.returncode == 0, r.stderr
    with (out / "telemetry.csv").open() as fh:
        second = [row for row in csv.DictReader(fh) if row["command"] == "3"]
    assert second and second[0]["kind"] == "mobility", [row["primitive"] for row in second[:3]]
    assert second[0]["mode"] == "INCHWORM"
    assert "DRIVE" not in {row["mode"] for row in second if row["kind"] == "mobility"}


def test_the_operator_call_halts_downlinks_and_the_next_sol_continues(tmp_path: Path) -> None:
    """No mode permitted: exit 5, brakes on in place, products, the state; then manual."""
    pin = write_model(tmp_path / "m.json", forbid=MODES)
    seq = _sequence(tmp_path, "GUARDED", pin)
    state, out = tmp_path / "state.json", tmp_path / "sol1"
    r = fly_on_pybullet(seq, out, "--state", state)
    assert r.returncode == 5, r.stderr
    assert "operator call" in r.stderr and "exit 5" in r.stderr and "Traceback" not in r.stderr
    events = read_events(out / "events.jsonl")
    names = [e["event"] for e in events]
    assert "SAFE_STOP" not in names and "SEQUENCE_COMPLETE" not in names
    (call,) = [e for e in events if e["event"] == "OPERATOR_CALL"]
    a = call["args"]
    assert a["selector"] == "GUARDED" and a["brakes_on"] and a["posture"] == "DRIVE_STANCE"
    assert set(a["p_positive"]) == set(MODES) and max(a["p_positive"].values()) == 0.0
    assert all(v < 0 for v in a["mean"].values()) and a["problem"] == ""
    assert sorted(a["files"]) == [
        "operator_call_002_dem.npy",
        "operator_call_002_dem.png",
        "operator_call_002_qpdf.png",
    ]
    for name in a["files"]:
        assert (out / name).stat().st_size > 0
    assert np.load(out / "operator_call_002_dem.npy").ndim == 2
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "halted" and summary["fault"]["kind"] == "operator-call"
    assert summary["final_state"]["posture"] == "DRIVE_STANCE"
    ck = json.loads(state.read_text())["payload"]["checkpoint"]
    assert ck["status"] == "halted" and ck["plant_snapshot"] is not None
    assert "5: halted in place" in (out / "report.html").read_text()
    halted_at = summary["final_state"]["position_m"]
    # The next sol: manual commands, from where the robot stands (not from the start).
    manual = tmp_path / "manual.yaml"
    manual.write_text(
        "sequence: sol-0091-manual\nsol: 91\ndictionary: {name: robosimian, version: 1}\n"
        "start_posture: DRIVE_STANCE\ncommands:\n"
        "  - cmd: SET_DISTANCE_GOAL\n    args: {mode: INCHWORM, distance_m: 0.1}\n"
    )
    out2 = tmp_path / "sol2"
    r = fly_on_pybullet(manual, out2, "--state", state)
    assert r.returncode == 0, r.stderr
    assert "continues from the operator call of sol 90" in r.stderr
    s2 = json.loads((out2 / "summary.json").read_text())
    assert s2["status"] == "completed" and s2["final_state"]["position_m"] > halted_at + 0.05
    assert json.loads(state.read_text())["payload"]["checkpoint"]["status"] == "completed"


def test_learned_is_gated_and_calls_the_operator_on_pybullet(tmp_path: Path) -> None:
    pin = write_model(tmp_path / "m.json", forbid=MODES)
    seq = _sequence(tmp_path, "LEARNED", pin)
    out = tmp_path / "out"
    r = fly_on_pybullet(seq, out)
    assert r.returncode == 5, r.stderr
    events = read_events(out / "events.jsonl")
    (call,) = [e["args"] for e in events if e["event"] == "OPERATOR_CALL"]
    assert call["selector"] == "LEARNED" and call["files"]
    rows = _rows(out)
    assert len(rows) == 1 and rows[0]["qp_DRIVE"] == ""  # one blind step, then the gate
