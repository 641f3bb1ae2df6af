"""The one way a file is opened: regular files only, bounded reads, no symlink surprises.

Every input door (the YAML reader, the state reader, the sequence hash, the campaign
hash) reads through :func:`read_regular`: the path is opened non-blocking (a FIFO opened
for reading would otherwise wait forever for a writer), ``fstat`` on the open descriptor
must say *regular file* (``/dev/zero``, a FIFO, a socket or a directory is refused at
once, before one byte is read), a size above the cap is refused from ``st_size`` (a
2 GiB sparse file costs nothing), and at most ``cap + 1`` bytes are read whatever the
file claims (it may grow while it is read).

Outputs are created with :func:`create_exclusive` (``O_CREAT | O_EXCL | O_NOFOLLOW``:
an existing name, a symlink included, is never written through) or reopened for append
with :func:`open_append` (``O_NOFOLLOW``, regular files only). :func:`lock_exclusive`
takes a non-blocking ``flock`` so a second process is refused instead of interleaving.
"""

from __future__ import annotations

import errno
import fcntl
import os
import stat
from pathlib import Path
from typing import Literal

from rstar_exec.errors import RstarError

DoorReason = Literal["missing", "not-regular", "symlink", "too-large", "unreadable", "busy"]


class FileDoorError(RstarError):
    """A file the door refused, with a stable reason code and a one-line message."""

    def __init__(self, path: str | Path, reason: DoorReason, message: str) -> None:
        self.path = str(path)
        self.reason: DoorReason = reason
        self.message = message
        super().__init__(f"{path}: {message}")


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _open_flags(follow_symlinks: bool) -> int:
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    return flags if follow_symlinks else flags | os.O_NOFOLLOW


def read_regular(path: str | Path, cap: int, *, follow_symlinks: bool = True) -> bytes:
    """Read a whole regular file of at most ``cap`` bytes.

    Args:
        path: the file.
        cap: the most bytes accepted; a larger file is refused without being read.
        follow_symlinks: False refuses a symlink at ``path`` itself (``O_NOFOLLOW``).

    Raises:
        FileDoorError: missing, not a regular file, a symlink (when not followed), larger
            than ``cap``, or unreadable. Never blocks on a FIFO or a device.
    """
    try:
        fd = os.open(path, _open_flags(follow_symlinks))
    except FileNotFoundError:
        raise FileDoorError(path, "missing", "no such file") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP and not follow_symlinks:
            raise FileDoorError(path, "symlink", "is a symbolic link (not followed)") from None
        if exc.errno == errno.ENXIO:  # a socket, or a FIFO opened with no writer on some OSes
            raise FileDoorError(path, "not-regular", "is not a regular file") from None
        raise FileDoorError(path, "unreadable", f"cannot open: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise FileDoorError(
                path, "not-regular", f"is {_kind(info.st_mode)}, not a regular file"
            )
        if info.st_size > cap:
            raise FileDoorError(
                path, "too-large", f"file of {info.st_size:,} bytes exceeds the cap of {cap:,}"
            )
        chunks: list[bytes] = []
        left = cap + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    except OSError as exc:
        raise FileDoorError(path, "unreadable", f"cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > cap:
        raise FileDoorError(path, "too-large", f"file grew past the cap of {cap:,} bytes")
    return data


def probe(path: str | Path) -> Literal["missing", "regular", "symlink", "other"]:
    """Say what is at ``path`` without following a symlink or opening anything."""
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return "missing"
    if stat.S_ISLNK(info.st_mode):
        return "symlink"
    return "regular" if stat.S_ISREG(info.st_mode) else "other"


def create_exclusive(path: str | Path, mode: int = 0o666) -> int:
    """Create a new file for writing; an existing name (even a dangling symlink) is refused.

    Returns:
        The open descriptor (write-only, close-on-exec); the caller owns it.

    Raises:
        FileExistsError: something already has that name.
        OSError: the folder is not writable, the disk is full, ...
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
    return os.open(path, flags, mode)


def open_append(path: str | Path) -> int:
    """Reopen an existing regular file to append (resume); a symlink or a FIFO is refused.

    Raises:
        FileDoorError: missing, a symlink, or not a regular file.
    """
    flags = os.O_RDWR | os.O_APPEND | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise FileDoorError(path, "missing", "no such file") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise FileDoorError(path, "symlink", "is a symbolic link (not followed)") from None
        raise FileDoorError(path, "unreadable", f"cannot open: {exc.strerror or exc}") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise FileDoorError(path, "not-regular", f"is {_kind(info.st_mode)}, not a regular file")
    os.set_blocking(fd, True)
    return fd


def lock_exclusive(path: str | Path, what: str) -> int:
    """Take an exclusive, non-blocking ``flock`` on a lock file (created 0600 if missing).

    The lock lasts as long as the returned descriptor is open (the kernel drops it when
    the process ends, even on SIGKILL), so a stale lock file never blocks anyone; the
    file itself is left in place (deleting a lock file opens a race).

    Args:
        path: the lock file.
        what: what the lock guards, for the refusal message.

    Raises:
        FileDoorError: ``busy`` when another process holds it; ``not-regular`` /
            ``symlink`` / ``unreadable`` when the lock file cannot be used.
    """
    flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags, 0o600)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise FileDoorError(path, "symlink", "lock file is a symbolic link") from None
        raise FileDoorError(
            path, "unreadable", f"cannot create the lock file: {exc.strerror or exc}"
        ) from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise FileDoorError(path, "not-regular", "lock file is not a regular file")
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise FileDoorError(
            path, "busy", f"{what} is in use by another rstar process (lock {path} held)"
        ) from None
    return fd
