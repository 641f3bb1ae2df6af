"""The records between collection and the learners refuse inconsistent data."""

from __future__ import annotations

import numpy as np
import pytest

from rstar_exec.learn.transitions import EpisodeSteps, TransitionSet


def _fields(n: int = 3, **over: object) -> dict[str, object]:
    base: dict[str, object] = dict(
        feature_names=["a", "b"],
        modes=["DRIVE", "WALK"],
        reward_names=["label", "progress"],
        S=np.arange(2 * n, dtype=float).reshape(n, 2),
        S_next=np.ones((n, 2)),
        C=[0, 1, 0][:n],
        R=np.ones(n),
        reward_components=np.zeros((n, 2)),
        done=[False] * (n - 1) + [True],
        episode=[0] * n,
        scenario=["train-pallet"] * n,
        kind=["expert"] * n,
        dictionary_sha256="d" * 64,
        graph_sha256="g" * 64,
    )
    base.update(over)
    return base


def test_a_valid_set_is_frozen_and_keeps_its_rows() -> None:
    t = TransitionSet.build(**_fields())
    assert len(t) == 3 and t.feature_names == ("a", "b") and t.C.tolist() == [0, 1, 0]
    with pytest.raises(ValueError):
        t.S[0, 0] = 5.0  # read-only


@pytest.mark.parametrize(
    ("over", "words"),
    [
        ({"S": np.zeros((3, 3))}, "one column per feature"),
        ({"C": [0, 2, 0]}, "mode index out of"),
        ({"R": [1.0, np.nan, 0.0]}, "rewards must be finite"),
        ({"S": np.full((3, 2), np.nan)}, "features must be finite"),
        ({"kind": ["expert", "guess", "expert"]}, "unknown episode kind 'guess'"),
        ({"done": [True, False]}, "done must have one value per row"),
        ({"reward_components": np.zeros((3, 1))}, "reward_components must be"),
    ],
)
def test_inconsistent_sets_are_refused(over: dict[str, object], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        TransitionSet.build(**_fields(**over))


def test_episode_steps_need_equal_lengths_and_every_array() -> None:
    arrays = dict(
        x_m=[0.1, 0.2],
        time_s=[2.0, 4.0],
        duration_s=[2.0, 2.0],
        energy_j=[3.0, 3.0],
        mode=["DRIVE", "DRIVE"],
        abs_pitch_deg=[0.5, 0.4],
        abs_roll_deg=[0.1, 0.2],
        abs_torque_nm=[40.0, 41.0],
        fault=["", ""],
    )
    e = EpisodeSteps.build("test-logs", 3, "expert", "MC", True, **arrays)
    assert e.completed and e.mode.tolist() == ["DRIVE", "DRIVE"]
    with pytest.raises(ValueError, match="same length"):
        EpisodeSteps.build("test-logs", 3, "expert", "MC", True, **{**arrays, "x_m": [0.1]})
    with pytest.raises(ValueError, match="exactly"):
        EpisodeSteps.build("test-logs", 3, "expert", "MC", True, **{**arrays, "extra": [1, 2]})
