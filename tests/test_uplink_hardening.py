"""`rstar uplink` against an unlucky operator and a hostile file system (issue 11, §2-§4).

Real CLI subprocesses on the surrogate plant, in tmp_path, each under a timeout; a full
disk is a real small tmpfs (root) or a real RLIMIT_FSIZE; two concurrent runs are two
real processes.
"""

from __future__ import annotations

import hashlib
import json
import os
import resource
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rstar_exec.executive.eventlog import read_events
from rstar_exec.executive.state import canonical_json

ROOT = Path(__file__).resolve().parents[1]
RSTAR = str(Path(sys.executable).with_name("rstar"))
SHORT = ROOT / "sequences" / "sol-0001-drive.yaml"
SCEN = "slip-rope-noisy"


def _cmd(seq: Path, *args: str | Path) -> list[str]:
    return [RSTAR, "uplink", str(seq), "--plant", "surrogate", "--no-plot", *map(str, args)]


def uplink(seq: Path, *args: str | Path, limits=None) -> subprocess.CompletedProcess:  # noqa: ANN001
    """Run the real CLI to its end (60 s bound)."""
    return subprocess.run(
        _cmd(seq, *args), capture_output=True, text=True, timeout=60, preexec_fn=limits
    )


def long_sequence(tmp: Path, n: int = 120) -> Path:
    body = "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n" + "".join(
        "  - cmd: TRAVERSE\n    args: {distance_m: 0.3, mode: DRIVE}\n" for _ in range(n)
    )
    path = tmp / "long.yaml"
    path.write_text(
        f"sequence: sol-0098-long\nsol: 98\ndictionary: {{name: robosimian, version: 1}}\n"
        f"commands:\n{body}"
    )
    return path


def start(seq: Path, *args: str | Path) -> subprocess.Popen:
    return subprocess.Popen(
        _cmd(seq, *args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def wait_for(proc: subprocess.Popen, log: Path, completed: int, then=None) -> list[str]:  # noqa: ANN001
    """Poll ``log`` until ``completed`` commands completed (30 s bound), then call ``then``.

    The log, not the terminal, says how far the sol is: off a terminal the progress
    display prints a line every few seconds only.
    """
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        done = log.read_bytes().count(b'"CMD_COMPLETED"') if log.exists() else 0
        if done >= completed:
            if then is not None:
                then()
            return []
        if proc.poll() is not None:
            break
        time.sleep(0.002)
    raise AssertionError(f"never saw {completed} completed commands in {log}")


def edit_state(path: Path, change) -> None:  # noqa: ANN001
    """Change the payload and recompute its hash (integrity holds; validity may not)."""
    doc = json.loads(path.read_text())
    change(doc["payload"])
    doc["sha256"] = hashlib.sha256(canonical_json(doc["payload"])).hexdigest()
    path.write_text(json.dumps(doc))


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """A real sol killed mid-sequence: (sequence, state, its output folder)."""
    tmp = tmp_path_factory.mktemp("interrupted")
    seq, state, out = long_sequence(tmp), tmp / "state.json", tmp / "run"
    proc = start(seq, "--scenario", SCEN, "--seed", "7", "--state", state, "--out", out)
    wait_for(proc, out / "events.jsonl", 20, lambda: os.kill(proc.pid, signal.SIGKILL))
    proc.wait(timeout=30)
    assert json.loads(state.read_text())["payload"]["checkpoint"]["status"] == "running"
    return seq, state, out


def copy_interrupted(interrupted, tmp: Path) -> tuple[Path, Path, Path]:  # noqa: ANN001
    """A private copy of the interrupted run whose checkpoint names the copy's folder."""
    seq, state, out = interrupted
    mine_state, mine_out = tmp / "state.json", tmp / "run"
    shutil.copytree(out, mine_out)
    shutil.copy(state, mine_state)
    edit_state(mine_state, lambda p: p["checkpoint"].update(out_dir=os.path.realpath(mine_out)))
    return seq, mine_state, mine_out


@pytest.fixture
def tiny_fs(tmp_path: Path):  # noqa: ANN201
    """A real 1 MiB tmpfs (skips where mounting is not allowed)."""
    where = tmp_path / "fs"
    where.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(where)], capture_output=True
    )
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.decode().strip()}); disk-full case")
    yield where
    subprocess.run(["umount", "-l", str(where)], check=False)


def fill(where: Path) -> None:
    """Fill a file system until it has no byte left."""
    fd = os.open(where / "filler", os.O_WRONLY | os.O_CREAT | os.O_APPEND)
    try:
        for size in (65536, 4096, 512, 1):
            try:
                while os.write(fd, b"\0" * size):
                    pass
            except OSError:
                continue
    finally:
        os.close(fd)


