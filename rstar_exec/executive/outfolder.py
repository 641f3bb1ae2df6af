"""The output folder of one sol: claimed under a lock, marked, never shared or written through.

Rules (the imperative shell of the session; each breach is a :class:`RunRefused`, exit 1,
raised before anything is written to the state or the robot moves):

- The folder is created if needed and locked (``.rstar.lock``, exclusive non-blocking
  ``flock`` held until the process ends): a second process on the same folder is
  refused instead of interleaving two logs.
- A fresh sol needs a folder holding none of the output names (:data:`OUTPUT_FILES`,
  symlinks included). The one exception is a run that never started: our own marker and
  an empty event log, left by a process killed before its first checkpoint; it is
  cleared and reused.
- The marker ``run.json`` is created first (``O_EXCL | O_NOFOLLOW``) with a fresh run id
  that the checkpoint also records; resuming needs the marker's id to be the
  checkpoint's, so a checkpoint cannot be resumed into a folder of another run.
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rstar_exec.errors import RunRefused
from rstar_exec.filedoor import (
    FileDoorError,
    create_exclusive,
    lock_exclusive,
    probe,
    read_regular,
)

EVENTS_FILE = "events.jsonl"
TELEMETRY_FILE = "telemetry.csv"
SUMMARY_FILE = "summary.json"
PLOT_FILE = "energy_vs_distance.png"
MARKER_FILE = "run.json"
LOCK_FILE = ".rstar.lock"
REPORT_FILE = "report.html"
OUTPUT_FILES = (MARKER_FILE, EVENTS_FILE, TELEMETRY_FILE, SUMMARY_FILE, PLOT_FILE, REPORT_FILE)
MARKER_FORMAT = "rstar-exec/run"
_MARKER_CAP = 64 * 1024


@dataclass(frozen=True, slots=True)
class Folder:
    """A claimed output folder: its real path, the run's id, the lock held on it."""

    path: Path
    run_id: str
    lock_fd: int


def real(path: str | Path) -> str:
    """The folder's canonical absolute path (what a checkpoint records and compares)."""
    return os.path.realpath(os.path.abspath(path))


def lock(path: Path, what: str) -> int:
    """Take the exclusive lock file ``path`` or refuse the run."""
    try:
        return lock_exclusive(path, what)
    except FileDoorError as exc:
        raise RunRefused(exc.message if exc.reason == "busy" else str(exc)) from None


def _claim(path: Path) -> tuple[Path, int]:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunRefused(f"cannot create the output folder {path}: {exc.strerror}") from None
    if not path.is_dir():
        raise RunRefused(f"--out {path} is not a folder")
    fd = lock(path / LOCK_FILE, f"output folder {path}")
    return Path(real(path)), fd


def read_marker(path: Path) -> dict[str, Any] | None:
    """Return the folder's marker, or None when it is missing or not ours."""
    try:
        doc = json.loads(read_regular(path / MARKER_FILE, _MARKER_CAP, follow_symlinks=False))
    except (FileDoorError, ValueError, UnicodeDecodeError):
        return None
    ok = isinstance(doc, dict) and doc.get("format") == MARKER_FORMAT
    return doc if ok and isinstance(doc.get("run_id"), str) else None


def _unstarted(path: Path) -> bool:
    """Our marker and an empty (or no) event log: a run killed before it began."""
    if read_marker(path) is None or probe(path / SUMMARY_FILE) != "missing":
        return False
    events = path / EVENTS_FILE
    kind = probe(events)
    return kind == "missing" or (kind == "regular" and events.stat().st_size == 0)


def start_fresh(path: Path, identity: dict[str, Any]) -> Folder:
    """Claim ``path`` for a new sol and write its marker.

    Args:
        path: the operator's ``--out``.
        identity: what the marker records of the sol (sequence hash, seed, ...).
    """
    where, fd = _claim(path)
    taken = [n for n in OUTPUT_FILES if probe(where / n) != "missing"]
    if taken and _unstarted(where):
        for n in (MARKER_FILE, EVENTS_FILE, TELEMETRY_FILE):
            (where / n).unlink(missing_ok=True)
        taken = []
    if taken:
        os.close(fd)
        raise RunRefused(
            f"{path} already holds a run ({', '.join(taken)}: outputs of a run, or files "
            f"that are not ours); give a new --out, or the same --out and --state to resume"
        )
    run_id = secrets.token_hex(16)
    body = json.dumps({"format": MARKER_FORMAT, "run_id": run_id, **identity}, indent=1)
    try:
        mfd = create_exclusive(where / MARKER_FILE)
        with os.fdopen(mfd, "w", encoding="utf-8") as fh:
            fh.write(body + "\n")
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        os.close(fd)
        raise RunRefused(f"cannot write in the output folder {path}: {exc.strerror}") from None
    return Folder(where, run_id, fd)


def start_resume(path: Path, run_id: str, checkpoint_dir: str) -> Folder:
    """Claim ``path`` to resume the run ``run_id`` that a checkpoint names.

    Raises:
        RunRefused: ``path`` is not the checkpoint's folder, or its marker is missing or
            names another run.
    """
    if real(path) != checkpoint_dir:
        raise RunRefused(
            f"the state holds an interrupted run of this sol writing to {checkpoint_dir}; "
            f"to resume it pass --out {checkpoint_dir} (--out {path} is another folder)"
        )
    where, fd = _claim(path)
    marker = read_marker(where)
    if marker is None or not run_id or marker["run_id"] != run_id:
        os.close(fd)
        found = "no run marker" if marker is None else f"the marker of run {marker['run_id']}"
        raise RunRefused(
            f"cannot resume in {path}: it holds {found}, not run {run_id or '(unnamed)'} "
            f"that the state's checkpoint names"
        )
    return Folder(where, run_id, fd)
