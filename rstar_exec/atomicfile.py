"""Files that must survive a crash: written whole or not at all.

One implementation for every writer (state, reports, schemas, DOT files): a temporary file
in the same directory, flush, ``os.fsync``, ``os.replace``, then fsync the directory so
the rename itself survives a power cut (docs/architecture.md, "Design rules the code follows").
The temporary name is created exclusively (``mkstemp``) and ``rename(2)`` acts on the
destination *name*: a symlink planted there is replaced, never written through.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path


def default_file_mode() -> int:
    """Return the mode an ordinary ``open()`` would give a new file under the current umask."""
    # mkstemp makes 0600 files; give the output the mode an ordinary open() would.
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def fsync_dir(directory: str | Path) -> None:
    """Flush a directory's entries (a rename is durable only once this returns)."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomic(
    path: str | Path, data: bytes | str, *, mode: int | None = None, sync_dir: bool = True
) -> None:
    """Write ``data`` to ``path`` atomically and durably; a reader never sees half a file.

    Args:
        path: the target file; its directory must exist.
        data: bytes, or text written as UTF-8.
        mode: permission bits of the new file (default: what ``open()`` would give).
        sync_dir: fsync the directory after the rename (skip when the caller writes several
            files and syncs the directory once at the end).
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    payload = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        os.fchmod(fd, default_file_mode() if mode is None else mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    if sync_dir:
        fsync_dir(directory)


def write_fresh_folder(
    directory: str | Path, files: Iterable[tuple[str, bytes]], *, mode: int = 0o644
) -> list[Path]:
    """Create ``directory`` (exclusively; parents as needed) and write each file atomically.

    Args:
        directory: the folder to create; it must not exist.
        files: (name, bytes) pairs, written in order; the folder is fsynced once at the end.
        mode: permission bits of every file.

    Raises:
        FileExistsError: something (a symlink included) is already at ``directory``.
    """
    out = Path(directory)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.mkdir(mode=0o755)  # exclusive: fails if anything appeared at that name
    written = []
    for name, data in files:
        write_atomic(out / name, data, mode=mode, sync_dir=False)
        written.append(out / name)
    fsync_dir(out)
    return written