def stderr_records(text: str) -> list[dict]:
    out = []
    for line in text.splitlines():
        if line.startswith("{"):
            out.append(json.loads(line))
    return out


# -- §2: once the robot moved, every failure is a fault, a safe stop, exit 3 ---------------


def test_out_disk_full_mid_sol_is_a_fault_and_a_safe_stop(tmp_path: Path, tiny_fs: Path) -> None:
    seq, state, out = long_sequence(tmp_path), tmp_path / "state.json", tiny_fs / "out"
    proc = start(seq, "--scenario", SCEN, "--state", state, "--out", out)
    seen = wait_for(proc, out / "events.jsonl", 10, lambda: fill(tiny_fs))
    _, err = proc.communicate(timeout=60)
    err = "".join(seen) + err
    assert proc.returncode == 3, err
    # Records go to the log while they still fit (a full tmpfs still takes an append that
    # fits in the file's last page), then to stderr: the two together hold every one.
    records = read_events(out / "events.jsonl") + stderr_records(err)
    fault = next(r for r in records if r["event"] == "FAULT")
    assert fault["args"]["kind"] == "io-failure" and "No space left" in fault["args"]["detail"]
    safe = next(r for r in records if r["event"] == "SAFE_STOP")
    assert safe["args"]["reached_safe_posture"] is True and safe["args"]["posture"] == "STOWED"
    ck = json.loads(state.read_text())["payload"]["checkpoint"]  # the state disk was fine
    assert ck["status"] == "faulted" and ck["pose"]["posture"] == "STOWED"
    # The log keeps what it could write: complete records, then the rest on stderr.
    assert "CMD_COMPLETED" in {e["event"] for e in read_events(out / "events.jsonl")[:-1]}


def test_out_file_size_limit_mid_sol_is_a_fault(tmp_path: Path) -> None:
    """The same with RLIMIT_FSIZE (works without root): writes past 40 kB get EFBIG."""

    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (40_000, 40_000))

    seq, state, out = long_sequence(tmp_path), tmp_path / "state.json", tmp_path / "out"
    r = uplink(seq, "--scenario", SCEN, "--state", state, "--out", out, limits=limit)
    assert r.returncode == 3, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fault"]["kind"] == "io-failure"
    assert summary["final_state"]["posture"] == "STOWED"
    assert "SAFE_STOP" in {rec["event"] for rec in stderr_records(r.stderr)}
    assert json.loads(state.read_text())["payload"]["checkpoint"]["status"] == "faulted"


def test_state_disk_full_mid_sol_is_a_fault_and_a_safe_stop(tmp_path: Path, tiny_fs: Path) -> None:
    seq, state, out = long_sequence(tmp_path), tiny_fs / "state.json", tmp_path / "out"
    proc = start(seq, "--scenario", SCEN, "--state", state, "--out", out)
    wait_for(proc, out / "events.jsonl", 10, lambda: fill(tiny_fs))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 3, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fault"]["kind"] == "io-failure" and "state" in summary["fault"]["message"]
    assert summary["final_state"]["posture"] == "STOWED"
    events = read_events(out / "events.jsonl")
    assert [e["event"] for e in events][-1] == "SAFE_STOP"
    assert "io-failure: could not write state" in err  # the final state could not be kept


@pytest.mark.parametrize(
    ("case", "change", "code"),
    [
        ("resume count 1e12", lambda ck: ck.update(attempt=10**12), "bad-payload"),
        (
            "snapshot position 1e300",
            lambda ck: ck["plant_snapshot"]["state"].update(position_m=1e300),
            "implausible",
        ),
        (
            "snapshot posture unknown",
            lambda ck: ck["plant_snapshot"]["state"].update(posture="FLYING"),
            "implausible",
        ),
    ],
)
def test_state_that_would_break_the_next_write_is_refused_before_motion(
    interrupted,
    tmp_path: Path,
    case: str,
    change,
    code: str,  # noqa: ANN001
) -> None:
    seq, state, _ = copy_interrupted(interrupted, tmp_path)
    edit_state(state, lambda p: change(p["checkpoint"]))
    r = uplink(seq, "--scenario", SCEN, "--seed", "7", "--state", state, "--out", tmp_path / "n")
    assert r.returncode == 0, (case, r.stderr)  # refused, kept aside, cold start: not exit 4
    first = read_events(tmp_path / "n" / "events.jsonl")[0]
    assert first["event"] == "STATE_REFUSED" and first["args"]["code"] == code, first


# -- §3: the state door -------------------------------------------------------------------


