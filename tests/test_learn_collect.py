"""Collection on the real PyBullet robot, and the tiny end-to-end collect -> fit -> evaluate.

Short courses (0.3 m, a few decisions) so that the chain runs in seconds; the full
collection and evaluation are benchmarks (benchmarks/collect_learn_dataset.sh).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rstar_exec.learn.collect import CollectSettings, plan_collection
from rstar_exec.learn.dataset import episode_files, load_dataset, load_episodes
from rstar_exec.learn.features import FEATURE_NAMES

RSTAR = [str(Path(sys.executable).with_name("rstar"))]
# two decisions per episode (the first state is the same everywhere: nothing sensed yet);
# three perturbed episodes (p = 1) take the other modes in turn
TINY = [
    "--scenarios", "train-shoal", "--length", "0.25", "--max-decisions", "2",
    "--seeds", "1", "--perturbed", "3", "--p", "1.0", "--quiet",
]  # fmt: skip


def rstar(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*RSTAR, *args], capture_output=True, text=True, timeout=300)


def test_the_plan_is_ordered_and_names_its_files():
    s = CollectSettings(scenarios=("a", "b"), seeds=2, perturbed=1)
    tasks = plan_collection(s)
    assert [t.episode for t in tasks] == list(range(8))
    assert [t.kind for t in tasks[:4]] == ["expert", "perturbed", "expert", "perturbed"]
    assert tasks[1].file_name == "ep-00001-a-perturbed-s1000.npz"
    assert all(t.kind != "autonomous" for t in tasks)
    assert len(plan_collection(s, q=object())) == 8  # autonomous=0 by default


def test_collect_fit_evaluate_end_to_end(tmp_path):
    data = tmp_path / "data"
    r = rstar("learn", "collect", "--out", str(data), *TINY)
    assert r.returncode == 0, r.stderr
    files = episode_files(data)
    assert len(files) == 4
    ts = load_dataset(data)
    assert ts.feature_names == FEATURE_NAMES and 5 <= len(ts) <= 8  # a step may end one early
    assert set(ts.C.tolist()) == {0, 1, 2, 3}  # every mode
    assert set(ts.kind.tolist()) == {"expert", "perturbed"}
    assert np.isfinite(ts.S).all() and ts.done[-1]
    ep = load_episodes(data)[0]
    assert ep.meta["scenario"] == "train-shoal" and ep.arrays["dem"].shape[1:] == (20, 18)
    assert (ep.arrays["label"] == 1).all()  # the expert drives permitted ground
    assert ep.meta["kind"] == "expert" and ep.arrays["C"].tolist() == [0, 0]

    # a rerun of the same collection runs nothing and rewrites nothing
    stamp = {p.name: p.stat().st_mtime_ns for p in files}
    again = rstar("learn", "collect", "--out", str(data), *TINY)
    assert again.returncode == 0 and "0 to run" in again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in episode_files(data)} == stamp
    # another collection into the same directory is refused, located
    other = rstar("learn", "collect", "--out", str(data), *TINY, "--perturbed", "2")
    assert other.returncode == 1 and "collection.json" in other.stderr

    # a killed run loses at most its running episode: delete one, the rerun writes it back
    files[-1].unlink()
    resumed = rstar("learn", "collect", "--out", str(data), *TINY)
    assert resumed.returncode == 0 and "1 to run" in resumed.stderr
    assert len(episode_files(data)) == 4

    model = tmp_path / "model.json"
    fit = rstar("learn", "fit", str(data), "--out", str(model), "--max-features", "3")
    assert fit.returncode == 0, fit.stderr
    report = tmp_path / "report"
    ev = rstar(
        "learn", "evaluate", str(model), "--out", str(report), "--scenarios", "test-logs",
        "--seeds", "1", "--length", "0.25", "--max-decisions", "2", "--quiet",
    )  # fmt: skip
    assert ev.returncode == 0, ev.stderr
    rep = json.loads((report / "report.json").read_text())
    assert (report / "report.html").is_file()
    assert {c["selector"] for c in rep["cells"]} == {"AC", "MC", "RSTAR"}


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--scheduler", "http://x:1"], "not a Dask scheduler address"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "not with --scheduler"),
        (["--wait-workers", "3"], "--scheduler only"),
        (["--scenarios", ","], "at least one scenario"),
    ],
)
def test_usage_errors(tmp_path, args, needle):
    r = rstar("learn", "collect", "--out", str(tmp_path / "d"), *args)
    assert r.returncode == 2 and needle in r.stderr
    assert not (tmp_path / "d").exists()


def test_an_unknown_scenario_is_refused_before_anything_is_written(tmp_path):
    r = rstar("learn", "collect", "--out", str(tmp_path / "d"), "--scenarios", "nope")
    assert r.returncode == 1 and "nope" in r.stderr
    assert not (tmp_path / "d").exists()
