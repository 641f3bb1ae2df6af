"""Campaigns: shipped ones load; malformed ones are refused, located, by the CLI too."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.errors import InputError
from vv.campaign import CAMPAIGN_DIR, load_campaign, shipped_campaigns

RSTAR = str(Path(os.environ.get("VIRTUAL_ENV", "/work/venv")) / "bin" / "rstar")
GOOD = (CAMPAIGN_DIR / "ci-smoke.yaml").read_text()


def test_shipped_campaigns_load() -> None:
    assert {"fig8-noise", "slip-recovery", "ci-smoke"} <= set(shipped_campaigns())
    for name in shipped_campaigns():
        lc = load_campaign(name)
        assert lc.campaign.campaign == name and len(lc.sha256) == 64
    fig8 = load_campaign("fig8-noise").campaign
    assert [(leg.mode, leg.distance_m) for leg in fig8.reference[:2]] == [
        ("DRIVE", 0.7),
        ("INCHWORM", 0.5),
    ]
    assert fig8.runs == 10_000


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "c.yaml"
    p.write_text(text)
    return p


CASES = {
    "unknown-policy-label": (
        GOOD.replace("policies: [rstar]\n    energy", "policies: [rstr]\n    energy", 1),
        "campaign-unknown-name",
        "[rstr]",
    ),
    "unknown-noise-level": (
        GOOD.replace("noise_levels: [none]", "noise_levels: [quiet]"),
        "campaign-unknown-name",
        "[quiet]",
    ),
    "duplicate-label": (
        GOOD.replace("label: mab", "label: rstar"),
        "campaign-duplicate",
        "- label: rstar\n    policy: {name: mab",
    ),
    "unknown-policy-name": (
        GOOD.replace("{name: mab,", "{name: greedy,"),
        "campaign-schema",
        "{name: greedy",
    ),
    "negative-runs": (GOOD.replace("runs: 200", "runs: -1"), "campaign-schema", "runs: -1"),
    "extra-key": (GOOD.replace("runs: 200", "runs: 200\nwarp: 9"), "campaign-schema", "warp: 9"),
    "bad-mode": (
        GOOD.replace("{mode: DRIVE, distance_m: 0.7}", "{mode: FLY, distance_m: 0.7}", 1),
        "campaign-schema",
        "FLY",
    ),
    "missing-rstar-param": (
        GOOD.replace("alpha: 0.1, ", ""),
        "campaign-policy-params",
        "policy: {name: rstar",
    ),
    "unknown-scenario": (
        GOOD.replace("scenario: flat", "scenario: mars"),
        "campaign-scenario",
        "scenario: mars",
    ),
    "too-large": (
        GOOD.replace(
            "loop: {chunk_runs: 50,", "loop: {chunk_runs: 20000, max_steps_per_leg: 2000,"
        ),
        "campaign-too-large",
        "loop:",
    ),
    "too-many-runs": (
        GOOD.replace("runs: 200", "runs: 9000000"),
        "campaign-too-large",
        "runs: 9000000",
    ),
    "alias": (GOOD.replace("scenario: flat", "scenario: &s flat"), "yaml-alias", "&s"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_malformed_campaign_is_refused_at_its_line(tmp_path: Path, case: str) -> None:
    text, rule, marker = CASES[case]
    assert text != GOOD
    p = _write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_campaign(p)
    first_marker_line = text[: text.index(marker)].count("\n") + 1
    hits = [d for d in info.value.diagnostics if d.rule == rule]
    assert hits, info.value.diagnostics
    assert any(
        d.line in (first_marker_line, first_marker_line + marker.count("\n")) for d in hits
    ), hits


def test_campaign_with_a_bad_scenario_file_points_into_the_scenario(tmp_path: Path) -> None:
    (tmp_path / "mine.yaml").write_text("scenario: mine\nlength_m: 0\n")
    p = _write(tmp_path, GOOD.replace("scenario: flat", "scenario: mine.yaml"))
    with pytest.raises(InputError) as info:
        load_campaign(p)
    assert all(d.path.endswith("mine.yaml") for d in info.value.diagnostics)


@pytest.mark.parametrize("case", ["negative-runs", "unknown-policy-label"])
def test_cli_refuses_a_malformed_campaign_and_writes_nothing(tmp_path: Path, case: str) -> None:
    p = _write(tmp_path, CASES[case][0])
    out = tmp_path / "out"
    proc = subprocess.run(
        [RSTAR, "vv", "run", str(p), "--out", str(out)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 1
    assert f"{p}:" in proc.stderr and CASES[case][1] in proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    assert not out.exists()


def test_cli_refuses_an_unknown_campaign_name(tmp_path: Path) -> None:
    proc = subprocess.run(
        [RSTAR, "vv", "run", "no-such-campaign", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1 and "campaign-unknown" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "o").exists()


def test_cli_refuses_a_campaign_whose_scenario_is_malformed(tmp_path: Path) -> None:
    scen = tmp_path / "mine.yaml"
    scen.write_text("scenario: mine\nlength_m: 5.0\nsurfaces: {}\nsegments: []\nwind: 3\n")
    p = _write(tmp_path, GOOD.replace("scenario: flat", "scenario: mine.yaml"))
    proc = subprocess.run(
        [RSTAR, "vv", "run", str(p), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1
    assert f"{scen}:5:1: error[scenario-schema]" in proc.stderr  # the extra key, located
    assert "Traceback" not in proc.stderr and not (tmp_path / "out").exists()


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
    "FLY",
    "&a x",
    "*a",
    "!!python/object x",
    "1:30",
    "999999999999999999999",
    "-0.0",
]


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_mutated_campaigns_are_refused_cleanly_or_load(tmp_path_factory, data) -> None:
    lines = GOOD.splitlines()
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(lines) - 1))
        line = lines[i]
        if ":" in line:
            head = line.split(":", 1)[0]
            lines[i] = f"{head}: {data.draw(st.sampled_from(TOKENS))}"
    p = tmp_path_factory.mktemp("m") / "c.yaml"
    p.write_text("\n".join(lines) + "\n")
    try:
        load_campaign(p)
    except InputError as exc:
        assert exc.diagnostics and all(d.line >= 1 for d in exc.diagnostics)


def test_partial_lower_bounds_are_refused(tmp_path: Path) -> None:
    p = _write(
        tmp_path, GOOD.replace("scenario: flat", "scenario: flat\nlower_bounds: {DRIVE: 30.0}")
    )
    with pytest.raises(InputError) as info:
        load_campaign(p)
    (d,) = info.value.diagnostics
    assert d.rule == "campaign-lower-bounds" and "INCHWORM" in d.message and d.line == 12
