"""The collected dataset: one ``.npz`` file per episode, and its reader (the I/O shell).

Format ``rstar-learn-episode`` version 1 (docs/learning.md, "Episodes and the dataset").
A dataset is a directory of ``ep-NNNNN-<scenario>-<kind>-sS.npz`` files. Each is a NumPy
``.npz`` archive (compressed, no pickled objects: ``allow_pickle=False`` reads it) holding

- ``meta``: a JSON text (uint8 bytes): format, version, episode, scenario, seed, kind,
  selector, completed, feature names, features version, modes, reward names, dictionary
  and graph sha256;
- per decision (T rows): ``S``, ``S_next`` (T, F) float64; ``C`` int64; ``R`` and
  ``reward_components`` (T, K); ``done``; ``label``; ``fault`` (str); ``position_m``,
  ``progress_m``, ``energy_j``, ``transition_j``, ``duration_s``;
- the raw observation after each decision's step: ``dem`` and ``dem_truth`` (T, 20, 18)
  float32 (NaN: missing), ``dem_missing`` and ``dem_hidden`` (bool), ``obs_mean``,
  ``obs_max`` (T, channels), the 10 Hz trace flattened as ``trace`` (sum of lengths,
  channels) float32 with ``trace_offsets`` (T + 1), ``trace_names``;
- per executed primitive (for the tables): ``steps_<field>`` of ``EpisodeSteps``.

A file is written whole and atomically (``atomicfile.write_atomic``), so an interrupted
collection loses at most the running episode; it is read through the file door (regular
files only, at most ``MAX_FILE_BYTES``), and any problem is a located diagnostic.
"""

from __future__ import annotations

import io
import json
import math
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from rstar_exec.atomicfile import write_atomic
from rstar_exec.diagnostics import Diagnostic
from rstar_exec.errors import InputError
from rstar_exec.filedoor import FileDoorError, read_regular
from rstar_exec.learn.reward import (
    COMPONENTS,
    RewardConfig,
    StepFacts,
    load_reward_config,
    reward_components,
    step_facts,
)
from rstar_exec.learn.transitions import EpisodeSteps, TransitionSet

FORMAT = "rstar-learn-episode"
VERSION = 1
MAX_FILE_BYTES = 64 * 1024 * 1024
MAX_FILES = 100_000
NAME_RE = re.compile(r"^ep-(\d{5,9})-[a-z0-9-]+-[a-z]+-s\d+\.npz$")

_STEP_FLOATS = tuple(
    k
    for k in EpisodeSteps.__dataclass_fields__
    if k not in ("scenario", "seed", "kind", "selector", "completed", "mode", "fault")
)  # the per-primitive float arrays, in the record's order
_ROW_ARRAYS = (
    "S",
    "S_next",
    "C",
    "R",
    "reward_components",
    "done",
    "label",
    "fault",
    "position_m",
    "progress_m",
    "energy_j",
    "transition_j",
    "duration_s",
    "dem",
    "dem_truth",
    "dem_missing",
    "dem_hidden",
    "obs_mean",
    "obs_max",
)


def episode_file_name(episode: int, scenario: str, kind: str, seed: int) -> str:
    """Return the file name of one episode."""
    return f"ep-{episode:05d}-{scenario}-{kind}-s{seed}.npz"


def _grid(a: np.ndarray | None, shape: tuple[int, int], dtype: Any) -> np.ndarray:
    if a is None:
        return np.full(shape, False if dtype is bool else np.nan, dtype)
    return np.asarray(a, dtype)


