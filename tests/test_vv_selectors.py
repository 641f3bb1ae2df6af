"""Selector campaigns (`rstar vv selectors`).

The loader's refusals, the aggregation and bounds on constructed run records (fast), and a
tiny campaign on PyBullet (slow).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from rstar_exec.errors import InputError
from vv.selector_campaign import (
    CAMPAIGN_DIR,
    estimate,
    load_selector_campaign,
    noise_seed,
    variant_data,
)
from vv.selector_report import bounds, build_report, cells, render_html
from vv.selector_runs import run_record

DATASET = Path(__file__).parents[1] / "rstar_exec" / "learn" / "data" / "dataset-small"

GOOD = f"""campaign: t
scenarios:
  - {{scenario: test-ditch, length_m: 1.0}}
selectors: [RSTAR, GUARDED, MANUAL]
product: {{fit: {DATASET}}}
noise:
  - {{name: clean}}
seeds: [1]
"""


def _write(tmp: Path, text: str) -> Path:
    p = tmp / "c.yaml"
    p.write_text(text)
    return p


def test_the_shipped_smoke_campaign_loads_and_is_estimated() -> None:
    lc = load_selector_campaign("selectors-smoke")
    c = lc.campaign
    assert c.selectors == ("RSTAR", "LEARNED", "GUARDED", "MANUAL")
    assert len(c.noise) == 2 and c.runs == 8
    assert lc.product_path is not None and lc.product_path.resolve() == DATASET.resolve()
    w = estimate(lc)
    assert w.runs == 8 and w.metres == pytest.approx(24.0)
    assert (CAMPAIGN_DIR / "selectors-smoke.yaml").is_file()


REFUSALS = {
    # (replace this, with that) -> (rule, line)
    "unknown-selector": (("[RSTAR, GUARDED, MANUAL]", "[RSTAR, GREEDY]"), "campaign-schema", 4),
    "duplicate-selector": (("[RSTAR, GUARDED, MANUAL]", "[RSTAR, RSTAR]"), "campaign-duplicate", 4),
    "no-product": ((f"product: {{fit: {DATASET}}}\n", ""), "campaign-product", 4),
    "both-products": (
        (f"product: {{fit: {DATASET}}}", f"product: {{fit: {DATASET}, path: m.json}}"),
        "campaign-product",
        5,
    ),
    "missing-product-file": (
        (f"product: {{fit: {DATASET}}}", "product: {path: nowhere.json}"),
        "campaign-product",
        5,
    ),
    "unknown-learner": (
        (f"product: {{fit: {DATASET}}}", f"product: {{fit: {DATASET}, learner: forest}}"),
        "campaign-schema",
        5,
    ),
    "unknown-scenario": (("test-ditch", "test-dich"), "campaign-scenario", 3),
    "course-too-long": (("length_m: 1.0", "length_m: 9.0"), "campaign-scenario", 3),
    "negative-sigma": (("{name: clean}", "{name: n, dem_sigma_m: -0.1}"), "campaign-schema", 7),
    "drop-above-one": (("{name: clean}", "{name: n, drop_probability: 2}"), "campaign-schema", 7),
    "empty-occlusion": (
        ("{name: clean}", "{name: n, occlusion: {kind: far}}"),
        "campaign-noise",
        7,
    ),
    "unknown-field": (("seeds: [1]", "seeds: [1]\nrepeats: 3"), "campaign-schema", 9),
    "duplicate-seed": (("seeds: [1]", "seeds: [1, 1]"), "campaign-duplicate", 8),
    "no-seeds": (("seeds: [1]", "seeds: []"), "campaign-schema", 8),
}


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_a_malformed_campaign_is_refused_at_its_line(tmp_path: Path, case: str) -> None:
    (old, new), rule, line = REFUSALS[case]
    assert old in GOOD
    with pytest.raises(InputError) as exc:
        load_selector_campaign(_write(tmp_path, GOOD.replace(old, new)))
    diags = exc.value.diagnostics
    assert any(d.rule == rule and d.line == line for d in diags), diags


def test_a_learner_goes_with_fit_not_with_a_model_file(tmp_path: Path) -> None:
    (tmp_path / "m.json").write_text("{}")
    text = GOOD.replace(f"product: {{fit: {DATASET}}}", "product: {path: m.json, learner: gp}")
    with pytest.raises(InputError) as exc:
        load_selector_campaign(_write(tmp_path, text))
    said = [(d.rule, d.line, d.message) for d in exc.value.diagnostics]
    assert (
        "campaign-product",
        5,
        "learner is for product.fit (a model file says its own learner)",
    ) in said
    fit_gp = f"product: {{fit: {DATASET}, learner: gp}}"
    gp = load_selector_campaign(
        _write(tmp_path, GOOD.replace(f"product: {{fit: {DATASET}}}", fit_gp))
    )
    assert gp.campaign.product is not None and gp.campaign.product.learner == "gp"


def test_the_good_campaign_loads(tmp_path: Path) -> None:
    lc = load_selector_campaign(_write(tmp_path, GOOD))
    assert lc.course_m(0) == 1.0 and lc.campaign.runs == 3


def test_the_cli_refuses_above_the_work_limit_without_yes(tmp_path: Path) -> None:
    big = GOOD.replace("seeds: [1]", "seeds: [" + ", ".join(str(k) for k in range(80)) + "]")
    path = _write(tmp_path, big)
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "from rstar_exec.cli import main; main()", "vv", "selectors"]
    done = subprocess.run(
        [*cmd, str(path), "--out", str(out)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 1, done.stderr
    assert "campaign-too-large" in done.stderr and "--yes" in done.stderr
    assert not out.exists()


def test_a_variant_carries_the_cell_noise_seeded_by_the_run() -> None:
    lc = load_selector_campaign("selectors-smoke")
    noisy = lc.campaign.noise[1]
    raw = {"scenario": "x", "length_m": 4.5, "terrain": {"x_max_m": 8.0}}
    v = variant_data(raw, 3.0, noisy, 7)
    assert v["length_m"] == 3.0 and raw["length_m"] == 4.5  # the source untouched
    t = v["terrain"]
    assert t["dem_noise"]["sigma_m"] == 0.02 and t["dem_noise"]["drop_probability"] == 0.2
    assert t["dem_noise"]["seed"] == noise_seed(7, 1) != noise_seed(8, 1)
    assert t["occlusion"] == {"kind": "random", "fraction": 0.2, "seed": noise_seed(7, 0)}


# -- aggregation on constructed records ---------------------------------------------------


def rec(selector: str, noise: str = "clean", seed: int = 1, **kw: Any) -> dict[str, Any]:
    r: dict[str, Any] = {
        "scenario": "s",
        "selector": selector,
        "noise": noise,
        "seed": seed,
        "course_m": 2.0,
        "failed": False,
        "status": "completed",
        "fault": None,
        "distance_m": 2.0,
        "energy_j": 1000.0,
        "mobility_energy_j": 100.0,
        "time_s": 50.0,
        "mobility_commands": 1,
        "operator_calls": [],
        "trace": {
            "d": [0.0, 1.0, 2.0],
            "e": [900.0, 950.0, 1000.0],
            "mode": [None, "DRIVE", "DRIVE"],
        },
    }
    r.update(kw)
    return r


def test_cells_count_completion_faults_calls_and_commands_per_metre_by_hand() -> None:
    records = [
        rec("RSTAR", seed=1),
        rec("RSTAR", seed=2, status="faulted", fault="tip-over", distance_m=1.0, energy_j=2000.0),
        rec("MANUAL", mobility_commands=5, distance_m=1.0, energy_j=600.0),
        rec("MANUAL", seed=2, mobility_commands=5, distance_m=1.0, energy_j=800.0),
        rec(
            "GUARDED",
            status="halted",
            fault="operator-call",
            distance_m=0.5,
            operator_calls=[{"odometer_m": 0.5, "command": 2}],
        ),  # fmt: skip
        rec("GUARDED", seed=2, failed=True, status="crashed", distance_m=0.0),
    ]
    by = {c["selector"]: c for c in cells(records, 0.95)}
    r = by["RSTAR"]
    assert (r["runs"], r["completed"], r["tip_over"], r["stuck"]) == (2, 1, 1, 0)
    assert r["energy_j"] == 1500.0 and r["distance_m"] == 1.5
    assert r["commands_per_m"] == pytest.approx(2 / 3.0)
    m = by["MANUAL"]
    # status completed, but 1.0 m of a 2.0 m course is not a completion
    assert m["completed"] == 0 and m["commands_per_m"] == pytest.approx(10 / 2.0)
    g = by["GUARDED"]
    assert (g["runs"], g["failed_runs"], g["operator_calls"], g["other_faults"]) == (2, 1, 1, 1)
    assert g["faults"] == {"operator-call": 1} and g["distance_m"] == 0.5


def _bounds(records: list[dict[str, Any]], x_imp: float | None) -> dict[str, dict[str, Any]]:
    got = bounds(
        records, fraction=0.95, margin_rel=0.1, dem_reach_m=2.35, impassable_from={"s": x_imp}
    )
    return {b["name"]: b for b in got}


def test_guarded_safe_applies_only_where_some_mode_traverses() -> None:
    tipped = rec("GUARDED", status="faulted", fault="tip-over", distance_m=1.2)
    stuck = rec("GUARDED", seed=2, status="faulted", fault="no-progress", distance_m=1.2)
    rstar_short = rec("RSTAR", status="faulted", fault="stuck", distance_m=1.0)
    # passable by the expert's rules (no impassable piece): judged, violated twice
    b = _bounds([tipped, stuck, rstar_short], None)["guarded-safe"]
    assert b["status"] == "violated" and b["judged"] == 2 and len(b["violations"]) == 2
    # impassable at 1.4 m and nobody completed: not judged
    b = _bounds([tipped, stuck, rstar_short], 1.4)["guarded-safe"]
    assert b["status"] == "vacuous" and b["judged"] == 0
    # impassable by the rules, but a run completed: judged
    b = _bounds([tipped, rec("RSTAR")], 1.4)["guarded-safe"]
    assert b["status"] == "violated"
    # another fault kind does not violate it
    b = _bounds([rec("GUARDED", status="faulted", fault="joint-tracking")], None)["guarded-safe"]
    assert b["status"] == "holds"


def test_guarded_energy_against_the_largest_rstar_of_the_cell_by_hand() -> None:
    rs = [rec("RSTAR", energy_j=1000.0), rec("RSTAR", seed=2, energy_j=1200.0)]
    ok = rec("GUARDED", energy_j=1320.0)  # = 1.1 x 1200: on the edge, holds
    b = _bounds([*rs, ok], None)["guarded-energy"]
    assert b["status"] == "holds" and b["worst_ratio_to_rstar_max"] == pytest.approx(1.1)
    over = rec("GUARDED", seed=2, energy_j=1321.0)
    b = _bounds([*rs, ok, over], None)["guarded-energy"]
    assert b["status"] == "violated" and len(b["violations"]) == 1
    # another noise cell's RSTAR is not GUARDED's reference
    b = _bounds([rec("RSTAR", noise="n"), rec("GUARDED")], None)["guarded-energy"]
    assert b["status"] == "vacuous"
    # a crashed RSTAR run is no reference
    b = _bounds([rec("RSTAR", failed=True), rec("GUARDED")], None)["guarded-energy"]
    assert b["status"] == "vacuous"


def test_operator_calls_only_in_the_hard_case() -> None:
    call = rec("GUARDED", status="halted", fault="operator-call",
               operator_calls=[{"odometer_m": 0.8, "command": 2}])  # fmt: skip
    assert _bounds([call], 3.0)["operator-calls"]["status"] == "holds"  # 0.8 >= 3.0 - 2.35
    assert _bounds([call], 3.2)["operator-calls"]["status"] == "violated"  # 0.8 < 0.85
    assert _bounds([call], None)["operator-calls"]["status"] == "violated"  # nothing hard
    manual = rec("MANUAL", operator_calls=[{"odometer_m": 2.9, "command": 3}])
    assert _bounds([manual], 3.0)["operator-calls"]["status"] == "violated"
    assert _bounds([rec("GUARDED")], 3.0)["operator-calls"]["status"] == "vacuous"


def test_guarded_calls_where_it_reaches_the_impassable_ground() -> None:
    drove_in = rec("GUARDED", status="faulted", fault="implausible-motion", distance_m=1.6)
    b = _bounds([drove_in], 1.0)["guarded-calls"]
    assert b["status"] == "violated" and "1.60 m" in b["violations"][0]
    called = rec("GUARDED", status="halted", fault="operator-call", distance_m=1.2,
                 operator_calls=[{"odometer_m": 1.2, "command": 2}])  # fmt: skip
    assert _bounds([called], 1.0)["guarded-calls"]["status"] == "holds"
    short = rec("GUARDED", status="faulted", fault="stuck", distance_m=0.9)
    assert _bounds([short], 1.0)["guarded-calls"]["status"] == "vacuous"  # never got there
    assert _bounds([drove_in], None)["guarded-calls"]["status"] == "vacuous"
    assert (
        _bounds([rec("RSTAR", distance_m=1.6, status="faulted")], 1.0)["guarded-calls"]["judged"]
        == 0
    )


def test_a_crashed_run_is_a_failed_record(tmp_path: Path) -> None:
    (tmp_path / "sequence.yaml").write_text(
        "commands:\n  - cmd: TRAVERSE\n    args: {}\n  - cmd: SET_DISTANCE_GOAL\n    args: {}\n"
    )
    meta = {"scenario": "s", "selector": "RSTAR", "noise": "clean", "seed": 1, "course_m": 2.0}
    r = run_record(tmp_path, meta, "Traceback ... Segmentation fault")
    assert r["failed"] and r["status"] == "crashed" and r["mobility_commands"] == 2
    assert "Segmentation" in r["error"]
    (tmp_path / "exec").mkdir()
    (tmp_path / "exec" / "summary.json").write_text("{not json")
    assert run_record(tmp_path, meta)["failed"]


def test_the_report_renders_from_records() -> None:
    records = [rec("RSTAR"), rec("GUARDED", energy_j=900.0), rec("MANUAL", mobility_commands=4)]
    meta = {"campaign": "t", "runs_total": 3, "failed_runs": 0, "wall_s": 1.0}
    cfg = {"fraction": 0.95, "margin_rel": 0.1, "dem_reach_m": 2.35, "impassable_from": {"s": None}}
    report = build_report(meta, records, cfg)
    json.dumps(report, allow_nan=False)
    assert {b["name"]: b["status"] for b in report["bounds"]} == {
        "guarded-safe": "holds",
        "guarded-energy": "holds",
        "operator-calls": "vacuous",
        "guarded-calls": "vacuous",
    }
    page = render_html(report, {"x.png": b"\x89PNG"})
    assert "guarded-energy" in page and "MANUAL" in page


# -- end to end -------------------------------------------------------------------------


@pytest.mark.slow
def test_a_tiny_campaign_flies_the_executive_end_to_end(tmp_path: Path) -> None:
    text = (
        GOOD.replace("length_m: 1.0", "length_m: 0.6")
        .replace("[RSTAR, GUARDED, MANUAL]", "[RSTAR, GUARDED]")
        .replace("{name: clean}", "{name: noisy, dem_sigma_m: 0.02, drop_probability: 0.3}")
    )
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "from rstar_exec.cli import main; main()", "vv", "selectors"]
    done = subprocess.run(
        [*cmd, str(path), "--out", str(out)], capture_output=True, text=True, check=False
    )
    assert done.returncode in (0, 1), done.stderr
    report = json.loads((out / "report.json").read_text())
    assert [r["selector"] for r in report["runs"]] == ["RSTAR", "GUARDED"]
    for r in report["runs"]:
        folder = Path(r["folder"])
        assert (folder / "scenario.yaml").is_file() and (folder / "sequence.yaml").is_file()
        assert not r["failed"], r.get("error")
        assert r["distance_m"] > 0.3 and r["trace"]["d"]
        assert (folder / "exec" / "summary.json").is_file()
        assert "dem_noise" in (folder / "scenario.yaml").read_text()
    assert "SELECTOR_SET" in (Path(report["runs"][1]["folder"]) / "sequence.yaml").read_text()
    for name in ("report.html", "energy_vs_distance.png", "modes.png"):
        assert (out / name).stat().st_size > 1000
