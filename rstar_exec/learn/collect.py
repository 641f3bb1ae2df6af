"""Collecting a dataset: seed 000 Alg. 1's episodes on PyBullet, one file each, resumable.

The plan (:func:`plan_collection`, pure) lists the episodes in a fixed order: per
training scenario and seed, one expert episode, ``perturbed`` perturbed-expert episodes
("reasonably negative", probability ``p``) and, given a model, ``autonomous`` episodes of
its greedy Q. Episode ids follow that order, so a rerun of the same plan names the same
files and skips those already written (a kill loses at most the running episodes).

Episodes are independent: :func:`run_task` runs one anywhere (this process, a local
process pool, a Dask worker) and returns the file's bytes; only the client writes, each
file atomically, so workers need no shared disk.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rstar_exec.atomicfile import write_atomic
from rstar_exec.diagnostics import Diagnostic
from rstar_exec.errors import InputError
from rstar_exec.sim.scenario import TRAINING_OBSTACLES

PLAN_FILE = "collection.json"


@dataclass(frozen=True)
class CollectSettings:
    """What a collection runs (recorded in ``collection.json``; a rerun must match)."""

    scenarios: tuple[str, ...] = TRAINING_OBSTACLES
    seeds: int = 2
    perturbed: int = 1
    p: float = 0.2
    autonomous: int = 0
    model: str | None = None
    max_decisions: int = 60
    length_m: float | None = None


@dataclass(frozen=True)
class EpisodeTask:
    """One episode to run (picklable)."""

    episode: int
    scenario: str
    kind: str
    seed: int
    p: float
    max_decisions: int
    length_m: float | None
    model: str | None = None
    q: Any = field(default=None, compare=False)  # a fitted Q for autonomous episodes in tests

    @property
    def file_name(self) -> str:
        """The episode's file name."""
        from rstar_exec.learn.dataset import episode_file_name

        return episode_file_name(self.episode, self.scenario, self.kind, self.seed)


def plan_collection(s: CollectSettings, q: Any = None) -> list[EpisodeTask]:
    """Return the episodes of a collection, in id order (module docstring)."""
    tasks: list[EpisodeTask] = []

    def add(scenario: str, kind: str, seed: int) -> None:
        tasks.append(
            EpisodeTask(
                len(tasks), scenario, kind, seed, s.p, s.max_decisions, s.length_m, s.model, q
            )
        )

    for scenario in s.scenarios:
        for seed in range(s.seeds):
            add(scenario, "expert", seed)
            for k in range(s.perturbed):
                add(scenario, "perturbed", 1000 * (k + 1) + seed)
            if s.model is not None or q is not None:
                for k in range(s.autonomous):
                    add(scenario, "autonomous", 2000 * (k + 1) + seed)
    return tasks


def _selector(task: EpisodeTask, plan: Any) -> Any:
    from rstar_exec.learn.selectors import ExpertSelector, GreedyQ, PerturbedExpert

    if task.kind == "expert":
        return ExpertSelector(plan)
    if task.kind == "perturbed":
        rng = np.random.default_rng([0x5E1, task.episode, task.seed])
        return PerturbedExpert(plan, task.p, rng, offset=task.episode)
    if task.kind == "autonomous":
        if task.q is not None:
            return GreedyQ(task.q)
        from rstar_exec.dictionary import load_dictionary
        from rstar_exec.feasibility_graph import load_graph
        from rstar_exec.learn.product import load_model
        from rstar_exec.learn.selector import LearnedSelector
        from rstar_exec.learn.selectors import LearnedAdapter

        product = load_model(Path(str(task.model)), load_dictionary(), load_graph())
        return LearnedAdapter(LearnedSelector.from_product(product))
    raise ValueError(f"no selector for kind {task.kind!r}")


def run_task(task: EpisodeTask) -> bytes:
    """Run one episode on PyBullet and return its ``.npz`` bytes (nothing written)."""
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn.dataset import encode_episode
    from rstar_exec.learn.episode import run_episode
    from rstar_exec.learn.expert import plan_course
    from rstar_exec.learn.features import FEATURE_NAMES, FEATURES_VERSION
    from rstar_exec.learn.reward import COMPONENTS, load_reward_config
    from rstar_exec.sim.scenario import load_scenario

    graph, dictionary = load_graph(), load_dictionary()
    scenario = load_scenario(task.scenario, plant="pybullet")
    plan = plan_course(scenario, graph)
    result = run_episode(
        scenario,
        graph,
        _selector(task, plan),
        reward_cfg=load_reward_config(),
        seed=task.seed,
        kind=task.kind,
        plan=plan,
        max_decisions=task.max_decisions,
        length_m=task.length_m,
    )
    return encode_episode(
        result,
        episode=task.episode,
        seed=task.seed,
        kind=task.kind,
        feature_names=FEATURE_NAMES,
        features_version=FEATURES_VERSION,
        modes=tuple(graph.modes),
        reward_names=COMPONENTS,
        dictionary_sha256=dictionary.sha256,
        graph_sha256=graph.sha256,
    )