def encode_episode(
    result: Any,
    *,
    episode: int,
    seed: int,
    kind: str,
    feature_names: tuple[str, ...],
    features_version: int,
    modes: tuple[str, ...],
    reward_names: tuple[str, ...],
    dictionary_sha256: str,
    graph_sha256: str,
) -> bytes:
    """Return the ``.npz`` bytes of one :class:`episode.EpisodeResult`."""
    recs = result.records
    steps: EpisodeSteps = result.steps
    shape = (20, 18)
    obs = [r.observation for r in recs]
    traces = [np.asarray(o.trace, np.float32).reshape(-1, len(o.names)) for o in obs]
    offsets = np.cumsum([0, *(len(t) for t in traces)]).astype(np.int64)
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "episode": int(episode),
        "scenario": steps.scenario,
        "seed": int(seed),
        "kind": kind,
        "selector": steps.selector,
        "completed": bool(result.completed),
        "feature_names": list(feature_names),
        "features_version": int(features_version),
        "modes": list(modes),
        "reward_names": list(reward_names),
        "dictionary_sha256": dictionary_sha256,
        "graph_sha256": graph_sha256,
    }
    n_f = len(feature_names)
    arrays: dict[str, np.ndarray] = {
        "meta": np.frombuffer(json.dumps(meta, sort_keys=True).encode(), np.uint8),
        "S": np.array([r.S for r in recs], np.float64).reshape(-1, n_f),
        "S_next": np.array([r.S_next for r in recs], np.float64).reshape(-1, n_f),
        "C": np.array([r.C for r in recs], np.int64),
        "R": np.array([r.R for r in recs], np.float64),
        "reward_components": np.array([r.components for r in recs], np.float64).reshape(
            -1, len(reward_names)
        ),
        "done": np.array([r.done for r in recs], bool),
        "label": np.array([r.label for r in recs], np.int64),
        "fault": np.array([r.fault for r in recs], dtype="U32"),
        "position_m": np.array([r.position_m for r in recs], np.float64),
        "progress_m": np.array([r.progress_m for r in recs], np.float64),
        "energy_j": np.array([r.energy_j for r in recs], np.float64),
        "transition_j": np.array([r.transition_j for r in recs], np.float64),
        "duration_s": np.array([r.duration_s for r in recs], np.float64),
        "dem": np.array([_grid(o.dem, shape, np.float32) for o in obs], np.float32).reshape(
            -1, *shape
        ),
        "dem_truth": np.array(
            [_grid(o.dem_truth, shape, np.float32) for o in obs], np.float32
        ).reshape(-1, *shape),
        "dem_hidden": np.array([_grid(o.dem_hidden, shape, bool) for o in obs], bool).reshape(
            -1, *shape
        ),
        "obs_mean": np.array([o.mean for o in obs], np.float64).reshape(len(obs), -1),
        "obs_max": np.array([o.max for o in obs], np.float64).reshape(len(obs), -1),
        "trace": np.concatenate(traces) if traces else np.zeros((0, 0), np.float32),
        "trace_offsets": offsets,
        "trace_names": np.array(obs[0].names if obs else (), dtype="U40"),
    }
    arrays["dem_missing"] = ~np.isfinite(arrays["dem"])
    for k in _STEP_FLOATS:
        arrays[f"steps_{k}"] = np.asarray(getattr(steps, k), np.float64)
    arrays["steps_mode"] = np.asarray(steps.mode, dtype="U16")
    arrays["steps_fault"] = np.asarray(steps.fault, dtype="U32")
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]
    return buf.getvalue()


def write_episode(directory: Path, name: str, data: bytes) -> Path:
    """Write one episode file atomically; return its path."""
    path = directory / name
    write_atomic(path, data)
    return path


@dataclass(frozen=True)
class Episode:
    """One loaded episode file: its metadata and arrays (read-only)."""

    path: Path
    meta: dict[str, Any]
    arrays: dict[str, np.ndarray]

    @property
    def steps(self) -> EpisodeSteps:
        """Return the per-primitive record of the episode (for the tables)."""
        a = self.arrays
        return EpisodeSteps.build(
            self.meta["scenario"],
            self.meta["seed"],
            self.meta["kind"],
            self.meta["selector"],
            self.meta["completed"],
            **{k: a[f"steps_{k}"] for k in (*_STEP_FLOATS, "mode", "fault")},
        )


def _bad(path: Path, message: str, rule: str = "dataset-format") -> InputError:
    return InputError([Diagnostic(str(path), 0, 0, rule, message)])