def test_sparse_2gib_state_is_refused_unread_and_kept_whole(tmp_path: Path) -> None:
    state = tmp_path / "state.json"
    with state.open("wb") as fh:
        fh.truncate(2 * 1024**3)
    os.chmod(state, 0o640)
    inode = state.stat().st_ino

    def small_memory() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (1024**3, 1024**3))

    r = uplink(SHORT, "--state", state, "--out", tmp_path / "o", limits=small_memory)
    assert r.returncode == 0, r.stderr
    kept = tmp_path / "state.json.refused"
    assert kept.stat().st_ino == inode and kept.stat().st_size == 2 * 1024**3  # moved, no copy
    assert stat.S_IMODE(kept.stat().st_mode) == 0o640  # mode kept, never widened
    assert read_events(tmp_path / "o" / "events.jsonl")[0]["args"]["code"] == "too-large"


def test_state_symlink_is_not_followed(tmp_path: Path) -> None:
    secret = tmp_path / "shadow"
    secret.write_text("root:$6$secret\n")
    os.chmod(secret, 0o640)
    link = tmp_path / "S.json"
    link.symlink_to(secret)
    r = uplink(SHORT, "--state", link, "--out", tmp_path / "o")
    assert r.returncode == 1 and "symbolic link" in r.stderr, r.stderr
    assert link.is_symlink() and secret.read_text() == "root:$6$secret\n"
    assert not list(tmp_path.glob("S.json.*")) and not (tmp_path / "o").exists()


EDITS = {
    "negative energy": lambda p: p["checkpoint"]["totals"].update(energy_j=-1e12),
    "alpha past the cap": lambda p: p["checkpoint"]["params"].update(alpha=0.9),
    "top-level rho past the cap": lambda p: p["params"].update(rho=0.9999),
    "next index past the end": lambda p: p["checkpoint"].update(next_index=500),
    "no-progress rule off unacknowledged": lambda p: p["checkpoint"]["settings"].update(
        fault_protection=False
    ),
    "bound above what ground can set": lambda p: p["lower_bounds"].update(DRIVE=1e8),
}


@pytest.mark.parametrize("case", sorted(EDITS))
def test_edited_state_with_a_good_hash_is_checked_against_the_plan(
    interrupted,
    tmp_path: Path,
    case: str,  # noqa: ANN001
) -> None:
    seq, state, run = copy_interrupted(interrupted, tmp_path)
    edit_state(state, EDITS[case])
    r = uplink(seq, "--scenario", SCEN, "--seed", "7", "--state", state, "--out", tmp_path / "n")
    assert r.returncode == 0, r.stderr
    assert "resumed" not in r.stderr
    first = read_events(tmp_path / "n" / "events.jsonl")[0]
    assert first["event"] == "STATE_REFUSED" and first["args"]["code"] == "implausible", first
    assert (tmp_path / "state.json.refused").exists()


def test_unedited_copy_resumes(interrupted, tmp_path: Path) -> None:  # noqa: ANN001
    """The control for the cases above: the same copy, unedited, resumes."""
    seq, state, run = copy_interrupted(interrupted, tmp_path)
    r = uplink(seq, "--scenario", SCEN, "--seed", "7", "--state", state, "--out", run)
    assert r.returncode == 0 and "resumed at command" in r.stderr, r.stderr


def test_refused_files_are_never_overwritten_or_lost(tmp_path: Path) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes\n")
    os.chmod(notes, 0o600)
    r1 = uplink(SHORT, "--state", notes, "--out", tmp_path / "a")
    assert r1.returncode == 0, r1.stderr
    kept = tmp_path / "notes.txt.refused"
    assert kept.read_text() == "my notes\n" and stat.S_IMODE(kept.stat().st_mode) == 0o600
    # The new state took the path; a second foreign file there is kept under a new name.
    notes.write_text("second notes\n")
    r2 = uplink(SHORT, "--state", notes, "--out", tmp_path / "b")
    assert r2.returncode == 0, r2.stderr
    assert kept.read_text() == "my notes\n"
    assert (tmp_path / "notes.txt.refused.1").read_text() == "second notes\n"
    ev = read_events(tmp_path / "b" / "events.jsonl")[0]
    assert ev["args"]["kept_as"] == str(tmp_path / "notes.txt.refused.1")


def test_unwritable_out_leaves_no_running_checkpoint(tmp_path: Path) -> None:
    blocker = tmp_path / "plain-file"
    blocker.write_text("x")
    state = tmp_path / "state.json"
    r = uplink(SHORT, "--state", state, "--out", blocker / "out")
    assert r.returncode == 1 and "nothing was executed" in r.stderr, r.stderr
    assert not state.exists()  # nothing for a next run to "resume"


