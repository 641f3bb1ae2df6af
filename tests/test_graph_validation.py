"""Graph validation: the bad-graph directory (each file names its rule and marks its line)."""

import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph import check_graph_file, load_graph, parse_document
from rstar_exec.yamlio import Document

DATA = Path(__file__).parent / "data"
BAD = sorted((DATA / "bad_graphs").glob("*.yaml"))
EXPECT = re.compile(r"^# expect: (\S+)$", re.MULTILINE)


def expectation(path: Path) -> tuple[str, int]:
    text = path.read_text()
    rule = EXPECT.search(text).group(1)
    lines = [i + 1 for i, line in enumerate(text.splitlines()) if "# here" in line]
    assert len(lines) == 1, f"{path.name} must mark exactly one line with '# here'"
    return rule, lines[0]


def test_the_template_is_valid():
    assert check_graph_file(DATA / "mini_graph.yaml") == []
    assert load_graph(DATA / "mini_graph.yaml").modes == ("DRIVE", "WALK")


def test_every_rule_has_a_case():
    rules = {expectation(p)[0] for p in BAD}
    assert rules >= {
        "graph-unknown-posture",
        "graph-duplicate-name",
        "graph-no-mobility",
        "graph-unreachable",
        "graph-no-return",
        "graph-bad-figure",
        "graph-zero-cost-cycle",
        "graph-mobility-endpoints",
        "graph-mode-mismatch",
        "graph-inconsistent-figure",
        "graph-no-safe",
        "graph-multiple-safe",
        "graph-unknown-mode",
        "graph-schema",
        "graph-unknown-field",
        "graph-transition-loop",
        "graph-duplicate-mobility",
        "graph-no-mode-posture",
    }


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_graph_reports_its_rule_at_its_line(path):
    rule, line = expectation(path)
    found = check_graph_file(path)
    assert any(d.rule == rule and d.line == line for d in found), [d.format() for d in found]
    with pytest.raises(InputError) as info:
        load_graph(path)
    assert any(d.rule == rule for d in info.value.diagnostics)
    assert all(d.path == str(path) for d in info.value.diagnostics)


def test_every_problem_is_reported_not_just_the_first(tmp_path):
    text = (DATA / "mini_graph.yaml").read_text()
    text = text.replace(
        "to_posture: WALK_STANCE\n    duration_s: 5.0",
        "to_posture: NOWHERE\n    duration_s: 5.0",
        1,
    )
    text = text.replace("lower_bound_j_per_m: 12.0", "lower_bound_j_per_m: 99.0")
    text = text.replace("energy_j: 20.0", "energy_j: -1.0")
    text = text.replace("  - name: WALK_TO_DRIVE", "  - name: STOW")
    bad = tmp_path / "many.yaml"
    bad.write_text(text)
    rules = sorted(d.rule for d in check_graph_file(bad))
    assert rules == ["graph-bad-figure", "graph-inconsistent-figure", "graph-unknown-posture"]
    # the schema error hides the graph-wide rules, not the per-entry ones:
    text = text.replace("energy_j: -1.0", "energy_j: 20.0")
    bad.write_text(text)
    rules = sorted(d.rule for d in check_graph_file(bad))
    assert rules == [
        "graph-duplicate-name",
        "graph-inconsistent-figure",
        "graph-unknown-posture",
        "graph-unreachable",
    ]


def test_zero_cost_cycle_is_not_reported_for_a_cheap_edge_alone(tmp_path):
    # One nearly free edge is not a cycle: the way back costs 12 J.
    text = (
        (DATA / "mini_graph.yaml")
        .read_text()
        .replace(
            "    duration_s: 5.0\n    energy_j: 12.0\n",
            "    duration_s: 5.0\n    energy_j: 0.0001\n",
            1,
        )
    )
    path = tmp_path / "g.yaml"
    path.write_text(text)
    assert check_graph_file(path) == []


def test_hostile_yaml_is_refused_through_yamlio(tmp_path):
    path = tmp_path / "alias.yaml"
    path.write_text("graph: &a mini\nversion: 1\n")
    assert [d.rule for d in check_graph_file(path)] == ["yaml-alias"]
    assert [d.rule for d in check_graph_file(tmp_path / "missing.yaml")] == ["file-unreadable"]
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n")
    assert [d.rule for d in check_graph_file(lst)] == ["yaml-not-mapping"]


_leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=8),
    st.sampled_from(["STOWED", "DRIVE", "mobility", "transition", "A"]),
)
_junk = st.recursive(
    _leaf,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(
            st.sampled_from(
                [
                    "name",
                    "kind",
                    "mode",
                    "joints",
                    "safe",
                    "from_posture",
                    "to_posture",
                    "energy_j",
                    "x",
                ]
            ),
            inner,
            max_size=5,
        ),
    ),
    max_leaves=20,
)


@settings(max_examples=150)
@given(
    st.dictionaries(
        st.sampled_from(["graph", "version", "modes", "postures", "primitives", "extra"]),
        _junk,
        max_size=6,
    )
)
def test_any_data_gives_diagnostics_never_an_exception(data):
    graph, problems = parse_document(Document(path="fuzz.yaml", data=data))
    errors = [d for d in problems if d.severity == "error"]
    assert (graph is None) == bool(errors)
    assert all(
        d.path == "fuzz.yaml" and d.line >= 1 and d.rule.startswith("graph-") for d in problems
    )


def test_header_errors_do_not_cascade():
    doc = Document(
        path="g.yaml",
        data={
            "graph": "g",
            "version": 1,
            "modes": ["DRIVE"],
            "postures": {"STOWED": {}},
            "primitives": [],
        },
    )
    graph, problems = parse_document(doc)
    assert graph is None
    assert {d.rule for d in problems} == {"graph-schema"}


def test_zero_cost_cycle_search_is_bounded(monkeypatch):
    from rstar_exec.feasibility_graph import N_JOINTS, Posture, Primitive, validation

    names = [f"P{i}" for i in range(30)]
    postures = list(
        enumerate(Posture(name=n, joints=(0.0,) * N_JOINTS, safe=(n == "P0")) for n in names)
    )
    prims = list(
        enumerate(
            Primitive(
                name=f"T{i:02d}",
                kind="transition",
                from_posture=names[i],
                to_posture=names[(i + 1) % 30],
                duration_s=1.0,
                energy_j=1e-6,
            )
            for i in range(30)
        )
    )
    doc = Document(path="g.yaml", data=None)
    # 30 edges of 1 uJ: the 30-edge ring costs 30 uJ < 1 mJ, one cycle reported once
    found = validation.check_parts(doc, (), postures, prims)
    assert [(d.rule, d.severity) for d in found] == [("graph-zero-cost-cycle", "error")]
    monkeypatch.setattr(validation, "SEARCH_BUDGET", 10)
    found = validation.check_parts(doc, (), postures, prims)
    assert ("graph-zero-cost-cycle", "warning") in [(d.rule, d.severity) for d in found]
    assert any("too many near-free" in d.message for d in found)