def _check_meta(path: Path, meta: Any) -> dict[str, Any]:
    if not isinstance(meta, dict):
        raise _bad(path, "meta is not a JSON object")
    if meta.get("format") != FORMAT:
        raise _bad(path, f"not a {FORMAT} file (format {meta.get('format')!r})", "dataset-foreign")
    if meta.get("version") != VERSION:
        raise _bad(
            path,
            f"format version {meta.get('version')!r}, this build reads {VERSION}",
            "dataset-version",
        )
    want = {
        "episode": int,
        "scenario": str,
        "seed": int,
        "kind": str,
        "selector": str,
        "completed": bool,
        "feature_names": list,
        "features_version": int,
        "modes": list,
        "reward_names": list,
        "dictionary_sha256": str,
        "graph_sha256": str,
    }
    for key, typ in want.items():
        if not isinstance(meta.get(key), typ):
            raise _bad(path, f"meta field {key!r} missing or not a {typ.__name__}")
    return meta


def read_episode(path: Path) -> Episode:
    """Read and check one episode file.

    Raises:
        InputError: a located diagnostic: unreadable, too large, not an ``.npz``, a foreign
            or newer format, missing or inconsistent arrays.
    """
    try:
        raw = read_regular(path, MAX_FILE_BYTES)
    except FileDoorError as exc:
        raise _bad(path, str(exc), "dataset-unreadable") from None
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(bytes(arrays.pop("meta")).decode("utf-8"))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError, UnicodeDecodeError) as exc:
        raise _bad(path, f"not a readable episode archive ({type(exc).__name__}: {exc})") from None
    meta = _check_meta(path, meta)
    missing = [k for k in _ROW_ARRAYS if k not in arrays]
    if missing:
        raise _bad(path, f"missing arrays {missing}")
    n = len(arrays["C"])
    for k in _ROW_ARRAYS:
        if arrays[k].shape[:1] != (n,):
            raise _bad(path, f"array {k!r} has {arrays[k].shape[:1]} rows, C has {n}")
    for a in arrays.values():
        a.flags.writeable = False
    return Episode(path, meta, arrays)


def episode_files(directory: Path) -> list[Path]:
    """Return the dataset's episode files, sorted by name.

    Raises:
        InputError: not a directory, or more than ``MAX_FILES`` episode files.
    """
    if not directory.is_dir():
        raise _bad(directory, "not a dataset directory", "dataset-unreadable")
    files = sorted(p for p in directory.iterdir() if NAME_RE.match(p.name))
    if len(files) > MAX_FILES:
        raise _bad(
            directory, f"{len(files)} episode files, at most {MAX_FILES}", "dataset-too-large"
        )
    return files


def load_episodes(directory: Path | str) -> list[Episode]:
    """Read every episode of a dataset directory (all checked; the first problem raises)."""
    return [read_episode(p) for p in episode_files(Path(directory))]


def episode_facts(e: Episode) -> list[StepFacts]:
    """Return each decision's reward facts, rebuilt from what the episode file keeps.

    The same :func:`reward.step_facts` the collection scored with, on the same arrays
    (the label, the transition and mobility energy, the progress, the float32 trace),
    so a re-score under the collection's reward file gives back the stored ``R``
    (to rounding: the mobility energy is ``energy_j − transition_j``).
    """
    a = e.arrays
    names = tuple(str(n) for n in a["trace_names"])
    off = a["trace_offsets"]
    return [
        step_facts(
            label=int(a["label"][i]),
            trace=a["trace"][off[i] : off[i + 1]].reshape(-1, len(names)),
            names=names,
            transition_j=float(a["transition_j"][i]),
            progress_m=float(a["progress_m"][i]),
            mobility_j=float(a["energy_j"][i] - a["transition_j"][i]),
        )
        for i in range(len(a["C"]))
    ]


