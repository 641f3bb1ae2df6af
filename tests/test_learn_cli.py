"""`rstar learn fit`: refusals before anything is written, and its pieces on real sets."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest
from learn_chain import chain_set

from rstar_exec.cli import main
from rstar_exec.cli_learn import check_pins, fit_dataset
from rstar_exec.dictionary import load_dictionary
from rstar_exec.errors import InputError, OutputError, RunRefused
from rstar_exec.feasibility_graph.loader import load_graph
from rstar_exec.learn.product import load_model, save_model
from rstar_exec.learn.reward import load_reward_config

D, G = load_dictionary(), load_graph()


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(argv)
    out = capsys.readouterr()
    return int(info.value.code or 0), out.out, out.err


def test_an_existing_out_is_refused_without_force(tmp_path: Path, capsys) -> None:
    out = tmp_path / "model.json"
    out.write_text("keep me")
    code, _, err = run(["learn", "fit", str(tmp_path), "--out", str(out)], capsys)
    assert code == 1 and "already exists; give a new --out, or --force" in err
    assert out.read_text() == "keep me"


def test_an_out_that_is_a_directory_is_refused_even_with_force(tmp_path: Path, capsys) -> None:
    code, _, err = run(["learn", "fit", str(tmp_path), "--out", str(tmp_path), "--force"], capsys)
    assert code == 1 and "is not a regular file" in err


def test_a_missing_dataset_is_a_located_error(tmp_path: Path, capsys) -> None:
    code, _, err = run(
        ["learn", "fit", str(tmp_path / "nope"), "--out", str(tmp_path / "x.json")], capsys
    )
    assert code == 1 and f"{tmp_path / 'nope'}: error[dataset]: no such dataset" in err
    assert not (tmp_path / "x.json").exists()


def test_a_bad_option_is_a_usage_error(tmp_path: Path, capsys) -> None:
    code, _, err = run(["learn", "fit", str(tmp_path), "--out", "m.json", "--bins", "0"], capsys)
    assert code == 2 and "--bins" in err


def test_a_dataset_of_another_dictionary_graph_or_mode_set_is_refused() -> None:
    ts = chain_set()  # pins "d"*64 / "g"*64, modes DRIVE, WALK
    with pytest.raises(InputError) as info:
        check_pins(ts, D, G, "data/train")
    text = [d.format() for d in info.value.diagnostics]
    assert len(text) == 3 and all(t.startswith("data/train: error[dataset-pin]") for t in text)
    check_pins(chain_set(modes=tuple(D.modes), pins=(D.sha256, G.sha256)), D, G, "ok")


def test_a_dataset_the_pipeline_cannot_use_is_a_located_error(capsys) -> None:
    with pytest.raises(InputError) as info:
        fit_dataset(chain_set(episodes=1), "data/one")
    assert info.value.diagnostics[0].format() == (
        "data/one: error[dataset-fit]: feature selection needs at least 2 expert episodes "
        "(kinds expert/perturbed); the dataset has 1"
    )


def test_fit_warns_located_and_save_writes_atomically_or_refuses(tmp_path: Path, capsys):
    ts = chain_set(modes=tuple(D.modes), pins=(D.sha256, G.sha256))
    fitted = fit_dataset(ts, "data/chain")
    assert "data/chain: warning[dataset-fit]: 1 zero-variance feature(s) dropped: flat" in (
        capsys.readouterr().err
    )
    out = tmp_path / "m.json"
    reward = load_reward_config()
    digest = save_model(out, fitted, reward)
    assert json.loads(out.read_text())["sha256"] == digest
    assert load_model(out, D, G).sha256 == digest
    with pytest.raises(RunRefused, match="already exists"):
        save_model(out, fitted, reward)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        save_model(out, fitted, reward, force=True)
    with pytest.raises(OutputError, match="cannot write"):
        save_model(tmp_path / "no" / "m.json", fitted, reward)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"]  # no temporary left


def test_schema_prints_the_model_files_json_schema(capsys) -> None:
    from jsonschema import Draft202012Validator

    code, out, _ = run(["learn", "schema"], capsys)
    schema = json.loads(out)
    Draft202012Validator.check_schema(schema)
    assert code == 0 and schema["$id"] == "urn:rstar-exec:schema:model"


def test_fit_end_to_end_from_a_dataset_directory(tmp_path: Path, capsys) -> None:
    from test_learn_dataset import _bytes, _result

    from rstar_exec.learn.dataset import episode_file_name, write_episode

    data = tmp_path / "data"
    data.mkdir()
    for e in range(4):
        kind = "expert" if e < 3 else "autonomous"
        name = episode_file_name(e, "train-shoal", kind, 7)
        raw = _bytes(_result(8), e, kind=kind, dictionary_sha256=D.sha256, graph_sha256=G.sha256)
        write_episode(data, name, raw)
    out = tmp_path / "model.json"
    code, text, err = run(["learn", "fit", str(data), "--out", str(out)], capsys)
    assert code == 0, err
    assert "fitted on 32 rows (128 with perturbed copies), 4 episodes" in text
    assert f"wrote {out}" in text and "zero-variance" in err  # some features are constant
    model = load_model(out, D, G)
    assert model.payload.training.episodes_by_kind == {"autonomous": 1, "expert": 3}
    before = out.read_bytes()
    code, _, err = run(["learn", "fit", str(data), "--out", str(out)], capsys)
    assert code == 1 and "already exists" in err and out.read_bytes() == before
    code, _, _ = run(
        ["learn", "fit", str(data), "--out", str(out), "--force", "--seed", "3"], capsys
    )
    assert code == 0 and load_model(out, D, G).payload.fit.seed == 3
    code, _, err = run(["learn", "fit", str(tmp_path), "--out", str(tmp_path / "m2.json")], capsys)
    assert code == 1 and "error[dataset-empty]" in err and not (tmp_path / "m2.json").exists()