def settings_json(s: CollectSettings) -> str:
    """Return the settings as the canonical JSON text of ``collection.json``."""
    d = asdict(s)
    d["scenarios"] = list(s.scenarios)
    return json.dumps({"format": "rstar-learn-collection", "version": 1, **d}, sort_keys=True)


def prepare(out: Path, s: CollectSettings) -> None:
    """Create ``out`` or check that it holds a collection of the same settings.

    Raises:
        InputError: ``out`` is a file, or it was collected with other settings.
    """
    text = settings_json(s)
    plan_path = out / PLAN_FILE
    if out.exists() and not out.is_dir():
        raise InputError(
            [Diagnostic(str(out), 0, 0, "collect-out", "exists and is not a directory")]
        )
    if plan_path.exists():
        from rstar_exec.filedoor import FileDoorError, read_regular

        try:
            old = read_regular(plan_path, 1 << 20).decode("utf-8", "replace")
        except FileDoorError as exc:
            raise InputError([Diagnostic(str(plan_path), 0, 0, "collect-out", str(exc))]) from None
        if old.strip() != text:
            raise InputError(
                [
                    Diagnostic(
                        str(plan_path),
                        0,
                        0,
                        "collect-resume",
                        "this directory was collected with other settings; a rerun continues "
                        "only the same collection (use another --out)",
                    )
                ]
            )
        return
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(plan_path, text + "\n")


def pending(out: Path, tasks: Sequence[EpisodeTask]) -> list[EpisodeTask]:
    """Return the tasks whose file is not yet written (an existing one must read back).

    Raises:
        InputError: an existing episode file that does not read back (located).
    """
    from rstar_exec.learn.dataset import read_episode

    todo = []
    for t in tasks:
        path = out / t.file_name
        if path.exists():
            read_episode(path)
        else:
            todo.append(t)
    return todo


def map_tasks(
    fn: Callable[[Any], Any],
    tasks: Sequence[Any],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    wait_workers_s: float = 30.0,
    connect_timeout_s: float = 10.0,
) -> Iterator[tuple[Any, Any]]:
    """Yield ``(task, fn(task))`` as each finishes: here, in ``workers`` processes, or on Dask.

    Dask runs check the cluster as ``rstar vv run`` does (reached within
    ``connect_timeout_s``, a worker within ``wait_workers_s``, the same package versions
    as this client).
    """
    if scheduler is not None:
        from vv.runner import _check_cluster  # the campaign's worker and version checks

        try:  # the [dask] extra, as for `rstar vv run --scheduler`
            from distributed import Client
        except ImportError as exc:
            from rstar_exec.errors import ConfigError

            raise ConfigError(
                "--scheduler needs Dask's distributed package, which is not installed: "
                "pip install 'rstar-exec[dask]'"
            ) from exc

        with Client(scheduler, set_as_default=False, timeout=connect_timeout_s) as client:  # type: ignore[no-untyped-call]
            _check_cluster(client, scheduler, wait_workers_s)
            futures = client.map(fn, list(tasks), pure=False)
            for t, fut in zip(tasks, futures, strict=True):
                yield t, fut.result()
        return
    if workers <= 1:
        for t in tasks:
            yield t, fn(t)
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(fn, t): t for t in tasks}
        for fut in as_completed(futs):
            yield futs[fut], fut.result()


Progress = Callable[[int, int, str], None]


def run_collection(
    out: Path,
    tasks: Sequence[EpisodeTask],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    wait_workers_s: float = 30.0,
    connect_timeout_s: float = 10.0,
    progress: Progress | None = None,
) -> int:
    """Run ``tasks`` and write each episode as it finishes; return how many were written."""
    from rstar_exec.learn.dataset import write_episode

    shown = progress or (lambda done, total, name: None)
    done = 0
    for t, data in map_tasks(
        run_task,
        tasks,
        workers=workers,
        scheduler=scheduler,
        wait_workers_s=wait_workers_s,
        connect_timeout_s=connect_timeout_s,
    ):
        write_episode(out, t.file_name, data)
        done += 1
        shown(done, len(tasks), t.file_name)
    return done
