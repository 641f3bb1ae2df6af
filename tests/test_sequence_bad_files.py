"""Every file in tests/bad_sequences/ fails through the real CLI with exactly its rule."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from rstar_exec.cli import main
from rstar_exec.sequence import RULES

BAD = Path(__file__).parent / "bad_sequences"
FILES = sorted(BAD.glob("*.yaml"))
# Rules that no file can trigger through the CLI, with why (tested in test_sequence_flight):
API_ONLY = {
    "unsafe-end": "load_graph refuses a graph with a posture that cannot return to safe",
    "too-many-commands": "needs > 100,000 commands; tested with a small-cap dictionary",
    "sequence-incomplete": "only make_plan() on a partly parsed sequence",
    "unit-steps-budget": "needs a 201-command file; generated in test_work_bounds",
    "output-budget": "needs a 5,000-command file; generated in test_work_bounds",
}


def _header(path: Path, key: str) -> str | None:
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines()[:3]:
        m = re.match(rf"#\s*{key}:\s*(\S+)", line)
        if m:
            return m.group(1)
    return None


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """Run ``rstar`` in-process the way the console script does; return (code, out, err)."""
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return int(exc.value.code or 0), out, err


def test_there_is_a_bad_file_per_rule() -> None:
    expected = {_header(f, "expect") for f in FILES}
    missing = set(RULES) - expected - set(API_ONLY)
    assert not missing, f"rules without a bad sequence: {sorted(missing)}"
    assert None not in expected, "every bad file names its rule in an '# expect:' header"


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_bad_file_fails_with_its_rule(path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rule = _header(path, "expect")
    args = ["validate", str(path), "--format", "json"]
    graph = _header(path, "graph")
    if graph:
        args += ["--graph", str(BAD / graph)]
    code, out, err = run_cli(args, capsys)
    assert code == 1
    assert "Traceback" not in out + err
    diags = json.loads(out)
    assert {d["rule"] for d in diags} == {rule}
    assert len(diags) == 1
    (d,) = diags
    assert d["path"] == str(path) and d["severity"] == "error"
    n_lines = max(1, len(path.read_text(encoding="utf-8").splitlines()))
    assert 1 <= d["line"] <= n_lines and d["column"] >= 1
    # the text form carries the same diagnostic
    code, out, _ = run_cli(args[:2] + args[4:], capsys)
    assert code == 1
    assert f"{path}:{d['line']}:{d['column']}: error[{rule}]: " in out


def test_shipped_sequences_pass(capsys: pytest.CaptureFixture[str]) -> None:
    seqs = sorted(str(p) for p in (Path(__file__).parent.parent / "sequences").glob("*.yaml"))
    assert len(seqs) >= 4
    code, out, err = run_cli(["validate", *seqs], capsys)
    assert (code, out) == (0, "")
    assert f"{len(seqs)} sequences checked: valid" in err


def test_valid_json_is_an_empty_list(capsys: pytest.CaptureFixture[str]) -> None:
    seq = Path(__file__).parent.parent / "sequences" / "sol-0003-multimode.yaml"
    code, out, _ = run_cli(["validate", str(seq), "--format", "json"], capsys)
    assert (code, json.loads(out)) == (0, [])


def test_all_bad_files_at_once_report_every_file(capsys: pytest.CaptureFixture[str]) -> None:
    plain = [f for f in FILES if not _header(f, "graph")]
    code, out, _ = run_cli(["validate", *map(str, plain), "--format", "json"], capsys)
    assert code == 1
    assert {d["path"] for d in json.loads(out)} == {str(f) for f in plain}


def test_console_script_on_the_shipped_sequences() -> None:
    import subprocess
    import sys

    root = Path(__file__).parent.parent
    exe = Path(sys.executable).with_name("rstar")
    if not exe.exists():
        pytest.skip("console script not installed")
    seqs = sorted(str(p) for p in (root / "sequences").glob("*.yaml"))
    proc = subprocess.run(
        [str(exe), "validate", *seqs], capture_output=True, text=True, timeout=60, cwd=root
    )
    assert (proc.returncode, proc.stdout) == (0, "")
    bad = [str(BAD / "unknown-command.yaml"), *seqs]
    proc = subprocess.run(
        [str(exe), "validate", *bad], capture_output=True, text=True, timeout=60, cwd=root
    )
    assert proc.returncode == 1 and "error[unknown-command]" in proc.stdout


def test_text_mode_prints_a_verdict_per_file(capsys: pytest.CaptureFixture[str]) -> None:
    seq = Path(__file__).parent.parent / "sequences" / "sol-0002-drive-rstar-params.yaml"
    bad = BAD / "unknown-command.yaml"
    code, _, err = run_cli(["validate", str(seq), str(bad)], capsys)
    assert code == 1
    assert f"{seq}: valid (6 commands; estimate " in err and "of 30,000 J" in err
    assert f"{bad}: invalid (1 problem)" in err