def test_full_out_disk_before_the_start_is_a_refusal(tmp_path: Path, tiny_fs: Path) -> None:
    fill(tiny_fs)
    state = tmp_path / "state.json"
    r = uplink(SHORT, "--state", state, "--out", tiny_fs / "out")
    assert r.returncode == 1 and "nothing was executed" in r.stderr, r.stderr
    assert not state.exists()


# -- §4: output folders and concurrent runs ------------------------------------------------


@pytest.mark.parametrize("name", ["summary.json", "telemetry.csv", "events.jsonl"])
def test_foreign_output_names_are_refused_untouched(tmp_path: Path, name: str) -> None:
    out = tmp_path / "o"
    out.mkdir()
    (out / name).write_text("foreign,header\n1,2\n")
    r = uplink(SHORT, "--out", out)
    assert r.returncode == 1 and "already holds" in r.stderr, r.stderr
    assert (out / name).read_text() == "foreign,header\n1,2\n"


def test_output_symlink_is_never_followed(tmp_path: Path) -> None:
    outside = tmp_path / "outside.csv"
    outside.write_text("precious\n")
    out = tmp_path / "o"
    out.mkdir()
    (out / "telemetry.csv").symlink_to(outside)
    r = uplink(SHORT, "--out", out)
    assert r.returncode == 1 and outside.read_text() == "precious\n", r.stderr


def test_resume_needs_the_folders_own_marker(interrupted, tmp_path: Path) -> None:  # noqa: ANN001
    seq, state, run = copy_interrupted(interrupted, tmp_path)
    marker = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**marker, "run_id": "0" * 32}))
    held = state.read_bytes()
    r = uplink(seq, "--scenario", SCEN, "--seed", "7", "--state", state, "--out", run)
    assert r.returncode == 1 and "cannot resume" in r.stderr, r.stderr
    assert state.read_bytes() == held


def test_second_process_on_the_same_state_is_refused(tmp_path: Path) -> None:
    # Long enough that the first is still flying when the second starts.
    seq, state = long_sequence(tmp_path, 1500), tmp_path / "state.json"
    first = start(seq, "--scenario", SCEN, "--state", state, "--out", tmp_path / "a")
    try:
        wait_for(first, tmp_path / "a" / "events.jsonl", 3)
        second = uplink(seq, "--scenario", SCEN, "--state", state, "--out", tmp_path / "b")
        assert second.returncode == 1, second.stderr
        assert "in use by another rstar process" in second.stderr
        assert "nothing was executed" in second.stderr and not (tmp_path / "b").exists()
    finally:
        first.kill()
        first.communicate(timeout=60)


def test_second_process_on_the_same_out_is_refused(tmp_path: Path) -> None:
    seq, out = long_sequence(tmp_path, 1500), tmp_path / "o"
    first = start(seq, "--scenario", SCEN, "--state", tmp_path / "s1.json", "--out", out)
    try:
        wait_for(first, out / "events.jsonl", 3)
        second = uplink(seq, "--scenario", SCEN, "--state", tmp_path / "s2.json", "--out", out)
        assert second.returncode == 1 and "in use by another rstar process" in second.stderr
        assert not (tmp_path / "s2.json").exists()
    finally:
        first.kill()
        first.communicate(timeout=60)
    seqs = [e["seq"] for e in read_events(out / "events.jsonl")]
    assert seqs == list(range(len(seqs)))  # one log, no interleaving


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_termination_mid_sol_is_a_safe_stop_not_a_crash(
    tmp_path: Path, sig: signal.Signals
) -> None:
    seq, state, out = long_sequence(tmp_path), tmp_path / "state.json", tmp_path / "run"
    proc = start(seq, "--scenario", SCEN, "--seed", "7", "--state", state, "--out", out)
    wait_for(proc, out / "events.jsonl", 10, lambda: os.kill(proc.pid, sig))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 3, err
    events = read_events(out / "events.jsonl")
    names = [e["event"] for e in events]
    fault = next(e for e in events if e["event"] == "FAULT")
    assert fault["args"]["kind"] == "terminated" and fault["args"]["details"]["signal"] == sig.name
    stop = next(e for e in events if e["event"] == "SAFE_STOP")
    assert stop["args"]["reached_safe_posture"] and stop["args"]["posture"] == "STOWED"
    assert names.index("FAULT") < names.index("SAFE_STOP")
    completed = names.count("CMD_COMPLETED")
    assert 10 <= completed < 121  # stopped mid-sequence, after the request
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "faulted"
    checkpoint = json.loads(state.read_text())["payload"]["checkpoint"]
    assert checkpoint["status"] != "running"  # ended, not crashed: nothing to resume blind
    assert "Traceback" not in err
