"""The model product: round trip bit for bit, its JSON Schema, and every refusal located."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator
from learn_chain import chain_set

from rstar_exec.dictionary import load_dictionary
from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph.loader import load_graph
from rstar_exec.learn.model import FitConfig, FittedModel, fit_model
from rstar_exec.learn.product import _dump, _number, encode_model, load_model, payload_sha256
from rstar_exec.learn.product_schema import model_schema
from rstar_exec.learn.reward import load_reward_config
from rstar_exec.yamlio import load_text

D = load_dictionary()
G = load_graph()


@pytest.fixture(scope="module")
def fitted() -> FittedModel:
    ts = chain_set(modes=tuple(D.modes), pins=(D.sha256, G.sha256))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return fit_model(ts, FitConfig(max_features=3))


@pytest.fixture()
def model_file(tmp_path: Path, fitted: FittedModel) -> Path:
    p = tmp_path / "model.json"
    p.write_bytes(encode_model(fitted, load_reward_config()))
    return p


def _rewrite(path: Path, change: Any, *, rehash: bool = True, plain: bool = False) -> None:
    """Change the file's data; write it as the product does, or ``plain`` by json.dumps."""
    doc = json.loads(path.read_text())
    change(doc)
    if rehash:
        doc["sha256"] = payload_sha256(doc["payload"])
    path.write_text(json.dumps(doc, indent=1) if plain else _dump(doc))


def _refusal(path: Path) -> str:
    with pytest.raises(InputError) as info:
        load_model(path, D, G)
    return "\n".join(d.format() for d in info.value.diagnostics)


def test_round_trip_predicts_exactly_what_the_fit_did(model_file: Path, fitted: FittedModel):
    loaded = load_model(model_file, D, G)
    X = chain_set(seed=5, modes=tuple(D.modes)).S
    X = np.vstack([X, X * 3.0, -X])  # far outside the training range too: border bins
    np.testing.assert_array_equal(loaded.q.q(X), fitted.q.q(X))
    assert loaded.modes == tuple(D.modes)
    assert loaded.payload.selected == [fitted.q.feature_names[k] for k in fitted.q.selected]
    assert loaded.payload.training.iterations_run == fitted.summary.iterations_run
    assert loaded.sha256 == json.loads(model_file.read_text())["sha256"]


def test_the_file_holds_the_pins_tables_and_summary(model_file: Path) -> None:
    p = json.loads(model_file.read_text())["payload"]
    assert p["dictionary_sha256"] == D.sha256 and p["graph_sha256"] == G.sha256
    assert p["modes"] == list(D.modes) and p["features"] == ["noise", "t", "flat"]
    assert [t["mode"] for t in p["tables"]] == list(D.modes)
    assert all(len(f["constants"]) == p["bins"] for t in p["tables"] for f in t["features"])
    assert p["training"]["episodes_by_kind"] == {"expert": 5, "perturbed": 5}
    assert p["training"]["dropped_features"] == ["flat"]
    assert p["reward"]["version"] == 2 and p["fit"]["gamma"] == 0.8


def test_the_json_schema_is_valid_and_accepts_the_file(model_file: Path) -> None:
    schema = model_schema()
    Draft202012Validator.check_schema(schema)
    assert schema["$id"] == "urn:rstar-exec:schema:model"
    doc = json.loads(model_file.read_text())
    assert list(Draft202012Validator(schema).iter_errors(doc)) == []
    doc["version"] = 2
    doc["payload"]["tables"][0]["features"][0]["std"] = -1.0
    messages = [e.message for e in Draft202012Validator(schema).iter_errors(doc)]
    assert any("1 was expected" in m for m in messages)
    assert any("less than or equal to the minimum of 0.0" in m for m in messages)


def test_a_tampered_table_is_refused_by_its_checksum(model_file: Path) -> None:
    def bump(doc: dict[str, Any]) -> None:
        doc["payload"]["tables"][1]["features"][0]["constants"][3] += 1e-9

    _rewrite(model_file, bump, rehash=False, plain=True)
    text = _refusal(model_file)
    assert "error[model-checksum]" in text and "altered or is corrupt" in text
    assert text.startswith(f"{model_file}:1:1:")  # json.dumps spells 1e-06: no positions


def test_the_checksum_error_is_located_at_the_sha256(model_file: Path) -> None:
    text = model_file.read_text().replace('"version": 1,', '"version": 1, "other": 0,', 1)
    model_file.write_text(text.replace('"bins": 10', '"bins": 11', 1))
    assert "error[model-envelope]: unknown key 'other'" in _refusal(model_file)
    model_file.write_text(text.replace(', "other": 0', "").replace('"bins": 10', '"bins": 11', 1))
    got = _refusal(model_file)
    assert got.startswith(f"{model_file}:4:") and "error[model-checksum]" in got


def test_another_format_version_is_refused(model_file: Path) -> None:
    _rewrite(model_file, lambda d: d.update(version=2))
    assert "error[model-version]: model format version 2; this rstar reads version 1" in (
        _refusal(model_file)
    )


