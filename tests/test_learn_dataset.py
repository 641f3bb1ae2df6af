"""The dataset format: round trip of a hand-built episode, refusals located at the file."""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from rstar_exec.errors import InputError
from rstar_exec.learn.dataset import (
    encode_episode,
    episode_file_name,
    load_dataset,
    load_episodes,
    raw_dems,
    read_episode,
    rescore,
    write_episode,
)
from rstar_exec.learn.episode import EpisodeResult, StepRecord
from rstar_exec.learn.features import FEATURE_NAMES, FEATURES_VERSION, features
from rstar_exec.learn.reward import COMPONENTS, load_reward_config
from rstar_exec.learn.transitions import EpisodeSteps
from rstar_exec.sim.observation import CHANNELS, Observation

MODES = ("DRIVE", "INCHWORM", "SCULL", "WALK")


def _obs(k: int) -> Observation:
    dem = np.full((20, 18), 0.01 * k)
    dem[15:, :] = np.nan
    return Observation.build(
        np.arange(3) * 0.1,
        np.full((3, len(CHANNELS)), 0.1 * k),
        mode="DRIVE",
        posture="DRIVE_STANCE",
        time_in_mode_s=2.0 * k,
        dem=dem,
        dem_truth=np.zeros((20, 18)),
        dem_hidden=np.zeros((20, 18), bool),
    )


def _result(n: int = 3, scenario: str = "train-shoal") -> EpisodeResult:
    recs = []
    for k in range(n):
        o0, o1 = _obs(k), _obs(k + 1)
        comps = tuple(float(i + k) for i in range(len(COMPONENTS)))
        recs.append(
            StepRecord(
                S=features(o0),
                C=k % 4,
                components=comps,
                R=sum(comps),
                S_next=features(o1),
                done=k == n - 1,
                label=1,
                fault="stuck" if k == n - 1 else "",
                position_m=0.1 * (k + 1),
                progress_m=0.1,
                energy_j=3.0,
                transition_j=0.0,
                duration_s=2.0,
                observation=o1,
            )
        )
    steps = EpisodeSteps.build(
        scenario,
        7,
        "expert",
        "MC",
        False,
        x_m=[0.1 * (k + 1) for k in range(n)],
        time_s=[2.0 * (k + 1) for k in range(n)],
        duration_s=[2.0] * n,
        energy_j=[3.0] * n,
        mode=["DRIVE"] * n,
        abs_pitch_deg=[1.0] * n,
        abs_roll_deg=[0.5] * n,
        abs_torque_nm=[10.0] * n,
        fault=[""] * (n - 1) + ["stuck"],
    )
    return EpisodeResult(recs, steps, False)


def _bytes(result: EpisodeResult, episode: int = 0, **over) -> bytes:
    kw = dict(
        episode=episode,
        seed=7,
        kind="expert",
        feature_names=FEATURE_NAMES,
        features_version=FEATURES_VERSION,
        modes=MODES,
        reward_names=COMPONENTS,
        dictionary_sha256="d" * 64,
        graph_sha256="g" * 64,
    )
    kw.update(over)
    return encode_episode(result, **kw)


def _write(tmp_path, result=None, episode=0, **over):
    name = episode_file_name(episode, "train-shoal", "expert", 7)
    return write_episode(tmp_path, name, _bytes(result or _result(), episode, **over))


def test_round_trip(tmp_path):
    r = _result()
    _write(tmp_path, r, 0)
    _write(tmp_path, _result(2), 1)
    ts = load_dataset(tmp_path)
    assert len(ts) == 5 and ts.feature_names == FEATURE_NAMES and ts.modes == MODES
    np.testing.assert_array_equal(ts.S[:3], np.array([x.S for x in r.records]))
    np.testing.assert_array_equal(ts.C[:3], [0, 1, 2])
    assert ts.done.tolist() == [False, False, True, False, True]
    assert ts.episode.tolist() == [0, 0, 0, 1, 1]
    assert set(ts.kind.tolist()) == {"expert"} and ts.dictionary_sha256 == "d" * 64
    np.testing.assert_allclose(ts.R, ts.reward_components.sum(axis=1))
    kept = load_dataset(tmp_path, reward="as-collected")
    np.testing.assert_array_equal(kept.R[:3], [x.R for x in r.records])
    dem, truth, hidden = raw_dems(tmp_path)
    assert dem.shape == (5, 20, 18) and np.isnan(dem[0, 15:]).all() and hidden.dtype == bool
    ep = load_episodes(tmp_path)[0]
    assert ep.arrays["dem_missing"][0, 16, 0] and not ep.arrays["dem_missing"][0, 0, 0]
    off = ep.arrays["trace_offsets"]
    assert off.tolist() == [0, 3, 6, 9] and ep.arrays["trace"].shape == (9, len(CHANNELS))
    steps = ep.steps
    assert steps.scenario == "train-shoal" and steps.fault.tolist()[-1] == "stuck"
    assert ep.meta["selector"] == "MC" and ep.meta["completed"] is False


