"""The selectors' reward: each component by hand, the shipped weights, and bad files."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.errors import InputError
from rstar_exec.learn.reward import (
    COMPONENTS,
    XI_MIN_M,
    RewardConfig,
    StepFacts,
    load_reward_config,
    reward,
    reward_components,
    step_facts,
)

CFG = RewardConfig(
    version=2,
    label=1.0,
    tilt=0.5,
    tilt_scale_deg=10.0,
    tilt_threshold_deg=8.0,
    tilt_clip_deg=30.0,
    switch_per_kj=0.2,
    progress_per_m=2.0,
    roughness_s_per_m=5.0,
    energy_per_kj_per_m=0.1,
)


def test_every_component_by_hand():
    step = StepFacts(
        label=-1,
        pitch_deg=20.0,  # above the 8° threshold: 0.5 · (e² − 1)
        roll_deg=-5.0,  # below it: 0
        transition_j=1500.0,  # 0.2 · 1.5
        progress_m=0.1,  # 2 · 0.1
        lateral_speed=0.03,
        vertical_speed=0.04,  # 5 · 0.05
        cost_j_per_m=2640.0,  # 0.1 · 2.64
    )
    got = reward_components(step, CFG)
    expected = (-1.0, -0.5 * (math.e**2 - 1), -0.3, 0.2, -0.25, -0.264)
    assert len(got) == len(COMPONENTS)
    for g, e in zip(got, expected, strict=True):
        assert g == pytest.approx(e, rel=1e-12)
    assert reward(step, CFG) == pytest.approx(sum(expected), rel=1e-12)


@given(st.floats(-8.0, 8.0))
def test_no_tilt_penalty_inside_the_threshold(theta):
    step = StepFacts(0, theta, theta, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert reward(step, CFG) == 0.0


@given(st.floats(8.0, 180.0), st.floats(8.0, 180.0))
def test_tilt_penalty_grows_with_the_angle(a, b):
    lo, hi = sorted((a, b))
    pen = [reward_components(StepFacts(0, t, 0.0, 0, 0, 0, 0, 0), CFG)[1] for t in (lo, hi)]
    assert pen[1] <= pen[0] <= 0.0


@given(st.floats(30.0, 180.0), st.floats(30.0, 180.0))
def test_tilt_penalty_is_flat_past_the_clip(pitch, roll):
    # upside down costs what the tip-over angle costs: 0.5 · (e³ − 1) per axis
    got = reward_components(StepFacts(0, pitch, -roll, 0, 0, 0, 0, 0), CFG)[1]
    assert got == pytest.approx(-2 * 0.5 * math.expm1(3.0), rel=1e-12)


def test_the_clip_must_lie_above_the_threshold():
    with pytest.raises(ValueError, match="tilt_clip_deg"):
        CFG.model_validate({**CFG.model_dump(), "tilt_clip_deg": 8.0})


def test_label_must_be_a_sign():
    with pytest.raises(ValueError, match="label"):
        reward(StepFacts(2, 0, 0, 0, 0, 0, 0, 0), CFG)


def test_the_shipped_weights_load():
    cfg = load_reward_config()
    assert cfg.version == 2 and cfg.tilt_threshold_deg < cfg.tilt_clip_deg <= 30.0


def test_a_bad_reward_file_is_refused_with_its_line(tmp_path):
    bad = tmp_path / "reward.yaml"
    bad.write_text(
        "reward:\n  version: 2\n  label: 1.0\n  tilt: -2\n  tilt_scale_deg: 10.0\n"
        "  tilt_threshold_deg: 8.0\n  tilt_clip_deg: 30.0\n  switch_per_kj: 0.2\n"
        "  progress_per_m: 2.0\n  roughness_s_per_m: 5.0\n  energy_per_kj_per_m: 0.1\n  extra: 1\n"
    )
    with pytest.raises(InputError) as err:
        load_reward_config(bad)
    lines = sorted(d.line for d in err.value.diagnostics)
    assert lines == [4, 12]


def test_a_version_1_file_is_refused(tmp_path):
    old = tmp_path / "reward.yaml"
    old.write_text(
        "reward:\n  version: 1\n  label: 1.0\n  tilt: 0.05\n  tilt_scale_deg: 10.0\n"
        "  tilt_threshold_deg: 8.0\n  switch_per_kj: 0.2\n  progress_per_m: 2.0\n"
        "  roughness_s_per_m: 5.0\n  energy_per_kj_per_m: 0.1\n"
    )
    with pytest.raises(InputError) as err:
        load_reward_config(old)
    said = {(d.line, d.message) for d in err.value.diagnostics}
    assert (2, "reward.version: 1 is not one of 2") in said  # the version line, what is read


def test_step_facts_by_hand():
    names = ("pitch_rad", "roll_rad", "lateral_speed_mps", "vertical_speed_mps", "x")
    trace = np.array([[0.1, -0.2, 0.03, -0.01, 9.0], [-0.3, 0.0, -0.01, 0.03, 9.0]])
    f = step_facts(
        label=1, trace=trace, names=names, transition_j=5.0, progress_m=0.2, mobility_j=100.0
    )
    assert f.pitch_deg == pytest.approx(math.degrees(0.2))
    assert f.roll_deg == pytest.approx(math.degrees(0.1))
    assert (f.lateral_speed, f.vertical_speed) == pytest.approx((0.02, 0.02))
    assert f.cost_j_per_m == pytest.approx(500.0) and f.transition_j == 5.0
    # no trace, no odometry: level and still, the J/m taken over XI_MIN_M
    g = step_facts(
        label=-1,
        trace=np.zeros((0, 5)),
        names=names,
        transition_j=0.0,
        progress_m=float("nan"),
        mobility_j=3.0,
    )
    assert (g.pitch_deg, g.roll_deg, g.progress_m) == (0.0, 0.0, 0.0)
    assert g.cost_j_per_m == pytest.approx(3.0 / XI_MIN_M)