def rescore(e: Episode, reward: RewardConfig) -> tuple[np.ndarray, np.ndarray]:
    """Return the episode's ``(R, reward_components)`` under another reward file."""
    comps = np.array([reward_components(f, reward) for f in episode_facts(e)], np.float64).reshape(
        -1, len(COMPONENTS)
    )
    return np.array([math.fsum(c) for c in comps], np.float64), comps


def load_dataset(
    directory: Path | str, reward: RewardConfig | None | Literal["as-collected"] = None
) -> TransitionSet:
    """Return the dataset's FQI samples, rows in episode-file order.

    Args:
        directory: the dataset directory.
        reward: the reward every row is scored with (None: the shipped
            ``data/reward.yaml``); ``"as-collected"`` keeps the ``R`` the files hold.
            A model is fitted on the reward it records, whatever the collection used.

    Raises:
        InputError: an unreadable or foreign file (located at it), files collected
            against different feature names, modes, reward components, dictionary or
            graph (located at the first that differs), two files of one episode id, or no
            episode at all.
    """
    d = Path(directory)
    episodes = load_episodes(d)
    if not episodes:
        raise _bad(d, "no episode files (ep-*.npz) in the dataset", "dataset-empty")
    first = episodes[0].meta
    pins = ("feature_names", "modes", "reward_names", "dictionary_sha256", "graph_sha256")
    seen: dict[int, Path] = {}
    for e in episodes:
        for key in pins:
            if e.meta[key] != first[key]:
                raise _bad(
                    e.path,
                    f"{key} differs from {episodes[0].path.name}'s (one dataset, one setup)",
                    "dataset-mixed",
                )
        if e.meta["episode"] in seen:
            raise _bad(
                e.path,
                f"episode {e.meta['episode']} also in {seen[e.meta['episode']].name}",
                "dataset-mixed",
            )
        seen[e.meta["episode"]] = e.path
        if e.arrays["S"].shape[1:] != (len(first["feature_names"]),):
            raise _bad(e.path, "S has another width than its feature names")

    if reward != "as-collected":
        if tuple(first["reward_names"]) != COMPONENTS:
            raise _bad(
                d, f"reward components {first['reward_names']}, this build scores {COMPONENTS}"
            )
        cfg = load_reward_config() if reward is None else reward
        scored = [rescore(e, cfg) for e in episodes]
        R = np.concatenate([r for r, _ in scored])
        comps = np.concatenate([c for _, c in scored])
    else:
        R = np.concatenate([e.arrays["R"] for e in episodes])
        comps = np.concatenate([e.arrays["reward_components"] for e in episodes])

    def cat(key: str) -> np.ndarray:
        return np.concatenate([e.arrays[key] for e in episodes])

    def per_row(key: str) -> np.ndarray:
        return np.concatenate([np.full(len(e.arrays["C"]), e.meta[key]) for e in episodes])

    try:
        return TransitionSet.build(
            feature_names=first["feature_names"],
            modes=first["modes"],
            reward_names=first["reward_names"],
            S=cat("S"),
            C=cat("C"),
            R=R,
            reward_components=comps,
            S_next=cat("S_next"),
            done=cat("done"),
            episode=per_row("episode"),
            scenario=per_row("scenario"),
            kind=per_row("kind"),
            dictionary_sha256=first["dictionary_sha256"],
            graph_sha256=first["graph_sha256"],
        )
    except ValueError as exc:
        raise _bad(d, f"inconsistent dataset: {exc}") from None


def raw_dems(directory: Path | str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return every row's scanned DEM (NaN missing), its truth and hidden mask, in row order.

    The order is :func:`load_dataset`'s, so row ``i`` of these is row ``i`` of its
    ``TransitionSet`` (the DEM *after* the step, i.e. behind ``S_next``; seed 001's forests
    train on every DEM the robot saw).
    """
    episodes = load_episodes(Path(directory))
    return (
        np.concatenate([e.arrays["dem"] for e in episodes]),
        np.concatenate([e.arrays["dem_truth"] for e in episodes]),
        np.concatenate([e.arrays["dem_hidden"] for e in episodes]),
    )
