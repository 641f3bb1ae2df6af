"""Work bounded by what was asked (issue 11, section 5), through the real CLI.

Campaigns: the total of run-steps, simulated seconds and report size is estimated,
printed, and refused above the limits (``--yes`` lifts the soft ones, never the hard
ceilings). Sequences: the verdict gives the unit steps, telemetry rows and bytes; a sol
over the dictionary's output constants is refused. Hostile YAML under every other cap is
refused in bounded time and memory, with at most 100 diagnostics printed.
"""

from __future__ import annotations

import json
import os
import re
import resource
import subprocess
import sys
from pathlib import Path

import pytest

import vv.budget
from rstar_exec.cli import main

ROOT = Path(__file__).resolve().parent.parent
RSTAR = str(Path(sys.executable).parent / "rstar")
HEAD = "sequence: s\nsol: 1\ndictionary: {name: robosimian, version: 1}\n"
BIG_BUDGETS = "budgets: {energy_j: 1.0e+9, duration_s: 1.0e+9}\n"


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(argv)
    out = capsys.readouterr()
    return int(info.value.code or 0), out.out, out.err


def _campaign(path: Path, *, runs: int, legs: str, policies: int = 1, levels: int = 1,
              plant: str = "surrogate", loop: str = "{chunk_runs: 1}") -> Path:  # fmt: skip
    pol = "".join(
        f"  - label: p{i}\n    policy: {{name: mab, epsilon: 0.0}}\n" for i in range(policies)
    )
    lev = "".join(f"  - name: n{i}\n" for i in range(levels))
    path.write_text(
        f"campaign: big\nplant: {plant}\nreference:\n{legs}policies:\n{pol}"
        f"noise_levels:\n{lev}runs: {runs}\nmaster_seed: 1\nloop: {loop}\n"
    )
    return path


def _line_of(path: Path, prefix: str) -> int:
    return next(i for i, t in enumerate(path.read_text().splitlines(), 1) if t.startswith(prefix))


def test_years_of_surrogate_work_are_refused_even_with_yes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    legs = "  - {mode: DRIVE, distance_m: 1000.0}\n" * 100
    path = _campaign(tmp_path / "c.yaml", runs=10_000_000, legs=legs)
    out = tmp_path / "out"
    code, _, err = run(["vv", "run", str(path), "--yes", "--out", str(out)], capsys)
    assert code == 1 and not out.exists()
    first, second = err.splitlines()
    assert first == (
        f"{path}:{_line_of(path, 'runs:')}:1: error[campaign-too-large]: this campaign asks "
        "for 2 T run-steps, above 5 G: the hard ceiling, even with --yes; lower runs, the "
        "reference legs or max_steps_per_leg"
    )
    assert second.startswith(f"{path}:{_line_of(path, 'loop:')}:1: error[campaign-too-large]: ")
    assert "report.json of 530 MB" in second


