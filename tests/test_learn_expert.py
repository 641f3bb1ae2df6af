"""The expert: hand-built profiles, shipped plans, its sequence through `rstar validate`."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.learn.expert import (
    Figures,
    _merge_short_runs,
    load_expert_config,
    plan_course,
    window_figures,
)
from rstar_exec.sim.scenario import load_scenario

RSTAR = [str(Path(sys.executable).with_name("rstar"))]
CFG = load_expert_config()
GRAPH = load_graph()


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


def test_within_applies_the_margin():
    cap = CFG.modes["DRIVE"]
    assert Figures(CFG.margin * cap.rise_m, 0, 0, 0).within(cap, CFG.margin)
    assert not Figures(cap.rise_m, 0, 0, 0).within(cap, CFG.margin)


def test_short_runs_merge_into_the_mode_before_when_it_is_permitted():
    allp = ("DRIVE", "WALK")
    modes = ["DRIVE", "DRIVE", "WALK", "DRIVE", "DRIVE"]
    assert _merge_short_runs(modes, [allp] * 5, 3) == ["DRIVE"] * 5
    only = [allp, allp, ("WALK",), allp, allp]
    assert _merge_short_runs(modes, only, 3)[2] == "WALK"


def test_the_shoal_is_driven_and_the_pallet_is_impassable_today():
    shoal = plan_course(load_scenario("train-shoal"), GRAPH)
    assert {p.mode for p in shoal.pieces} == {"DRIVE"}
    assert shoal.impassable_from() is None and not shoal.dangerous(2.0, "DRIVE")
    pallet = plan_course(load_scenario("train-pallet"), GRAPH)
    stop = pallet.impassable_from()
    # the pallet's edge at 1.5 m is 0.9 m ahead of the body (front wheels 0.6 m + a
    # look-ahead of 0.4 m, a piece of 0.2 m): impassable from body position 0.4 m
    assert stop == pytest.approx(0.4)
    assert pallet.dangerous(1.0, "DRIVE") and pallet.dangerous(1.0, "WALK")
    assert pallet.mode_at(0.0) == "DRIVE" and not pallet.dangerous(0.0, "DRIVE")


def test_manual_sequence_is_accepted_by_rstar_validate(tmp_path):
    out = tmp_path / "manual-shoal.yaml"
    cmd = [*RSTAR, "learn", "manual-sequence", "train-shoal"]
    r = subprocess.run([*cmd, "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "train-shoal: DRIVE 0.0-4.6 m" in r.stdout
    text = out.read_text()
    assert text.count("cmd: SET_DISTANCE_GOAL") == 23 and "GOTO_POSTURE" in text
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
    out = tmp_path / "manual-pallet.yaml"
    r = subprocess.run(
        [*RSTAR, "learn", "manual-sequence", "train-pallet"] + ["--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "impassable from 0.40 m" in r.stdout
    assert out.read_text().count("cmd: SET_DISTANCE_GOAL") == 2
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
