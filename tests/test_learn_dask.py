"""`learn collect` and `learn evaluate` on a real Dask cluster on loopback.

Episodes are independent, so a cluster must give what one process gives: the same
episodes, array for array, and the same evaluation report. One worker process keeps the
test inside the 2-core budget; the scheduler, the worker and the client are all real.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from loopback_cluster import loopback_cluster

from rstar_exec.learn.dataset import episode_files, load_episodes

RSTAR = [str(Path(sys.executable).with_name("rstar"))]
TINY = [
    "--scenarios", "train-shoal", "--length", "0.25", "--max-decisions", "2",
    "--seeds", "1", "--perturbed", "1", "--p", "1.0", "--quiet",
]  # fmt: skip
EVAL = [
    "--scenarios", "test-logs", "--seeds", "1", "--length", "0.25",
    "--max-decisions", "2", "--quiet",
]  # fmt: skip


def rstar(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*RSTAR, *args], capture_output=True, text=True, timeout=300)


def _cells(report: Path) -> list:
    return json.loads((report / "report.json").read_text())["cells"]


@pytest.mark.slow  # ~35 s of PyBullet on two paths; the default run keeps tests/test_vv_dask.py
def test_a_cluster_collects_and_evaluates_what_one_process_does(tmp_path: Path) -> None:
    local, remote = tmp_path / "local", tmp_path / "remote"
    assert rstar("learn", "collect", "--out", str(local), *TINY).returncode == 0
    model = tmp_path / "model.json"
    fit = rstar("learn", "fit", str(local), "--out", str(model), "--max-features", "2")
    assert fit.returncode == 0, fit.stderr
    here = rstar("learn", "evaluate", str(model), "--out", str(tmp_path / "ev-local"), *EVAL)
    assert here.returncode == 0, here.stderr
    with loopback_cluster(1) as cluster:
        address = cluster.scheduler_address
        got = rstar("learn", "collect", "--out", str(remote), *TINY, "--scheduler", address)
        ev = rstar(
            "learn", "evaluate", str(model), "--out", str(tmp_path / "ev-remote"), *EVAL,
            "--scheduler", address,
        )  # fmt: skip
    assert got.returncode == 0, got.stderr
    assert ev.returncode == 0, ev.stderr
    assert [p.name for p in episode_files(remote)] == [p.name for p in episode_files(local)]
    for a, b in zip(load_episodes(local), load_episodes(remote), strict=True):
        assert a.arrays.keys() == b.arrays.keys()
        for key in a.arrays:
            np.testing.assert_array_equal(a.arrays[key], b.arrays[key], err_msg=key)
    assert _cells(tmp_path / "ev-remote") == _cells(tmp_path / "ev-local")


def test_an_unreachable_scheduler_is_one_clear_line_and_writes_nothing(tmp_path: Path) -> None:
    model = tmp_path / "model.json"
    shipped = Path(__file__).resolve().parents[1] / "rstar_exec/learn/data/dataset-small"
    fit = rstar("learn", "fit", str(shipped), "--out", str(model), "--max-features", "1")
    assert fit.returncode == 0, fit.stderr
    t0 = time.perf_counter()
    r = rstar(
        "learn", "evaluate", str(model), "--out", str(tmp_path / "ev"), *EVAL,
        "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1",
    )  # fmt: skip
    took = time.perf_counter() - t0
    assert r.returncode == 1, r.stderr
    assert "cannot reach the Dask scheduler tcp://127.0.0.1:1" in r.stderr
    assert "after 1 s" in r.stderr  # the timeout given, not the default 10 s
    assert took < 10.0  # gave up on the given timeout (generous for a loaded machine)
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "ev").exists()
    both = rstar(
        "learn", "evaluate", str(model), "--out", str(tmp_path / "ev"), *EVAL,
        "--workers", "2", "--scheduler", "tcp://127.0.0.1:1",
    )  # fmt: skip
    assert both.returncode == 2 and "not with --scheduler" in both.stderr
    alone = rstar(
        "learn", "evaluate", str(model), "--out", str(tmp_path / "ev"), *EVAL,
        "--connect-timeout", "1",
    )  # fmt: skip
    assert alone.returncode == 2 and "--connect-timeout applies to --scheduler only" in alone.stderr
    assert not (tmp_path / "ev").exists()
