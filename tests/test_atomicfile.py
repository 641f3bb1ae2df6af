"""The one atomic writer: whole file or nothing, no temporary left behind."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from rstar_exec.atomicfile import write_atomic


def test_writes_text_and_bytes_with_an_ordinary_mode(tmp_path: Path) -> None:
    target = tmp_path / "a.json"
    write_atomic(target, "héllo\n")
    assert target.read_bytes() == "héllo\n".encode()
    write_atomic(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask
    write_atomic(target, "x", mode=0o600)
    assert target.stat().st_mode & 0o777 == 0o600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "state.json"
    write_atomic(target, "old")

    with pytest.raises(TypeError):
        write_atomic(target, 12345)  # type: ignore[arg-type]  # not bytes: fails mid-write
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["state.json"]


def test_a_missing_directory_is_an_oserror_and_writes_nothing(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        write_atomic(tmp_path / "nope" / "x.json", "x")
    assert list(tmp_path.iterdir()) == []


def test_a_symlink_at_the_destination_is_replaced_never_written_through(tmp_path: Path) -> None:
    outside = tmp_path / "outside.json"
    outside.write_text("precious\n")
    link = tmp_path / "summary.json"
    link.symlink_to(outside)
    write_atomic(link, b"{}\n")
    assert outside.read_text() == "precious\n"  # rename replaces the link itself
    assert not link.is_symlink() and link.read_bytes() == b"{}\n"
