"""Issue 2's hostile inputs: each gives one located diagnostic and exit 1, never a traceback.

Run through the real ``rstar`` CLI: in-process through ``rstar_exec.cli.main`` (what the
console script calls) for every case, and as a subprocess of the installed script for
the worst ones.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rstar_exec.cli import main

HEAD = "sequence: hostile\nsol: 1\ndictionary: {name: robosimian, version: 1}\n"
LAUGHS = (
    "\n".join(
        ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
        + [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]
    )
    + "\n"
)

CASES: dict[str, tuple[str | bytes, str]] = {
    "not-yaml": ("sequence: [1, 2\ncommands: {\n", "yaml-syntax"),
    "binary": (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", "yaml-encoding"),
    "empty": ("", "yaml-empty"),
    "only-comments": ("# nothing here\n", "yaml-empty"),
    "list-top-level": ("- cmd: STOP\n- cmd: DOWNLINK\n", "yaml-not-mapping"),
    "scalar-top-level": ("just a string\n", "yaml-not-mapping"),
    "python-tag": (
        HEAD + "commands: !!python/object/apply:os.system ['touch PWNED']\n",
        "yaml-tag",
    ),
    "local-tag": (HEAD + "commands:\n  - !cmd STOP\n", "yaml-tag"),
    "billion-laughs": (LAUGHS, "yaml-alias"),
    "merge-key": (HEAD + "base: &b {cmd: STOP}\ncommands:\n  - <<: *b\n", "yaml-alias"),
    "duplicate-key": (HEAD + "sol: 2\ncommands:\n  - cmd: STOP\n", "yaml-duplicate-key"),
    "nan": (HEAD + "commands:\n  - {cmd: WAIT, args: {duration_s: .NaN}}\n", "yaml-non-finite"),
    "inf": (HEAD + "commands:\n  - {cmd: WAIT, args: {duration_s: -.inf}}\n", "yaml-non-finite"),
    "overflow": (
        HEAD + "commands:\n  - {cmd: WAIT, args: {duration_s: 1.0e+999}}\n",
        "yaml-non-finite",
    ),
    # YAML 1.1 needs a signed exponent: 1.5e3 would be the string '1.5e3', not a number
    "unsigned-exponent": (
        HEAD + "commands:\n  - {cmd: WAIT, args: {duration_s: 1.5e3}}\n",
        "yaml-ambiguous",
    ),
    "bool-for-number": (
        HEAD + "commands:\n  - {cmd: WAIT, args: {duration_s: true}}\n",
        "argument-type",
    ),
    "yes-for-bool": (
        HEAD + "commands:\n  - {cmd: SET_ARTICULATION, args: {enabled: on}}\n",
        "yaml-ambiguous",
    ),
    "string-for-number": (
        HEAD + "commands:\n  - {cmd: WAIT, args: {duration_s: '30'}}\n",
        "argument-type",
    ),
    "huge-int": (
        HEAD + "commands:\n  - {cmd: DOWNLINK, args: {priority: " + "9" * 40 + "}}\n",
        "out-of-range",
    ),
    "deep": (HEAD + "commands: " + "[" * 5000 + "]" * 5000 + "\n", "yaml-too-deep"),
    "string-of-10MB": (
        HEAD + "description: '" + "x" * (10 * 1024 * 1024) + "'\ncommands:\n  - cmd: STOP\n",
        "yaml-too-large",
    ),
    "string-of-1MB": (
        HEAD + "description: '" + "x" * (1024 * 1024) + "'\ncommands:\n  - cmd: STOP\n",
        "yaml-scalar-too-long",
    ),
    "over-the-cap": (HEAD + "commands:\n" + "  - cmd: STOP\n" * 400_000, "yaml-too-large"),
}


def _write(tmp_path: Path, name: str, body: str | bytes) -> Path:
    path = tmp_path / f"{name}.yaml"
    if isinstance(body, bytes):
        path.write_bytes(body)
    else:
        path.write_text(body, encoding="utf-8")
    return path


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(args)
    out, err = capsys.readouterr()
    return int(exc.value.code or 0), out, err


@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_input_gives_one_located_diagnostic(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    body, rule = CASES[name]
    path = _write(tmp_path, name, body)
    monkeypatch.chdir(tmp_path)
    start = time.perf_counter()
    code, out, err = _run(["validate", str(path), "--format", "json"], capsys)
    elapsed = time.perf_counter() - start
    assert code == 1
    assert "Traceback" not in out + err
    diags = json.loads(out)
    assert [d["rule"] for d in diags] == [rule]
    assert diags[0]["path"] == str(path) and diags[0]["line"] >= 1
    assert not (tmp_path / "PWNED").exists()  # no tag ever built an object
    assert elapsed < 30  # generous: "no hang", not a speed claim


def test_located_where_the_problem_is(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(
        tmp_path,
        "dup",
        HEAD + "commands:\n  - cmd: WAIT\n    args: {duration_s: 1.0, duration_s: 2.0}\n",
    )
    _, out, _ = _run(["validate", str(path)], capsys)
    assert out.startswith(f"{path}:6:29: error[yaml-duplicate-key]: duplicate key 'duration_s'")


@pytest.mark.skipif(
    shutil.which("rstar") is None and not Path(sys.executable).with_name("rstar").exists(),
    reason="console script not installed",
)
@pytest.mark.parametrize("name", ["python-tag", "billion-laughs", "string-of-10MB", "binary"])
def test_installed_console_script(name: str, tmp_path: Path) -> None:
    body, rule = CASES[name]
    path = _write(tmp_path, name, body)
    script = Path(sys.executable).with_name("rstar")
    exe = str(script) if script.exists() else "rstar"
    proc = subprocess.run(
        [exe, "validate", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
        env={**os.environ, "PYTHONWARNINGS": ""},
    )
    assert proc.returncode == 1
    assert "Traceback" not in proc.stdout + proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1 and f"error[{rule}]" in lines[0]
    assert lines[0].startswith(f"{path}:")
    assert not (tmp_path / "PWNED").exists()


def test_usage_error_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["validate", "--format", "xml", "x.yaml"], capsys)
    assert code == 2 and "Traceback" not in err
    code, _, _ = _run(["validate"], capsys)
    assert code == 2


def test_directory_and_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["validate", str(tmp_path), str(tmp_path / "nope.yaml")], capsys)
    assert code == 1
    assert out.count("error[file-unreadable]") == 2


def test_bad_dictionary_or_graph_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    seq = Path(__file__).parent.parent / "sequences" / "sol-0001-drive.yaml"
    bad = _write(tmp_path, "d", "name: robosimian\n")
    code, out, err = _run(["validate", str(seq), "--dictionary", str(bad)], capsys)
    assert code == 1 and "Traceback" not in out + err
    assert f"{bad}:" in err and "dictionary-schema" in err
    code, out, err = _run(["validate", str(seq), "--graph", str(bad)], capsys)
    assert code == 1 and "Traceback" not in out + err and f"{bad}:" in err