def test_another_dictionary_and_graph_are_refused(model_file: Path) -> None:
    def foreign(doc: dict[str, Any]) -> None:
        doc["payload"]["dictionary_sha256"] = "0" * 64
        doc["payload"]["graph_sha256"] = "1" * 64

    _rewrite(model_file, foreign)
    text = _refusal(model_file)
    assert text.count("error[model-pin]") == 2
    assert "model trained against dictionary 000000000000…, not the dictionary" in text


def test_another_mode_order_is_refused(model_file: Path) -> None:
    def swap(doc: dict[str, Any]) -> None:
        p = doc["payload"]
        p["modes"] = p["modes"][::-1]
        p["tables"] = p["tables"][::-1]

    _rewrite(model_file, swap)
    text = _refusal(model_file)
    assert "error[model-modes]" in text and "same names, same order" in text


def test_a_schema_error_is_located_in_plain_words(model_file: Path) -> None:
    _rewrite(model_file, lambda d: d["payload"]["normalisation"]["std"].__setitem__(0, 0.0))
    text = _refusal(model_file)
    assert "error[model-schema]" in text and "greater than 0" in text
    line = int(text.split(":")[1])
    assert '"std"' in model_file.read_text().splitlines()[line - 1]


def test_a_model_of_the_unclipped_reward_is_refused(model_file: Path) -> None:
    def format_1(doc: dict[str, Any]) -> None:  # what a product fitted before the clip held
        doc["payload"]["reward"]["version"] = 1
        del doc["payload"]["reward"]["tilt_clip_deg"]

    _rewrite(model_file, format_1)
    text = _refusal(model_file)
    assert "payload.reward.version: 1 is not one of 2" in text
    line = int(text.split(":")[1])
    assert '"version": 1' in model_file.read_text().splitlines()[line - 1]


def test_inconsistent_parts_are_refused(model_file: Path) -> None:
    def break_it(doc: dict[str, Any]) -> None:
        doc["payload"]["tables"][0]["features"][0]["feature"] = "flat"
        doc["payload"]["tables"][2]["features"][0]["constants"].append(0.0)

    _rewrite(model_file, break_it)
    text = _refusal(model_file)
    assert text.count("error[model-consistency]") == 2
    assert "'flat' is not a selected feature" in text and "11 constants for 10 bins" in text


@pytest.mark.parametrize(
    ("content", "words"),
    [
        (b"", "error[model-json]: Expecting value"),
        (b"[1, 2]", "error[model-envelope]: a model file is one JSON object"),
        (b'{"format": "other"}', "error[model-envelope]: not an rstar-exec-model file"),
        (b'{"a": 1,\n "b": ', ":2:7: error[model-json]"),
        (b'{"a": 1, "a": 2}', "duplicate key 'a'"),
        (b'{"a": NaN}', "non-finite number NaN"),
    ],
)
def test_what_is_not_a_model_file_is_refused(tmp_path: Path, content: bytes, words: str):
    p = tmp_path / "m.json"
    p.write_bytes(content)
    text = _refusal(p)
    assert text.startswith(str(p)) and words in text


def test_a_missing_file_and_a_directory_are_refused(tmp_path: Path) -> None:
    assert "error[model-file]: no such file" in _refusal(tmp_path / "nope.json")
    assert "error[model-file]" in _refusal(tmp_path)


@pytest.mark.parametrize("x", [1e-05, 1.5e20, -2.5e-300, 0.1, 123456.789, 1e16, 5e-324])
def test_numbers_are_written_in_a_spelling_that_reads_back_exactly(x: float) -> None:
    assert load_text(f'{{"x": {_number(x)}}}'.encode()).data["x"] == x
    assert float(_number(x)) == x


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_every_finite_float_reads_back_bit_for_bit_through_both_doors(x: float) -> None:
    text = f'{{"x": {_number(x)}}}'
    assert load_text(text.encode()).data["x"] == x == json.loads(text)["x"]


def test_the_selector_of_a_loaded_model_chooses_as_the_fitted_q(model_file: Path, fitted):
    from rstar_exec.learn.selector import LearnedSelector

    sel = LearnedSelector.from_product(load_model(model_file, D, G), switch_margin=0.0)
    X = chain_set(seed=6, modes=tuple(D.modes)).S
    for i in range(0, 60, 6):
        assert sel.choose(X[i : i + 6], None) == int(np.argmax(fitted.q.q(X[i : i + 6]).mean(0)))


def test_a_model_with_an_unseen_mode_round_trips_and_marks_it(tmp_path: Path) -> None:
    ts = chain_set(modes=tuple(D.modes), pins=(D.sha256, G.sha256), try_others=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        fitted = fit_model(ts)
    path = tmp_path / "m.json"
    path.write_bytes(encode_model(fitted, load_reward_config()))
    loaded = load_model(path, D, G)
    np.testing.assert_array_equal(loaded.q.q(ts.S), fitted.q.q(ts.S))
    p = loaded.payload
    assert [t.fitted for t in p.tables] == [True, True, False, False]  # the chain's 0 and 1
    assert p.training.unseen_modes == ["SCULL", "WALK"]

    def give_a_table(doc: dict[str, Any]) -> None:
        doc["payload"]["tables"][2]["intercept"] = 1.5

    _rewrite(path, give_a_table)
    assert "error[model-consistency]: mode SCULL is not fitted but has a table" in (_refusal(path))
