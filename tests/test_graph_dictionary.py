"""The graph against the command dictionary: shipped pair agrees; each mismatch is named."""

from pathlib import Path

import pytest

from rstar_exec.dictionary import DEFAULT_DICTIONARY_PATH, load_dictionary, load_dictionary_text
from rstar_exec.feasibility_graph import check_against_dictionary, load_graph

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def shipped_text():
    return Path(DEFAULT_DICTIONARY_PATH).read_text()


def test_shipped_graph_and_dictionary_agree():
    graph, dictionary = load_graph(), load_dictionary()
    assert check_against_dictionary(graph, dictionary) == []
    assert graph.modes == dictionary.modes  # R*'s action order
    assert set(dictionary.postures) == set(graph.postures)


def test_a_small_graph_misses_modes_and_postures():
    graph = load_graph(DATA / "mini_graph.yaml")
    found = check_against_dictionary(graph, load_dictionary())
    errors = {(d.rule, d.message.split()[1]) for d in found if d.severity == "error"}
    assert ("graph-dict-no-mobility", "INCHWORM") in errors
    assert ("graph-dict-no-mobility", "SCULL") in errors
    assert ("graph-dict-no-mobility", "DRIVE") not in errors
    assert ("graph-dict-unknown-posture", "CROUCH") in errors
    assert ("graph-dict-unknown-posture", "STOWED") not in errors
    assert all(
        d.path == str(DATA / "mini_graph.yaml") and d.line == 4
        for d in found
        if d.rule.startswith("graph-dict-no")
    )


def test_a_new_traverse_mode_needs_a_primitive(shipped_text):
    text = shipped_text.replace(
        "values: [DRIVE, INCHWORM, SCULL, WALK]", "values: [DRIVE, INCHWORM, SCULL, WALK, ROLL]", 1
    )
    assert text != shipped_text
    found = check_against_dictionary(load_graph(), load_dictionary_text(text))
    assert [(d.rule, d.severity) for d in found] == [("graph-dict-no-mobility", "error")]
    assert "ROLL" in found[0].message and "TRAVERSE" in found[0].message


def test_a_precondition_posture_must_exist(shipped_text):
    text = shipped_text.replace(
        "- {posture: STOWED, description: the body must rest still",
        "- {posture: KNEEL, description: the body must rest still",
        1,
    )
    assert text != shipped_text
    found = check_against_dictionary(load_graph(), load_dictionary_text(text))
    assert [d.rule for d in found] == ["graph-dict-unknown-posture"]
    assert "KNEEL" in found[0].message and "precondition" in found[0].message


def test_order_and_unnamed_posture_are_warnings(shipped_text):
    text = shipped_text.replace(
        "values: [DRIVE, INCHWORM, SCULL, WALK]", "values: [INCHWORM, DRIVE, SCULL, WALK]", 1
    )
    text = text.replace("values: [STOWED, CROUCH, HIGH_STANCE,", "values: [STOWED, HIGH_STANCE,")
    found = check_against_dictionary(load_graph(), load_dictionary_text(text))
    assert sorted((d.rule, d.severity) for d in found) == [
        ("graph-dict-mode-order", "warning"),
        ("graph-dict-unnamed-posture", "warning"),
    ]
