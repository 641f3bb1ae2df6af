"""Run a campaign: every (policy, noise level) cell, in chunks, locally or on Dask.

Runs are cut into chunks of ``loop.chunk_runs`` consecutive run indices; a task is one
chunk of every cell (its worlds are built once and read by each cell) and is a pure
function of the campaign and its indices (world seeds come from the run index alone,
``vv.worlds``), so results do not depend on the number of
workers, the executor or the order tasks finish in: they are merged in task order.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np

from rstar_exec.errors import ConfigError, RstarError
from rstar_exec.sim.noise import NoiseLevel
from rstar_exec.sim.scenario import Scenario
from vv.bounds import BoundResult, evaluate_bounds
from vv.campaign import Campaign, LoadedCampaign, PolicyEntry
from vv.loop import initial_lower_bounds, traverse_batch, traverse_scalar_traced
from vv.summary import ChunkSummary, envelope_levels, merge, summarise
from vv.versions import mismatches, package_versions
from vv.worlds import chunk_worlds, shipped_graph

Progress = Callable[[int, int], None]


@dataclass(frozen=True, slots=True)
class Task:
    """One chunk: runs ``[start, stop)`` of every cell, on worlds built once."""

    campaign: Campaign
    scenario: Scenario
    start: int
    stop: int
    scalar: bool = False  # the plain loop, one run at a time (any plant of make_plant)


@dataclass(frozen=True, slots=True)
class CampaignResult:
    """Everything a report shows: the cells' merged summaries and the bound verdicts."""

    loaded: LoadedCampaign
    campaign: Campaign
    cells: tuple[tuple[PolicyEntry, NoiseLevel], ...]
    summaries: tuple[ChunkSummary, ...]
    bounds: tuple[BoundResult, ...]
    c_lo: float
    c_hi: float
    grid: np.ndarray
    dask: bool = False  # run on a Dask cluster (its versions go into the report)

    @property
    def passed(self) -> bool:
        """Tell whether every bound holds (or, expected to fail, was demonstrated)."""
        return all(b.ok for b in self.bounds)


def cells_of(campaign: Campaign) -> tuple[tuple[PolicyEntry, NoiseLevel], ...]:
    """Return the cells, policy-major, in the campaign's order."""
    return tuple((p, n) for p in campaign.policies for n in campaign.noise_levels)


def distance_grid(campaign: Campaign) -> np.ndarray:
    """Return the distances at which every run's energy is sampled for the envelope plot."""
    return np.linspace(0.0, campaign.total_distance_m, campaign.loop.grid_points)


def plan(campaign: Campaign, scenario: Scenario, scalar: bool = False) -> list[Task]:
    """Cut the campaign into tasks, in the order their results are merged."""
    size = campaign.loop.chunk_runs
    scalar = scalar or campaign.plant != "surrogate"  # only the surrogate is vectorised
    return [
        Task(campaign, scenario, s, min(s + size, campaign.runs), scalar)
        for s in range(0, campaign.runs, size)
    ]


def run_task(task: Task) -> list[ChunkSummary]:
    """Run one chunk of every cell and return one summary per cell, in cell order.

    Any process can run it: it reads only its arguments and package data.
    """
    graph = shipped_graph()
    campaign = task.campaign
    runs = range(task.start, task.stop)
    worlds = None if task.scalar else chunk_worlds(campaign.master_seed, runs)
    c_lo, c_hi = envelope_levels(campaign, initial_lower_bounds(campaign, graph))
    grid = distance_grid(campaign)
    out = []
    for cell, (entry, level) in enumerate(cells_of(campaign)):
        if worlds is None:
            result = traverse_scalar_traced(
                campaign, task.scenario, graph, entry, level, runs, campaign.plant
            )
        else:
            result = traverse_batch(
                campaign, task.scenario, graph, entry, level, worlds.runs, worlds
            )
        mine = [
            b
            for b in campaign.bounds
            if entry.label in b.policies
            and (b.noise_levels is None or level.name in b.noise_levels)
        ]
        out.append(summarise(cell, result, mine, c_lo, c_hi, grid, campaign.loop.trace_runs))
    return out


def _run_local(tasks: Sequence[Task], workers: int, progress: Progress) -> list[list[ChunkSummary]]:
    out: list[list[ChunkSummary] | None] = [None] * len(tasks)
    if workers <= 1:
        for i, t in enumerate(tasks):
            out[i] = run_task(t)
            progress(i + 1, len(tasks))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
            for done, fut in enumerate(as_completed(futures), 1):
                out[futures[fut]] = fut.result()
                progress(done, len(tasks))
    return [o for o in out if o is not None]


DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")  # distributed's comm backends, bar inproc


