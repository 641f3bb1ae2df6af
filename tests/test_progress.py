"""The one progress display: terminal and log behaviour, and that it is alive and current.

Also the PyBullet import banner, which used to land in the same output.
"""

from __future__ import annotations

import io
import os
import pty
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from outputs_check import SEQ, uplink, vv_smoke

from rstar_exec.dictionary import load_dictionary
from rstar_exec.executive import session
from rstar_exec.executive.telemetry import read_telemetry
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.progress import LineProgress
from rstar_exec.sequence import check_file
from rstar_exec.sim.scenario import load_scenario
from rstar_exec.sim.surrogate import SurrogatePlant


class Clock:
    """A clock the test moves by hand."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_off_a_terminal_plain_lines_every_interval_and_the_last() -> None:
    buf, clock = io.StringIO(), Clock()
    shown = LineProgress(buf, tty=False, every_s=5.0, clock=clock)
    for k in range(13):  # one update a second for 12 s
        clock.t = float(k)
        shown(f"step {k}")
    shown.close()
    assert buf.getvalue() == "step 0\nstep 5\nstep 10\nstep 12\n"
    assert "\r" not in buf.getvalue()


def test_off_a_terminal_nothing_repeated_at_close() -> None:
    buf = io.StringIO()
    with LineProgress(buf, tty=False, clock=Clock()) as shown:
        shown("only")
    assert buf.getvalue() == "only\n"


def test_on_a_terminal_one_line_rewritten_and_ended() -> None:
    buf, clock = io.StringIO(), Clock()
    shown = LineProgress(buf, tty=True, refresh_s=0.1, clock=clock)
    shown("a")
    shown("b")  # same instant: throttled
    clock.t = 0.2
    shown("c")
    shown.close()
    assert buf.getvalue() == "\r\x1b[2Ka\r\x1b[2Kc\n"


def test_executive_progress_is_current_per_step_and_per_command(tmp_path: Path) -> None:
    """Every unit step reports its mode and posture; commands without motion show too."""
    dictionary, graph = load_dictionary(), load_graph()
    seq = SEQ / "sol-0003-multimode.yaml"
    plan = check_file(seq, dictionary, graph).plan
    assert plan is not None
    world = load_scenario("flat")
    texts: list[str] = []
    out = tmp_path / "out"
    session.run_sol(
        plan=plan,
        dictionary=dictionary,
        graph=graph,
        request=session.SolRequest(
            sequence_sha256=session.file_sha256(seq),
            plant="surrogate",
            scenario="flat",
            seed=0,
            out_dir=out,
            state_path=None,
            plot=False,
        ),
        loaded=session.open_state(None, dictionary.sha256),
        make_plant=lambda s, posture: SurrogatePlant(
            world, graph, np.random.default_rng(s), posture=posture
        ),
        progress=texts.append,
    )
    rows = read_telemetry(out / "telemetry.csv")
    assert len(texts) >= len(rows) + len(plan.commands)  # each primitive, each command
    pattern = re.compile(
        r"command (\d+)/7 (\w+): odometer ([\d.]+) m, ([\d,]+) J, [\d,]+ s, "
        r"mode (\w+|-), posture (\w+)"
    )
    parsed = [pattern.fullmatch(t.split("sol 3 ", 1)[1]) for t in texts]
    assert all(parsed), [t for t, p in zip(texts, parsed, strict=True) if not p][:3]
    assert {p.group(2) for p in parsed} >= {"TRAVERSE", "GOTO_POSTURE", "DOWNLINK"}
    # The line after a unit step shows that step's mode and posture and odometer.
    steps = iter(r for r in rows if r["kind"] == "mobility")
    seen = 0
    for r in steps:
        match = [
            p
            for p in parsed
            if p.group(5) == r["mode"]
            and p.group(6) == r["posture"]
            and abs(float(p.group(3)) - float(r["odometer_m"])) < 0.006
        ]
        assert match, r
        seen += 1
    assert seen == 25  # sol-0003's unit steps


def test_uplink_off_a_terminal_prints_plain_lines(tmp_path: Path) -> None:
    r = uplink(SEQ / "sol-0004-multimode-manual.yaml", "--out", tmp_path / "o", "--no-plot")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("sol 4 command")]
    assert "\r" not in r.stderr and 1 <= len(lines) <= 5  # not one per command (47)
    assert lines[-1].startswith("sol 4 command 47/47 DOWNLINK")  # the last state, current
    assert "posture STOWED" in lines[-1]


def test_vv_run_uses_the_same_display(tmp_path: Path) -> None:
    r = vv_smoke(tmp_path / "vv")
    assert r.returncode in (0, 1), r.stderr
    assert re.search(r"^vv: 1/1 chunks done, \d+ s$", r.stderr, re.M) and "\r" not in r.stderr


IMPORT = (
    "from rstar_exec.sim.pybullet.world import import_pybullet\n"
    "p = import_pybullet()\nprint('imported', p.DIRECT)\n"
)


def test_pybullet_banner_is_silenced_on_pipes() -> None:
    r = subprocess.run([sys.executable, "-c", IMPORT], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "imported 2\n"
    assert "pybullet build time" not in r.stderr


def test_pybullet_banner_is_silenced_on_a_terminal() -> None:
    """On a terminal PyBullet prints to file descriptor 1: run under a pseudo-terminal."""
    main, child = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-c", IMPORT], stdout=child, stderr=child, stdin=subprocess.DEVNULL
    )
    os.close(child)
    data = b""
    while True:
        try:
            chunk = os.read(main, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        data += chunk
    assert proc.wait(timeout=120) == 0
    os.close(main)
    text = data.decode(errors="replace")
    assert "imported 2" in text and "pybullet build time" not in text
