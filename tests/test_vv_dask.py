"""`vv run` on Dask: real multi-process clusters on loopback, and every way it can go wrong."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from loopback_cluster import loopback_cluster

from vv.campaign import load_campaign
from vv.report import build_report
from vv.runner import check_scheduler_address, run_campaign
from vv.versions import mismatches, package_versions

RSTAR = str(Path(os.environ.get("VIRTUAL_ENV", "/work/venv")) / "bin" / "rstar")
SMOKE = load_campaign("ci-smoke")


def _rstar(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([RSTAR, *args], capture_output=True, text=True, timeout=timeout)


def _without_versions(report: dict) -> dict:
    return {k: v for k, v in report.items() if k != "versions"}


def test_a_two_process_cluster_gives_the_local_results_bit_for_bit(tmp_path: Path) -> None:
    local = build_report(run_campaign(SMOKE, runs=24, workers=1))
    with loopback_cluster(2) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        result = run_campaign(SMOKE, runs=24, scheduler=address)
        remote = build_report(result)
        proc = _rstar(
            "vv", "run", "ci-smoke", "--runs", "24", "--scheduler", address,
            "--out", str(tmp_path / "dask"),
        )  # fmt: skip
    assert json.dumps(_without_versions(local)) == json.dumps(_without_versions(remote))
    assert remote["versions"]["dask"] and remote["versions"]["distributed"]
    assert "dask" not in local["versions"]
    assert proc.returncode == 0, proc.stderr
    written = json.loads((tmp_path / "dask" / "report.json").read_text())
    assert _without_versions(written) == _without_versions(local)


@pytest.mark.parametrize(
    "address",
    ["http://127.0.0.1:8786", "https://dask.example.org/", "tcp://127.0.0.1", "tcp://:8786",
     "127.0.0.1:port", "tcp://127.0.0.1:70000"],
)  # fmt: skip
def test_an_address_that_is_not_a_dask_scheduler_is_a_usage_error(
    tmp_path: Path, address: str
) -> None:
    with pytest.raises(ValueError, match="not a Dask scheduler address"):
        check_scheduler_address(address)
    proc = _rstar("vv", "run", "ci-smoke", "--scheduler", address, "--out", str(tmp_path / "o"))
    assert proc.returncode == 2, proc.stderr
    assert "not a Dask scheduler address" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "localhost:8786", "tls://h:1"])
def test_dask_addresses_are_accepted(address: str) -> None:
    assert check_scheduler_address(address) == address


SCHEDULER = textwrap.dedent(
    """
    import asyncio, sys
    from distributed import Scheduler
    async def main():
        async with Scheduler(host="127.0.0.1", port=0, dashboard_address=None) as s:
            print(s.address, flush=True)
            await asyncio.sleep(120)
    asyncio.run(main())
    """
)


def test_a_scheduler_without_workers_is_reported_after_the_wait(tmp_path: Path) -> None:
    sched = subprocess.Popen(
        [sys.executable, "-c", SCHEDULER], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
        text=True,
    )  # fmt: skip
    try:
        assert sched.stdout is not None
        address = sched.stdout.readline().strip()
        assert address.startswith("tcp://127.0.0.1:")
        started = time.monotonic()
        proc = _rstar(
            "vv", "run", "ci-smoke", "--runs", "4", "--scheduler", address,
            "--wait-workers", "1.5", "--out", str(tmp_path / "o"), timeout=60,
        )  # fmt: skip
        waited = time.monotonic() - started
    finally:
        sched.kill()
        sched.wait()
    assert proc.returncode == 1, proc.stderr
    assert f"no workers joined scheduler {address} in 1.5 s" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert waited < 50  # bounded by the wait, not the campaign (which never ran)
    assert not (tmp_path / "o").exists()


def test_wait_workers_without_a_scheduler_is_a_usage_error() -> None:
    proc = _rstar("vv", "run", "ci-smoke", "--wait-workers", "3")
    assert proc.returncode == 2 and "--wait-workers applies to --scheduler only" in proc.stderr


def test_version_mismatches_are_named_by_worker_and_package() -> None:
    mine = {"python": "3.11.9", "rstar-exec": "0.1.0", "numpy": "2.1.0", "pybullet": "3.2.7"}
    same = dict(mine, python="3.11.2")  # the same minor release of Python is the same
    other = dict(mine, numpy="1.26.4", pybullet=None)
    assert mismatches(mine, {"tcp://a:1": same}) == []
    assert mismatches(mine, {"tcp://b:2": other, "tcp://a:1": same}) == [
        "tcp://b:2: numpy 1.26.4 (client: 2.1.0)",
        "tcp://b:2: pybullet missing (client: 3.2.7)",
    ]
    assert mismatches(mine, {"tcp://c:3": dict(mine, python="3.12.1")}) == [
        "tcp://c:3: python 3.12.1 (client: 3.11.9)"
    ]


def test_a_worker_with_another_rstar_exec_is_refused(tmp_path: Path) -> None:
    # A real worker process whose rstar-exec metadata says 9.9.9 (a dist-info first on its
    # path, as a different install would put it): the client refuses before running.
    fake = tmp_path / "site" / "rstar_exec-9.9.9.dist-info"
    fake.mkdir(parents=True)
    (fake / "METADATA").write_text("Metadata-Version: 2.1\nName: rstar-exec\nVersion: 9.9.9\n")
    sched = subprocess.Popen(
        [sys.executable, "-c", SCHEDULER], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
        text=True,
    )  # fmt: skip
    worker = None
    try:
        assert sched.stdout is not None
        address = sched.stdout.readline().strip()
        env = dict(os.environ, PYTHONPATH=str(tmp_path / "site"))
        worker = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                address,
                "--nthreads",
                "1",
                "--no-dashboard",
            ],
            env=env,
            cwd=tmp_path,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )  # fmt: skip  (cwd: not the worktree, whose rstar_exec.egg-info would come first)
        proc = _rstar(
            "vv", "run", "ci-smoke", "--runs", "4", "--scheduler", address,
            "--wait-workers", "60", "--out", str(tmp_path / "o"), timeout=120,
        )  # fmt: skip
    finally:
        for p in (worker, sched):
            if p is not None:
                p.kill()
                p.wait()
    assert proc.returncode == 1, proc.stderr
    assert "other package versions" in proc.stderr
    assert f"rstar-exec 9.9.9 (client: {package_versions()['rstar-exec']})" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()