def test_pybullet_with_ten_million_runs_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _campaign(
        tmp_path / "c.yaml",
        runs=10_000_000,
        legs="  - {mode: DRIVE, distance_m: 0.7}\n",
        plant="pybullet",
    )
    code, _, err = run(["vv", "run", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 1
    assert err.startswith(f"{path}:{_line_of(path, 'runs:')}:1: error[campaign-too-large]: ")
    assert "asks for 146 M simulated seconds, above 360 k: the hard ceiling" in err


def test_a_report_of_hundreds_of_megabytes_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 64 policies x 64 noise levels x 2,001 grid points: a 10 KB file, a 702 MB report.
    path = _campaign(
        tmp_path / "c.yaml",
        runs=100,
        legs="  - {mode: DRIVE, distance_m: 0.7}\n",
        policies=64,
        levels=64,
        loop="{chunk_runs: 100, trace_runs: 1, grid_points: 2001}",
    )
    assert path.stat().st_size < 10_000
    code, _, err = run(["vv", "run", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 1
    assert err == (
        f"{path}:{_line_of(path, 'loop:')}:1: error[campaign-too-large]: this campaign asks "
        "for report.json of 702 MB, above 500 MB: the hard ceiling, even with --yes; lower "
        "loop.grid_points, loop.trace_runs or the number of cells\n"
    )


def test_estimate_is_printed_and_yes_lifts_the_soft_limit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # The soft limit lowered below the shipped smoke campaign, so --yes can be shown to work.
    monkeypatch.setattr(vv.budget, "RUN_STEPS", vv.budget.Ceiling(soft=10_000, hard=1e9))
    out = tmp_path / "out"
    code, _, err = run(["vv", "run", "ci-smoke", "--out", str(out), "--quiet"], capsys)
    shipped = ROOT / "vv" / "campaigns" / "ci-smoke.yaml"
    assert code == 1 and not out.exists()
    assert err.splitlines()[1] == (
        f"{shipped}:{_line_of(shipped, 'runs:')}:1: error[campaign-too-large]: this campaign "
        "asks for 40 k run-steps, above 10 k: the limit; pass --yes to run it anyway (hard "
        "ceiling 1 G); lower runs, the reference legs or max_steps_per_leg"
    )
    code, _, err = run(["vv", "run", "ci-smoke", "--out", str(out), "--quiet", "--yes"], capsys)
    assert code == 0
    first = err.splitlines()[0]
    m = re.fullmatch(
        r"campaign: 200 runs x 4 cells x 50 steps = 40 k run-steps, est\. [0-9.]+ s on the "
        r"surrogate on one core; report\.json ~ ([0-9.]+) kB",
        first,
    )
    assert m, first
    actual = (out / "report.json").stat().st_size
    assert 0.5 < float(m[1]) * 1000 / actual < 2.0  # the size estimate is the right size


def test_runs_override_is_bounded_and_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(
        ["vv", "run", "ci-smoke", "--runs", "4000000", "--out", str(tmp_path / "o")], capsys
    )
    assert code == 1 and not (tmp_path / "o").exists()
    assert err.splitlines()[0].startswith("campaign: 4,000,000 runs x 4 cells x 50 steps = 800 M")
    assert "lower runs (--runs 4,000,000)" in err and "pass --yes" in err


def _sequence(path: Path, body: str, n: int) -> Path:
    path.write_text(HEAD + BIG_BUDGETS + "commands:\n" + body * n)
    return path


def test_sol_over_the_unit_step_budget(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    body = "  - cmd: TRAVERSE\n    args: {distance_m: 100.0, mode: DRIVE}\n"
    path = _sequence(tmp_path / "s.yaml", body, 201)
    code, out, _ = run(["validate", "--format", "json", str(path)], capsys)
    (d,) = json.loads(out)
    assert code == 1 and d["rule"] == "unit-steps-budget"
    assert d["line"] == 6 + 2 * 200  # the 201st TRAVERSE: 201,000 steps > 200,000
    assert d["message"] == (
        "the sol takes 201,000 unit steps nominally, over the dictionary's max_sol_unit_steps "
        "of 200,000 (first exceeded at this command); split it over several sols"
    )


def test_sol_over_the_output_budget(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Each 0.1 m TRAVERSE may run to the executive's cap: 20 x 1 + 20 x ceil(120 / 2.083)
    # + 100 = 1,280 unit steps; at 160 B a row and 1,000 B of events a command, the 4,860th
    # passes 1 GB: (1,280 x 4,860 + 2 transitions) x 160 + 4,860 x 1,000 = 1,000,166,720.
    body = "  - cmd: TRAVERSE\n    args: {distance_m: 0.1, mode: DRIVE}\n"
    path = _sequence(tmp_path / "s.yaml", body, 5000)
    code, out, _ = run(["validate", "--format", "json", str(path)], capsys)
    (d,) = json.loads(out)
    assert code == 1 and d["rule"] == "output-budget"
    assert d["line"] == 6 + 2 * 4859
    assert d["message"].startswith(
        "the sol could write 1,029.0 MB of telemetry and events (6,400,000 unit steps if "
        "every TRAVERSE ran to the executive's step cap), over the dictionary's "
        "max_sol_output_bytes of 1,000.0 MB"
    )


def test_verdict_gives_steps_rows_and_bytes(capsys: pytest.CaptureFixture[str]) -> None:
    seq = ROOT / "sequences" / "sol-0001-drive.yaml"
    code, _, err = run(["validate", str(seq)], capsys)
    assert code == 0
    assert "; 30 unit steps, 32 telemetry rows, ~8.12 kB of output (at most 301 kB); " in err


def _bounded(argv: list[str], timeout: float = 30.0) -> subprocess.CompletedProcess[bytes]:
    def limit() -> None:  # 1 GiB of address space: a bounded refusal fits easily
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    return subprocess.run(
        argv, capture_output=True, timeout=timeout, preexec_fn=limit, env=env, check=False
    )


def test_300k_keys_are_refused_bounded(tmp_path: Path) -> None:
    path = tmp_path / "h.yaml"
    path.write_text(
        HEAD + "commands:\n  - cmd: STOP\n" + "".join(f"k{i}: 1\n" for i in range(300_000))
    )
    done = _bounded([RSTAR, "validate", str(path)])
    assert done.returncode == 1, done.stderr[-500:]
    assert len(done.stdout) + len(done.stderr) < 1_000
    assert done.stdout.decode().startswith(f"{path}:")
    assert ": error[yaml-too-many-nodes]: more than 150,000 nodes; no other check ran" in (
        done.stdout.decode()
    )


def test_70k_unknown_keys_print_100_diagnostics_and_a_count(tmp_path: Path) -> None:
    path = tmp_path / "h.yaml"
    path.write_text(
        HEAD + "commands:\n  - cmd: STOP\n" + "".join(f"k{i}: 1\n" for i in range(70_000))
    )
    done = _bounded([RSTAR, "validate", str(path)])
    lines = done.stdout.decode().splitlines()
    assert done.returncode == 1 and len(done.stdout) < 20_000
    assert len(lines) == 101
    assert all(": error[unknown-field]: unknown field 'k" in ln for ln in lines[:100])
    assert lines[100] == "... and 69,900 more problems (the first 100 are shown)"
    assert done.stderr.decode().splitlines()[-1] == "1 sequence checked: 70000 errors"


def test_the_benchmark_file_still_passes_the_door(tmp_path: Path) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from bench_validate import N_COMMANDS, write_sequence
    finally:
        sys.path.pop(0)
    path = tmp_path / "bench.yaml"
    write_sequence(path, N_COMMANDS)
    done = _bounded([RSTAR, "validate", str(path)], timeout=60)
    assert done.returncode == 0, done.stdout[-500:]
    assert f"valid ({N_COMMANDS} commands;" in done.stderr.decode()
