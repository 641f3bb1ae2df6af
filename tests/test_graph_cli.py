"""`rstar graph ...` end to end: a real subprocess for the path, the CLI entry for the rest."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rstar_exec.cli import main

DATA = Path(__file__).parent / "data"


def run(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    out = capsys.readouterr()
    return info.value.code, out.out, out.err


def test_path_in_a_real_subprocess():
    rstar = shutil.which("rstar") or str(Path(sys.executable).parent / "rstar")
    done = subprocess.run(
        [rstar, "graph", "path", "DRIVE_STANCE", "WALK_STANCE"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "DRIVE_STANCE -> WALK_STANCE by energy: 2 primitives"
    assert "DRIVE_TO_HIGH" in lines[1] and "HIGH_TO_WALK" in lines[2]
    assert lines[3].split() == ["total", "2544.000", "J", "11.000", "s"]
    done = subprocess.run(
        [rstar, "graph", "path", "NOPE", "WALK_STANCE"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 1
    assert "unknown posture 'NOPE'" in done.stderr and "Traceback" not in done.stderr


def test_path_json_and_duration(capsys):
    code, out, _ = run(
        ["graph", "path", "WALK_STANCE", "STOWED", "--by", "duration", "--format", "json"], capsys
    )
    assert code == 0
    body = json.loads(out)
    assert [p["name"] for p in body["primitives"]] == [
        "WALK_TO_HIGH",
        "HIGH_TO_DRIVE",
        "DRIVE_TO_CROUCH",
        "STOW",
    ]
    assert body["duration_s"] == 28.0 and body["energy_j"] == 3238.0 and body["by"] == "duration"


def test_path_accepts_mode_names(capsys):
    code, out, _ = run(["graph", "path", "DRIVE", "SCULL", "--format", "json"], capsys)
    assert code == 0 and json.loads(out)["to"] == "SCULL_STANCE"


def test_unreachable_pair_is_exit_1(capsys):
    code, _, err = run(
        [
            "graph",
            "path",
            "WALK_STANCE",
            "STOWED",
            "--graph",
            str(DATA / "bad_graphs" / "no_return.yaml"),
        ],
        capsys,
    )
    assert code == 1 and "graph-no-return" in err  # the graph itself is refused


def test_bad_usage_is_exit_2(capsys):
    code, _, _ = run(["graph", "path", "A", "B", "--by", "beauty"], capsys)
    assert code == 2


def test_show_text_and_json(capsys):
    code, out, _ = run(["graph", "show"], capsys)
    assert code == 0 and "safe posture STOWED" in out and "HIGH_TO_WALK" in out
    code, out, _ = run(["graph", "show", "--format", "json"], capsys)
    body = json.loads(out)
    assert body["modes"] == ["DRIVE", "INCHWORM", "SCULL", "WALK"]
    assert body["lower_bounds_j_per_m"]["WALK"] == 9230.0
    assert len(body["postures"]) == 7 and len(body["sha256"]) == 64


def test_dot_to_stdout_and_file(capsys, tmp_path, monkeypatch):
    code, out, _ = run(["graph", "dot"], capsys)
    assert code == 0 and out.startswith('digraph "robosimian" {') and out.rstrip().endswith("}")
    assert out.count(" -> ") == 18  # one edge per primitive
    assert '"DRIVE_STANCE" -> "DRIVE_STANCE"' in out  # mobility self-loop
    target = tmp_path / "g.dot"
    monkeypatch.setenv("PATH", str(tmp_path))  # no `dot` here: the PNG is skipped
    code, _, err = run(["graph", "dot", "--out", str(target)], capsys)
    assert code == 0 and target.read_text() == out
    assert "not installed" in err and not (tmp_path / "g.png").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["g.dot"]  # no temp file left


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz not installed")
def test_dot_png_when_graphviz_is_installed(capsys, tmp_path):
    code, _, _ = run(["graph", "dot", "--out", str(tmp_path / "g.dot")], capsys)
    assert code == 0 and (tmp_path / "g.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.dot", "g.png"]
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "g.png").stat().st_mode & 0o777 == 0o666 & ~mask


def test_check_command(capsys):
    code, out, _ = run(["graph", "check", str(DATA / "mini_graph.yaml")], capsys)
    assert code == 0 and out == ""
    code, out, _ = run(
        ["graph", "check", "--format", "json", str(DATA / "bad_graphs" / "zero_cost_cycle.yaml")],
        capsys,
    )
    assert code == 1
    assert [d["rule"] for d in json.loads(out)] == ["graph-zero-cost-cycle"]


def test_unwritable_out_is_a_clean_error(capsys, tmp_path):
    code, _, err = run(["graph", "dot", "--out", str(tmp_path / "missing" / "g.dot")], capsys)
    assert code == 1 and "Traceback" not in err and os.listdir(tmp_path) == []


def test_check_against_a_dictionary(capsys):
    from rstar_exec.dictionary import DEFAULT_DICTIONARY_PATH

    code, out, _ = run(
        [
            "graph",
            "check",
            str(DATA / "mini_graph.yaml"),
            "--dictionary",
            str(DEFAULT_DICTIONARY_PATH),
        ],
        capsys,
    )
    assert code == 1 and "graph-dict-no-mobility" in out and "INCHWORM" in out