class ClusterError(RstarError):
    """The Dask cluster cannot run the campaign (no workers, version mismatch); nothing ran."""


def check_scheduler_address(address: str) -> str:
    """Return ``address`` if it is a Dask scheduler address ``[scheme://]host:port``.

    Raises:
        ValueError: a message naming what is wrong (e.g. an ``http://`` URL).
    """
    scheme, sep, location = address.partition("://")
    if not sep:
        scheme, location = "tcp", address
    if scheme not in DASK_SCHEMES:
        raise ValueError(
            f"{address!r} is not a Dask scheduler address: the scheme must be one of "
            f"{', '.join(DASK_SCHEMES)} (e.g. tcp://127.0.0.1:8786), not {scheme!r}"
        )
    host, colon, port = location.rpartition(":")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(
            f"{address!r} is not a Dask scheduler address: give host:port, "
            f"e.g. {scheme}://127.0.0.1:8786"
        )
    return address


def _check_cluster(client: Any, address: str, wait_workers_s: float) -> None:
    """Wait for a worker, then refuse workers whose package versions differ from ours."""
    try:
        client.wait_for_workers(1, timeout=wait_workers_s)
    except TimeoutError:
        raise ClusterError(
            f"no workers joined scheduler {address} in {wait_workers_s:g} s; start "
            f"one (dask worker {address}) or wait longer (--wait-workers); nothing was run"
        ) from None
    bad = mismatches(package_versions(), client.run(package_versions))
    if bad:
        raise ClusterError(
            "Dask workers run other package versions than this client, so their "
            "results would not be this machine's; nothing was run:\n  " + "\n  ".join(bad)
        )


def _run_dask(
    tasks: Sequence[Task],
    address: str,
    progress: Progress,
    wait_workers_s: float,
    connect_timeout_s: float = 10.0,
) -> list[list[ChunkSummary]]:
    try:  # the [dask] extra: only --scheduler needs it, so only here is it imported
        from distributed import Client
    except ImportError as exc:
        raise ConfigError(
            "--scheduler needs Dask's distributed package, which is not installed: "
            "pip install 'rstar-exec[dask]'"
        ) from exc

    with Client(address, set_as_default=False, timeout=connect_timeout_s) as client:
        _check_cluster(client, address, wait_workers_s)
        futures = client.map(run_task, list(tasks), pure=False)
        out = []
        for done, fut in enumerate(futures, 1):  # in task order: merged in that order anyway
            out.append(fut.result())
            progress(done, len(tasks))
        return out


def run_campaign(
    loaded: LoadedCampaign,
    *,
    runs: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    plant: str | None = None,
    scalar: bool = False,
    progress: Progress | None = None,
    wait_workers_s: float = 30.0,
    connect_timeout_s: float = 10.0,
) -> CampaignResult:
    """Run every cell of a loaded campaign and check its bounds.

    Args:
        loaded: the campaign and its scenario.
        runs: override of the campaign's number of runs.
        workers: local worker processes (default: the CPU count; 1 runs in-process).
        scheduler: a Dask scheduler address; when given, tasks run there instead.
        plant: override of the campaign's plant (a name of ``make_plant``).
        scalar: run the plain scalar loop even on the surrogate (same results, slower).
        progress: called with (tasks done, tasks in all) as tasks finish.
        wait_workers_s: with ``scheduler``, how long to wait for a first worker.
        connect_timeout_s: with ``scheduler``, how long to try to reach it.

    Raises:
        ClusterError: no worker joined in time, or workers' versions differ.
        OSError: the scheduler cannot be reached.
    """
    campaign = loaded.campaign
    if runs is not None:
        campaign = campaign.model_copy(update={"runs": runs})
    if plant is not None:
        campaign = campaign.model_copy(update={"plant": plant})
    tasks = plan(campaign, loaded.scenario, scalar)
    report = progress or (lambda done, total: None)
    if scheduler is not None:
        parts = _run_dask(tasks, scheduler, report, wait_workers_s, connect_timeout_s)
    else:
        parts = _run_local(tasks, workers if workers is not None else (os.cpu_count() or 1), report)
    cells = cells_of(campaign)
    flat = [summary for chunk in parts for summary in chunk]  # chunks in run order
    merged = tuple(merge([p for p in flat if p.cell == c]) for c in range(len(cells)))
    graph = shipped_graph()
    c_lo, c_hi = envelope_levels(campaign, initial_lower_bounds(campaign, graph))
    verdicts = evaluate_bounds(campaign, cells, merged)
    return CampaignResult(
        loaded,
        campaign,
        cells,
        merged,
        verdicts,
        c_lo,
        c_hi,
        distance_grid(campaign),
        dask=scheduler is not None,
    )