SHIPPED = Path(__file__).parents[1] / "rstar_exec/learn/data/dataset-small"


def test_a_rescore_under_the_collection_reward_gives_back_the_stored_one():
    # the shipped set was collected under the shipped reward (format 2, tilt clipped)
    for ep in load_episodes(SHIPPED):
        R, comps = rescore(ep, load_reward_config())
        np.testing.assert_allclose(R, ep.arrays["R"], rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(comps, ep.arrays["reward_components"], rtol=1e-6, atol=1e-8)


def test_the_load_scores_every_row_with_the_reward_it_is_given():
    stored, now = load_dataset(SHIPPED, reward="as-collected"), load_dataset(SHIPPED)
    np.testing.assert_allclose(now.R, stored.R, rtol=1e-6, atol=1e-8)
    cfg = load_reward_config()
    heavier = cfg.model_copy(update={"progress_per_m": 2.0 * cfg.progress_per_m})
    moved = load_dataset(SHIPPED, reward=heavier)
    k = COMPONENTS.index("progress")
    assert np.abs(stored.reward_components[:, k]).max() > 0.1  # the set makes progress
    np.testing.assert_allclose(
        moved.reward_components[:, k], 2.0 * stored.reward_components[:, k], rtol=1e-9, atol=1e-12
    )
    others = [i for i in range(len(COMPONENTS)) if i != k]
    np.testing.assert_allclose(
        moved.reward_components[:, others],
        stored.reward_components[:, others],
        rtol=1e-6,
        atol=1e-8,
    )
    np.testing.assert_allclose(moved.R, moved.reward_components.sum(axis=1), rtol=1e-9, atol=1e-9)


def _diag(tmp_path) -> str:
    with pytest.raises(InputError) as exc:
        load_dataset(tmp_path)
    return "\n".join(d.format() for d in exc.value.diagnostics)


def test_empty_and_missing(tmp_path):
    assert "dataset-empty" in _diag(tmp_path)
    assert "dataset-unreadable" in _diag(tmp_path / "nope")


def test_a_truncated_file_is_located(tmp_path):
    p = _write(tmp_path)
    p.write_bytes(p.read_bytes()[:200])
    text = _diag(tmp_path)
    assert str(p) in text and "dataset-format" in text


def test_a_foreign_npz_and_a_newer_version(tmp_path):
    p = tmp_path / episode_file_name(0, "train-shoal", "expert", 7)
    buf = io.BytesIO()
    np.savez(buf, meta=np.frombuffer(b'{"format": "other"}', np.uint8))
    p.write_bytes(buf.getvalue())
    assert "dataset-foreign" in _diag(tmp_path)
    raw = io.BytesIO()
    np.savez(raw, meta=np.frombuffer(b'{"format": "rstar-learn-episode", "version": 9}', np.uint8))
    p.write_bytes(raw.getvalue())
    assert "dataset-version" in _diag(tmp_path)


def test_a_pickled_array_is_refused_not_unpickled(tmp_path):
    p = tmp_path / episode_file_name(0, "train-shoal", "expert", 7)
    with zipfile.ZipFile(p, "w") as z:
        buf = io.BytesIO()
        np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
        z.writestr("meta.npy", buf.getvalue())
    assert "dataset-format" in _diag(tmp_path)


def test_mixed_setups_and_duplicate_episodes(tmp_path):
    _write(tmp_path, episode=0)
    _write(tmp_path, episode=1, graph_sha256="h" * 64)
    assert "dataset-mixed" in _diag(tmp_path) and "graph_sha256" in _diag(tmp_path)
    os.unlink(tmp_path / episode_file_name(1, "train-shoal", "expert", 7))
    dup = tmp_path / episode_file_name(0, "train-shoal", "perturbed", 7)
    dup.write_bytes(_bytes(_result(), 0))
    assert "also in" in _diag(tmp_path)


def test_a_fifo_is_not_read(tmp_path):
    p = tmp_path / episode_file_name(0, "train-shoal", "expert", 7)
    os.mkfifo(p)
    with pytest.raises(InputError) as exc:
        read_episode(p)
    assert "dataset-unreadable" in exc.value.diagnostics[0].format()
