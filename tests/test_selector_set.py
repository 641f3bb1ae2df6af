"""SELECTOR_SET: the static product checks of `rstar validate`, and the same checks on board.

Real files and the real CLI (in-process for validate, subprocesses for uplink); the
models are fitted in the test against the dictionary in use (tests/selector_products.py).
"""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest
from selector_products import (
    D,
    G,
    first_switch,
    fly_on_pybullet,
    model_bytes,
    selector_sequence,
    write_model,
)
from test_sequence_bad_files import run_cli
from test_uplink_hardening import edit_state, start, uplink, wait_for

from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.selection import activate, assess
from rstar_exec.learn.product_check import RULES, check_selector_product

TRAVERSE = "  - cmd: TRAVERSE\n    args: {distance_m: 0.2, mode: DRIVE}\n"


def _validate(seq: Path, capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, list]:
    code, out, err = run_cli(["validate", str(seq), "--format", "json", *extra], capsys)
    assert "Traceback" not in out + err
    return code, json.loads(out)


def test_a_good_product_validates(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pin = write_model(tmp_path / "m.json")
    seq = selector_sequence(tmp_path, TRAVERSE, product="m.json", pin=pin)
    assert _validate(seq, capsys) == (0, [])


def test_the_products_option_names_the_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    products = tmp_path / "products"
    products.mkdir()
    pin = write_model(products / "m.json")
    seq = selector_sequence(tmp_path, TRAVERSE, product="m.json", pin=pin)
    code, diags = _validate(seq, capsys)
    assert code == 1 and [d["rule"] for d in diags] == ["selector-product-missing"]
    assert _validate(seq, capsys, "--products", str(products)) == (0, [])


def _tamper(path: Path) -> None:
    doc = json.loads(path.read_text())
    doc["payload"]["bins"] += 1  # the recorded sha256 no longer matches
    path.write_text(json.dumps(doc))


CASES = {
    "selector-product-missing": lambda tmp, pin: ("LEARNED", "absent.json", pin),
    "selector-product-name": lambda tmp, pin: ("LEARNED", "../m.json", pin),
    "selector-sha256": lambda tmp, pin: ("LEARNED", "m.json", pin.upper()),
    "selector-product-pin": lambda tmp, pin: ("LEARNED", "m.json", "0" * 64),
    "model-checksum": lambda tmp, pin: (_tamper(tmp / "m.json"), "LEARNED", "m.json", pin)[1:],
    "model-pin": lambda tmp, pin: (
        (tmp / "m.json").write_bytes(model_bytes(pins=("a" * 64, G.sha256))),
        "LEARNED",
        "m.json",
        pin,
    )[1:],
}


@pytest.mark.parametrize("rule", sorted(CASES))
def test_each_refusal_is_located_on_the_command(
    rule: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pin = write_model(tmp_path / "m.json")
    selector, product, given = CASES[rule](tmp_path, pin)
    seq = selector_sequence(tmp_path, TRAVERSE, selector=selector, product=product, pin=given)
    code, diags = _validate(seq, capsys)
    assert code == 1
    assert [d["rule"] for d in diags] == [rule]
    assert diags[0]["path"] == str(seq) and diags[0]["line"] == 6 and diags[0]["column"] > 1
    code, out, _ = run_cli(["validate", str(seq)], capsys)
    assert code == 1 and f"{seq}:6:" in out and f"error[{rule}]" in out


def test_rstar_takes_no_product_and_learned_needs_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    seq = selector_sequence(tmp_path, TRAVERSE, selector="RSTAR")
    assert _validate(seq, capsys) == (0, [])
    seq = selector_sequence(tmp_path, TRAVERSE, selector="RSTAR", product="m.json")
    assert [d["rule"] for d in _validate(seq, capsys)[1]] == ["selector-product-name"]
    seq = selector_sequence(tmp_path, TRAVERSE)
    rules = sorted(d["rule"] for d in _validate(seq, capsys)[1])
    assert rules == ["selector-product-name", "selector-sha256"]


def test_every_rule_is_documented() -> None:
    text = (Path(__file__).parents[1] / "docs" / "dictionary-and-sequences.md").read_text()
    for rule in RULES:
        assert f"`{rule}`" in text, rule


def test_on_board_a_changed_product_is_a_fault_and_changes_nothing(tmp_path: Path) -> None:
    pin = write_model(tmp_path / "m.json")
    record = {"selector": "LEARNED", "product": "m.json", "sha256": pin}
    active, fault = activate(tmp_path, record, D, G)
    assert fault is None and active.learned is not None and active.record() == record
    write_model(tmp_path / "m.json", favour="WALK")  # replaced after validation
    active, fault = activate(tmp_path, record, D, G)
    assert fault is not None and fault.kind == "selector-product"
    assert "selector-product-pin" in fault.message and active.selector == "RSTAR"


def test_no_observation_is_a_selector_no_senses_fault(tmp_path: Path) -> None:
    pin = write_model(tmp_path / "m.json")
    record = {"selector": "LEARNED", "product": "m.json", "sha256": pin}
    active, _ = activate(tmp_path, record, D, G)
    seen, fault = assess(active, None)
    assert seen is None and fault is not None and fault.kind == "selector-no-senses"


def test_the_checks_are_one_function_for_ground_and_board(tmp_path: Path) -> None:
    """The same problems for the same file, from the shared check."""
    _, problems = check_selector_product(tmp_path, "LEARNED", "m.json", "0" * 64, D, G)
    assert [p.rule for p in problems] == ["selector-product-missing"]


def test_learned_on_the_surrogate_is_a_located_fault_and_a_safe_stop(tmp_path: Path) -> None:
    pin = write_model(tmp_path / "m.json")
    seq = selector_sequence(tmp_path, TRAVERSE, product="m.json", pin=pin)
    out = tmp_path / "out"
    r = uplink(seq, "--out", out)
    assert r.returncode == 3, r.stderr
    events = read_events(out / "events.jsonl")
    (sel,) = [e for e in events if e["event"] == "SELECTOR_SET"]
    assert sel["args"]["selector"] == "LEARNED" and sel["args"]["sha256"] == pin
    (fault,) = [e for e in events if e["event"] == "FAULT"]
    assert fault["args"]["code"] == "selector-no-senses" and fault["command"] == 2
    assert events[-1]["event"] in ("SAFE_STOP", "SEQUENCE_COMPLETE")
    assert any(e["event"] == "SAFE_STOP" for e in events)


def test_a_resume_after_a_kill_flies_the_same_product(tmp_path: Path) -> None:
    pin = write_model(tmp_path / "m.json")
    waits = "".join("  - cmd: WAIT\n    args: {duration_s: 1.0}\n" for _ in range(400))
    seq = selector_sequence(tmp_path, waits + TRAVERSE, product="m.json", pin=pin)
    state, out = tmp_path / "state.json", tmp_path / "run"
    proc = start(seq, "--state", state, "--out", out)
    wait_for(proc, out / "events.jsonl", 30, lambda: os.kill(proc.pid, signal.SIGKILL))
    proc.wait(timeout=30)
    ck = json.loads(state.read_text())["payload"]["checkpoint"]
    assert ck["status"] == "running" and ck["next_index"] < 401
    assert ck["selector"] == {"selector": "LEARNED", "product": "m.json", "sha256": pin}
    r = uplink(seq, "--state", state, "--out", out)
    assert "resumed at command" in r.stderr
    # LEARNED is still in force after the resume (no SELECTOR_SET ran again in this
    # process): the surrogate cannot see, so the TRAVERSE faults for want of senses.
    assert r.returncode == 3, r.stderr
    events = read_events(out / "events.jsonl")
    assert sum(e["event"] == "SELECTOR_SET" for e in events) == 1
    faults = [e["args"]["code"] for e in events if e["event"] == "FAULT"]
    assert faults == ["selector-no-senses"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["final_state"]["selector"]["sha256"] == pin


def test_learned_chooses_on_the_pybullet_robot(tmp_path: Path) -> None:
    """A model that favours INCHWORM leaves the DRIVE reference at the first step."""
    pin = write_model(tmp_path / "m.json", favour="INCHWORM")
    body = "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n" + TRAVERSE
    seq = selector_sequence(tmp_path, body, product="m.json", pin=pin)
    out = tmp_path / "out"
    r = fly_on_pybullet(seq, out)
    assert r.returncode == 0, r.stderr
    assert first_switch(out, "LEARNED") == ("DRIVE", "INCHWORM")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["distance_m"] >= 0.19


def test_a_forged_selector_in_the_checkpoint_is_refused(tmp_path: Path) -> None:
    """A state whose selector is not what the plan's SELECTOR_SET put in force: cold start."""
    pin = write_model(tmp_path / "m.json")
    waits = "".join("  - cmd: WAIT\n    args: {duration_s: 1.0}\n" for _ in range(400))
    seq = selector_sequence(tmp_path, waits, product="m.json", pin=pin)
    state, out = tmp_path / "state.json", tmp_path / "run"
    proc = start(seq, "--state", state, "--out", out)
    wait_for(proc, out / "events.jsonl", 30, lambda: os.kill(proc.pid, signal.SIGKILL))
    proc.wait(timeout=30)
    edit_state(state, lambda p: p["checkpoint"].update(selector=None))
    r = uplink(seq, "--state", state, "--out", tmp_path / "again")
    assert r.returncode == 0, r.stderr
    assert "checkpoint selector" in r.stderr and "resumed at command" not in r.stderr
