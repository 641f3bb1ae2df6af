"""Every input door refuses a FIFO and /dev/zero at once (real CLI, time and memory bound).

A FIFO opened for reading blocks until a writer comes; /dev/zero never ends. Both must be
refused before one byte is read: each command runs as a subprocess under a timeout (a
hang is a failure) and an address-space limit (an unbounded read is a failure).
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from rstar_exec.filedoor import FileDoorError, read_regular

ROOT = Path(__file__).resolve().parents[1]
RSTAR = str(Path(sys.executable).with_name("rstar"))
SEQ = ROOT / "sequences" / "sol-0001-drive.yaml"
MEMORY_CAP = 1536 * 1024 * 1024


def _bounded() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


def rstar(*args: str | Path, cwd: Path) -> subprocess.CompletedProcess:
    """Run the real CLI with a time bound and a memory bound."""
    return subprocess.run(
        [RSTAR, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=cwd,
        preexec_fn=_bounded,
    )


# Each door: the command line with {bad} where the hostile path goes.
DOORS = {
    "uplink SEQUENCE": ["uplink", "{bad}", "--plant", "surrogate", "--out", "o"],
    "uplink --state": ["uplink", SEQ, "--plant", "surrogate", "--state", "{bad}", "--out", "o"],
    "uplink --scenario": ["uplink", SEQ, "--plant", "surrogate", "--scenario", "{bad}"],
    "validate SEQUENCE": ["validate", "{bad}"],
    "validate --graph": ["validate", "--graph", "{bad}", SEQ],
    "validate --dictionary": ["validate", "--dictionary", "{bad}", SEQ],
    "graph check": ["graph", "check", "{bad}"],
    "dictionary show --dictionary": ["dictionary", "show", "--dictionary", "{bad}"],
    "vv run": ["vv", "run", "{bad}"],
    "vv selectors": ["vv", "selectors", "{bad}", "--out", "o"],
    "sequence export": ["sequence", "export", "{bad}", "--format", "fprime-seq"],
    "events export": ["events", "export", "{bad}", "--format", "fprime"],
}


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "pipe.yaml"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("door", sorted(DOORS))
def test_fifo_is_refused_at_once(door: str, fifo: Path, tmp_path: Path) -> None:
    # The path as a relative ./name so the shipped-name lookups take it as a path.
    args = [f"./{fifo.name}" if a == "{bad}" else a for a in DOORS[door]]
    r = rstar(*args, cwd=tmp_path)
    assert r.returncode == 1, (door, r.stderr)
    said = r.stdout + r.stderr
    assert "FIFO" in said and "Traceback" not in said, said
    assert not (tmp_path / "o").exists()  # nothing was written


@pytest.mark.parametrize("door", sorted(DOORS))
def test_dev_zero_is_refused_at_once(door: str, tmp_path: Path) -> None:
    args = ["/dev/zero" if a == "{bad}" else a for a in DOORS[door]]
    r = rstar(*args, cwd=tmp_path)
    assert r.returncode == 1, (door, r.stderr)
    said = r.stdout + r.stderr
    assert "character device" in said and "Traceback" not in said, said
    assert not (tmp_path / "o").exists()


def test_read_regular_never_reads_past_the_cap(tmp_path: Path) -> None:
    big = tmp_path / "sparse"
    with big.open("wb") as fh:
        fh.truncate(2 * 1024**3)  # 2 GiB, no blocks: refused from st_size alone
    with pytest.raises(FileDoorError) as exc:
        read_regular(big, 1024)
    assert exc.value.reason == "too-large"
    link = tmp_path / "link"
    link.symlink_to(big)
    with pytest.raises(FileDoorError) as exc:
        read_regular(link, 1024, follow_symlinks=False)
    assert exc.value.reason == "symlink"
    small = tmp_path / "small"
    small.write_bytes(b"x" * 1024)
    assert read_regular(small, 1024) == b"x" * 1024


@pytest.mark.parametrize("kind", ["fifo", "dev-zero"])
def test_fprime_binary_sequence_door(kind: str, tmp_path: Path) -> None:
    """`rstar uplink F.bin` reads the binary through the same door."""
    bad = tmp_path / "seq.bin"
    if kind == "fifo":
        os.mkfifo(bad)
    else:
        bad.symlink_to("/dev/zero")  # an input symlink is followed; what it names is not
    r = rstar("uplink", bad, "--plant", "surrogate", "--out", "o", cwd=tmp_path)
    said = r.stdout + r.stderr
    assert r.returncode == 1 and "not a regular file" in said and "Traceback" not in said, said
    assert not (tmp_path / "o").exists()
