"""The selectors' reward: each component by hand, the shipped weights, and bad files."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.errors import InputError
from rstar_exec.learn.reward import (
    COMPONENTS,
    RewardConfig,
    StepFacts,
    load_reward_config,
    reward,
    reward_components,
)

CFG = RewardConfig(
    version=1,
    label=1.0,
    tilt=0.5,
    tilt_scale_deg=10.0,
    tilt_threshold_deg=8.0,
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


@given(st.floats(8.0, 80.0), st.floats(8.0, 80.0))
def test_tilt_penalty_grows_with_the_angle(a, b):
    lo, hi = sorted((a, b))
    pen = [reward_components(StepFacts(0, t, 0.0, 0, 0, 0, 0, 0), CFG)[1] for t in (lo, hi)]
    assert pen[1] <= pen[0] <= 0.0


def test_label_must_be_a_sign():
    with pytest.raises(ValueError, match="label"):
        reward(StepFacts(2, 0, 0, 0, 0, 0, 0, 0), CFG)


def test_the_shipped_weights_load():
    cfg = load_reward_config()
    assert cfg.version == 1 and cfg.tilt_scale_deg > 0


def test_a_bad_reward_file_is_refused_with_its_line(tmp_path):
    bad = tmp_path / "reward.yaml"
    bad.write_text(
        "reward:\n  version: 1\n  label: 1.0\n  tilt: -2\n  tilt_scale_deg: 10.0\n"
        "  tilt_threshold_deg: 8.0\n  switch_per_kj: 0.2\n  progress_per_m: 2.0\n"
        "  roughness_s_per_m: 5.0\n  energy_per_kj_per_m: 0.1\n  extra: 1\n"
    )
    with pytest.raises(InputError) as err:
        load_reward_config(bad)
    lines = sorted(d.line for d in err.value.diagnostics)
    assert lines == [4, 11]
