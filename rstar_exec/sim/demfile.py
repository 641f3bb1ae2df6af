"""The bounded reader of height files (``.npy`` or ``.csv``) for a terrain's ``dem`` feature.

A height file comes from a user, so it is read like every other input: a regular file
only (a FIFO or a device would hang or never end; opened non-blocking and checked with
``fstat`` before a byte is read), never more than ``MAX_BYTES``, a ``.npy`` header checked
(2-D, a plain numeric dtype, no pickles, a shape that matches the bytes present) before
any array is built, a CSV of plain numbers, at most ``MAX_SAMPLES`` samples and every
height finite and within ``MAX_ABS_M``.
"""

from __future__ import annotations

import io
import os
import stat
from pathlib import Path

import numpy as np

MAX_BYTES = 16 * 1024 * 1024
MAX_SAMPLES = 1_000_000
MAX_ABS_M = 2.0


class DemFileError(ValueError):
    """A height file refused: ``rule`` names the check, the message says why."""

    def __init__(self, rule: str, message: str) -> None:
        super().__init__(message)
        self.rule = rule
        self.message = message


def _read_bounded(path: Path) -> bytes:
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise DemFileError("dem-unreadable", f"cannot open {path}: {exc.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise DemFileError("dem-unreadable", f"{path} is not a regular file")
        if st.st_size > MAX_BYTES:
            raise DemFileError(
                "dem-too-large", f"{path}: {st.st_size:,} bytes exceed the cap of {MAX_BYTES:,}"
            )
        chunks, total = [], 0
        while total <= MAX_BYTES:
            chunk = os.read(fd, min(1 << 20, MAX_BYTES + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > MAX_BYTES:  # the file grew while read
            raise DemFileError("dem-too-large", f"{path} exceeds the cap of {MAX_BYTES:,} bytes")
        return b"".join(chunks)
    finally:
        os.close(fd)


def _parse_npy(raw: bytes, name: str) -> np.ndarray:
    buf = io.BytesIO(raw)
    try:
        version = np.lib.format.read_magic(buf)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(buf)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(buf)
        else:
            raise ValueError(f"unsupported .npy version {version}")
    except (ValueError, SyntaxError, TypeError, OSError) as exc:
        raise DemFileError("dem-format", f"{name}: not a .npy array: {exc}") from None
    if dtype.kind not in "fiu" or dtype.hasobject:
        raise DemFileError("dem-format", f"{name}: dtype {dtype} is not a plain number type")
    if len(shape) != 2 or min(shape) < 2:
        raise DemFileError("dem-format", f"{name}: shape {shape} is not a 2-D grid of >= 2 x 2")
    count = int(shape[0]) * int(shape[1])
    if count > MAX_SAMPLES:
        raise DemFileError("dem-too-large", f"{name}: {count:,} samples exceed {MAX_SAMPLES:,}")
    offset = buf.tell()
    if len(raw) - offset != count * dtype.itemsize:
        raise DemFileError(
            "dem-format", f"{name}: header says {shape} {dtype} but the data length differs"
        )
    flat = np.frombuffer(raw, dtype=dtype, count=count, offset=offset)
    return flat.reshape(shape, order="F" if fortran else "C").astype(float)


def _parse_csv(raw: bytes, name: str) -> np.ndarray:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise DemFileError("dem-format", f"{name}: not UTF-8 text") from None
    rows: list[list[float]] = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            rows.append([float(c) for c in line.split(",")])
        except ValueError:
            raise DemFileError("dem-format", f"{name} line {n}: not a row of numbers") from None
        if len(rows[-1]) != len(rows[0]):
            raise DemFileError(
                "dem-format", f"{name} line {n}: {len(rows[-1])} values, row 1 has {len(rows[0])}"
            )
        if len(rows) * len(rows[0]) > MAX_SAMPLES:
            raise DemFileError("dem-too-large", f"{name}: more than {MAX_SAMPLES:,} samples")
    if len(rows) < 2 or len(rows[0]) < 2:
        raise DemFileError("dem-format", f"{name}: fewer than 2 x 2 samples")
    return np.array(rows, dtype=float)


def read_dem(path: Path) -> np.ndarray:
    """Read a height grid (rows along y, columns along x) from ``path``, bounded and checked.

    Raises:
        DemFileError: the file is not a regular file, too large, malformed, or holds a
            height that is not finite or beyond ``MAX_ABS_M``.
    """
    suffix = path.suffix.lower()
    if suffix not in (".npy", ".csv"):
        raise DemFileError("dem-format", f"{path}: a height file must be .npy or .csv")
    raw = _read_bounded(path)
    grid = _parse_npy(raw, str(path)) if suffix == ".npy" else _parse_csv(raw, str(path))
    if not np.isfinite(grid).all():
        raise DemFileError("dem-values", f"{path}: heights must be finite numbers")
    if float(np.abs(grid).max()) > MAX_ABS_M:
        raise DemFileError("dem-values", f"{path}: a height beyond ±{MAX_ABS_M} m")
    return grid
