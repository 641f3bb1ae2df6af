"""Errors as good for every file as for sequences, through the real CLI.

Bad campaigns (``rstar vv run``), scenarios (``rstar uplink --scenario``), graphs,
dictionaries and sequences give ``path:line:col: error[RULE]: message`` in the project's
words: did-you-mean for unknown fields, tags and names, patterns said in words, YAML
syntax problems explained, and never the phrasing of pydantic or PyYAML.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.cli import main
from rstar_exec.errors import InputError
from rstar_exec.schema_errors import describe_pattern, did_you_mean
from rstar_exec.yamlio import SKIPPED, load_text

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).parent / "data"
SEQ = ROOT / "sequences" / "sol-0001-drive.yaml"
CAMPAIGNS = sorted((DATA / "bad_campaigns").glob("*.yaml"))
SCENARIOS = sorted((DATA / "bad_scenarios").glob("*.yaml"))
LIBRARY_WORDS = (
    "Input should",
    "String should",
    "found character",
    "Extra inputs",
    "type=",
    "For further information",
    "Input tag",
    "Field required",
    "Value should",
    "Tuple should",
    "List should",
    "Dictionary should",
    "cannot start any token",
    "while scanning",
    "while parsing",
)


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(argv)
    out = capsys.readouterr()
    return int(info.value.code or 0), out.out, out.err


def _header(path: Path, key: str) -> str:
    for line in path.read_text().splitlines():
        if line.startswith(f"# {key}: "):
            return line[len(f"# {key}: ") :]
    raise AssertionError(f"{path.name} has no '# {key}:' header")


def _line_of(path: Path, needle: str) -> int:
    for i, line in enumerate(path.read_text().splitlines(), 1):
        if not line.startswith("#") and needle in line:
            return i
    raise AssertionError(f"{needle!r} not in {path.name}")


def _one_diagnostic(err: str, path: Path) -> tuple[int, int, str, str]:
    lines = [ln for ln in err.splitlines() if ln.startswith(str(path))]
    assert len(lines) == 1, err
    m = re.match(rf"^{re.escape(str(path))}:(\d+):(\d+): error\[([a-z-]+)\]: (.*)$", lines[0])
    assert m, lines[0]
    return int(m[1]), int(m[2]), m[3], m[4]


@pytest.mark.parametrize("path", CAMPAIGNS, ids=[p.stem for p in CAMPAIGNS])
def test_bad_campaign(path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "out"
    code, _, err = run(["vv", "run", str(path), "--out", str(out_dir), "--quiet"], capsys)
    assert code == 1 and not out_dir.exists()
    line, _, rule, message = _one_diagnostic(err, path)
    assert rule == _header(path, "expect")
    assert line == _line_of(path, _header(path, "at"))
    assert message.startswith(_header(path, "message"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_bad_scenario(path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "out"
    argv = ["uplink", str(SEQ), "--scenario", str(path), "--out", str(out_dir)]
    code, _, err = run(argv, capsys)
    assert code == 1 and not out_dir.exists()
    line, _, rule, message = _one_diagnostic(err, path)
    assert rule == _header(path, "expect")
    assert line == _line_of(path, _header(path, "at"))
    assert message.startswith(_header(path, "message"))


def test_unknown_field_is_shown_at_its_key(capsys: pytest.CaptureFixture[str]) -> None:
    path = DATA / "bad_campaigns" / "unknown-bound-field.yaml"
    code, _, err = run(["vv", "run", str(path), "--quiet", "--out", "/nonexistent/x"], capsys)
    line, col, _, _ = _one_diagnostic(err, path)
    text = path.read_text().splitlines()[line - 1]
    assert code == 1 and text[col - 1 :].startswith("margin: 150.0")


def _bad_dictionary(tmp_path: Path, old: str, new: str) -> Path:
    text = (ROOT / "rstar_exec" / "dictionary" / "data" / "robosimian.yaml").read_text()
    assert old in text
    path = tmp_path / "d.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


def _walk_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> list[str]:
    """Every diagnostic text the bad files of the suite produce, through the CLI."""
    texts = []
    for path in CAMPAIGNS:
        texts.append(run(["vv", "run", str(path), "--out", str(tmp_path / "o")], capsys)[2])
    for path in SCENARIOS:
        argv = ["uplink", str(SEQ), "--scenario", str(path), "--out", str(tmp_path / "o")]
        texts.append(run(argv, capsys)[2])
    bad = Path(__file__).parent / "bad_sequences"
    for path in sorted(bad.glob("*.yaml")):
        graph = re.search(r"^#\s*graph:\s*(\S+)", path.read_text(), re.MULTILINE)
        extra = ["--graph", str(bad / graph[1])] if graph else []
        texts.append(run(["validate", str(path), *extra], capsys)[1])
    for path in sorted((DATA / "bad_graphs").glob("*.yaml")):
        texts.append(run(["graph", "check", str(path)], capsys)[1])
    edits = [
        ("category: mobility", "category: flying"),
        ("  xi_min_m: 0.005", "  xi_min_m: '0.005'"),
        ("  rho: 0.05", "  rho: 1.5"),
        ("  alpha: 0.1", "  alpha: 0.1\n  beta: 1"),
        ("name: robosimian", "name: Robo Simian"),
        ("version: 1", "version: 1.5"),
        ("  xi_min_m: 0.005", "\txi_min_m: 0.005"),
        ("  xi_min_m: 0.005", "  xi_min_m: 0.005\n  xi_min_m: 0.005"),
        ("  xi_min_m: 0.005", "  xi_min_m: @x"),
        ("  xi_min_m: 0.005", "  xi_min_m: [0.005"),
        ("  xi_min_m: 0.005", "  xi_min_m: 0.005\n - a"),
    ]
    for i, (old, new) in enumerate(edits):
        sub = tmp_path / f"d{i}"
        sub.mkdir()
        path = _bad_dictionary(sub, old, new)
        texts.append(run(["validate", "--dictionary", str(path), str(SEQ)], capsys)[2])
    return texts


def test_no_library_wording_leaks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    texts = _walk_outputs(tmp_path, capsys)
    assert len(texts) > 60 and all(t.strip() for t in texts)
    for text in texts:
        for phrase in LIBRARY_WORDS:
            assert phrase not in text, f"library wording {phrase!r} in:\n{text}"
        assert "Traceback" not in text


def test_yaml_error_says_the_other_checks_were_skipped(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(SEQ.read_text().replace("commands:\n", "commands:\n\t\n", 1))
    code, out, _ = run(["validate", "--format", "json", str(path)], capsys)
    (d,) = json.loads(out)
    assert code == 1 and d["rule"] == "yaml-syntax"
    assert d["message"] == (
        "not valid YAML: tab characters are not allowed for indentation in YAML; use "
        "spaces; no other check ran on this file"
    )
    missing = tmp_path / "missing.yaml"
    code, out, _ = run(["validate", "--format", "json", str(missing)], capsys)
    (d,) = json.loads(out)
    assert d["rule"] == "file-unreadable" and d["message"].endswith(
        "; no other check ran on this file"
    )


def test_posture_prefix_suggests_the_stance(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        "sequence: s\nsol: 1\ndictionary: {name: robosimian, version: 1}\ncommands:\n"
        "  - cmd: GOTO_POSTURE\n    args: {posture: WALK}\n"
    )
    code, out, _ = run(["validate", str(path)], capsys)
    assert code == 1
    assert out.startswith(f"{path}:6:21: error[not-in-enum]: GOTO_POSTURE.posture = 'WALK' is not")
    assert out.rstrip().endswith("; did you mean 'WALK_STANCE'?")


def test_did_you_mean_prefers_case_then_prefix_then_edits() -> None:
    assert did_you_mean("walk_stance", ["WALK_STANCE", "WALK"]) == "; did you mean 'WALK_STANCE'?"
    assert did_you_mean("WALK", ["STOWED", "WALK_STANCE"]) == "; did you mean 'WALK_STANCE'?"
    assert did_you_mean("margin", ["margin_rel", "margin_j"]) == "; did you mean 'margin_j'?"
    assert did_you_mean("slope", ["from_m", "slope_deg"]) == "; did you mean 'slope_deg'?"
    assert did_you_mean("TRAVRSE", ["TRAVERSE", "WAIT"]) == "; did you mean 'TRAVERSE'?"
    assert did_you_mean("xyzzy", ["TRAVERSE", "WAIT"]) == ""
    # the word begins a choice: that beats a choice the word merely holds
    assert did_you_mean("ABCDEF", ["ABCD", "ABCDEFGH"]) == "; did you mean 'ABCDEFGH'?"
    assert did_you_mean("ab", ["abc_long"]) == ""  # two letters match too much


@pytest.mark.parametrize(
    ("pattern", "words"),
    [
        (
            r"^[a-z0-9][a-z0-9._-]*$",
            "lowercase letters, digits, '.', '_' and '-', starting with a lowercase letter "
            "or a digit",
        ),
        (r"^[A-Z][A-Z0-9_]*$", "capital letters, digits and '_', starting with a capital letter"),
        (
            r"^[a-z][a-z0-9_-]{0,63}$",
            "lowercase letters, digits, '_' and '-', starting with a lowercase letter "
            "(at most 64 characters)",
        ),
        (r"^[0-9a-f]{64}$", "64 lowercase hexadecimal digits (a sha256)"),
    ],
)
def test_patterns_in_words(pattern: str, words: str) -> None:
    assert describe_pattern(pattern) == words


def test_sequence_name_pattern_in_words(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(SEQ.read_text().replace("\nsequence: ", "\nsequence: Bad_", 1))
    code, out, _ = run(["validate", str(path)], capsys)
    line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if "Bad_" in t)
    assert code == 1
    assert out.startswith(f"{path}:{line}:11: error[field-invalid]: sequence: 'Bad_")
    assert out.rstrip().endswith(
        "must be lowercase letters, digits, '.', '_' and '-', starting with a lowercase "
        "letter or a digit"
    )


@pytest.mark.parametrize(
    ("name", "hint"),
    [("slip-rop", "; did you mean 'slip-rope'?"), ("nowhere/flat.yaml", "; did you mean 'flat'?")],
)
def test_unknown_scenario_lists_the_shipped_ones(
    name: str, hint: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(
        ["uplink", str(SEQ), "--scenario", name, "--out", str(tmp_path / "o")], capsys
    )
    assert code == 1 and not (tmp_path / "o").exists()
    from rstar_exec.sim.scenario import shipped_scenarios

    shipped = shipped_scenarios()
    assert {"flat", "slip-rope", "test-ditch", "train-pallet"} <= set(shipped)
    assert err == (
        f"rstar: error[scenario-unknown]: no scenario '{name}': it is neither a file nor a "
        f"shipped scenario (shipped: {', '.join(shipped)}){hint}\n"
    )
    assert f"{name}:1:1" not in err


def test_unknown_campaign_lists_the_shipped_ones(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(["vv", "run", "fig8-nois"], capsys)
    assert code == 1
    assert err.startswith("rstar: error[campaign-unknown]: no campaign 'fig8-nois': it is")
    assert err.rstrip().endswith("; did you mean 'fig8-noise'?")


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "  xi_min_m: 0.005",
            "  xi_min_m: 1.0e-300",
            "constants.xi_min_m: must be at least 0.0001",
        ),
        (
            "  no_progress_time_s: 120.0",
            "  no_progress_time_s: 1.0e-300",
            "constants.no_progress_time_s: must be at least 1",
        ),
        (
            "  no_progress_distance_m: 0.05",
            "  no_progress_distance_m: 1.0e-300",
            "constants.no_progress_distance_m: must be at least 0.0001",
        ),
        ("opcode: 0x0101", "opcode: 0", "commands.TRAVERSE.opcode: must be at least 1 (got 0)"),
    ],
)
def test_dictionary_physical_minima(
    old: str, new: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _bad_dictionary(tmp_path, old, new)
    code, _, err = run(["validate", "--dictionary", str(path), str(SEQ)], capsys)
    line = _line_of(path, new.strip())
    assert code == 1
    assert err.startswith(f"{path}:{line}:")
    assert f": error[dictionary-schema]: {message}" in err.splitlines()[0]


def _graph_with(tmp_path: Path, old: str, new: str) -> Path:
    text = (DATA / "mini_graph.yaml").read_text()
    assert old in text, old
    path = tmp_path / "g.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "rule", "message"),
    [
        (
            "distance_m: 0.1",
            "distance_m: 1.0e-300",
            "graph-bad-figure",
            "a mobility primitive must cover a unit distance of at least 1 mm, not 1e-300 m",
        ),
        (
            "duration_s: 2.0",
            "duration_s: 1.0e-300",
            "graph-bad-figure",
            "primitives[0].duration_s: must be at least 0.001 (got 1e-300)",
        ),
    ],
)
def test_graph_physical_minima(
    old: str, new: str, rule: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _graph_with(tmp_path, old, new)
    code, out, _ = run(["graph", "check", "--format", "json", str(path)], capsys)
    diags = [d for d in json.loads(out) if d["line"] == _line_of(path, new)]
    assert code == 1 and [d["rule"] for d in diags] == [rule]
    assert diags[0]["message"].endswith(message)


def test_graph_dot_refuses_an_image_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    code, _, err = run(["graph", "dot", "--out", str(tmp_path / "g.png")], capsys)
    assert code == 2 and list(tmp_path.iterdir()) == []
    assert f"--out names the DOT text file, and {tmp_path / 'g.png'} is an image name" in err
    monkeypatch.setenv("PATH", str(tmp_path))  # no Graphviz: the DOT text alone
    code, out, _ = run(["graph", "dot", "--out", str(tmp_path / "g.dot")], capsys)
    assert code == 0 and out == f"wrote {tmp_path / 'g.dot'}\n"  # once
    assert (tmp_path / "g.dot").read_text().startswith("digraph")


YAML_ALPHABET = "ab1: -[]{}'\"\t\n #&*!|>%@`,?.\\\x00"


@settings(max_examples=400, deadline=None)
@given(st.text(alphabet=YAML_ALPHABET, min_size=1, max_size=40))
def test_every_yaml_refusal_is_in_plain_words(text: str) -> None:
    try:
        load_text(text, "f.yaml")
    except InputError as exc:
        for d in exc.diagnostics:
            assert d.message.endswith(SKIPPED)
            assert d.rule.startswith("yaml-")
            for phrase in LIBRARY_WORDS:
                assert phrase not in d.message


@given(
    st.lists(st.from_regex(r"[A-Z][A-Z_]{3,12}", fullmatch=True), min_size=1, max_size=8),
    st.data(),
)
def test_did_you_mean_finds_a_choice_from_its_start(
    choices: list[str], data: st.DataObject
) -> None:
    target = data.draw(st.sampled_from(choices))
    word = target[: data.draw(st.integers(3, len(target)))]
    hint = did_you_mean(word, choices)
    suggested = hint.removeprefix("; did you mean '").removesuffix("'?")
    assert suggested in choices and word in suggested
    assert did_you_mean(target.lower(), choices) == f"; did you mean '{target}'?"
