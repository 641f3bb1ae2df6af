"""Seed 001's GP Q as a model product: round trip, refusals, and its graded gate on board.

Real files, the real model door and the real CLI; the GP is fitted in the test (a few
seconds) on the shipped dataset or on synthetic rows over the executive's feature vector.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from selector_products import D, G, selector_sequence

from rstar_exec.errors import InputError
from rstar_exec.executive.selection import activate, assess, learned_mode
from rstar_exec.learn import gp_model
from rstar_exec.learn.dataset import load_dataset
from rstar_exec.learn.features import FEATURE_NAMES
from rstar_exec.learn.gp_model import GP_FEATURES, GpFitConfig, fit_gp_model
from rstar_exec.learn.product import _dump, encode_model, load_model, payload_sha256
from rstar_exec.learn.product_check import check_selector_product
from rstar_exec.learn.reward import load_reward_config
from rstar_exec.learn.selector import LearnedSelector
from rstar_exec.sim.dem import GRID
from rstar_exec.sim.observation import CHANNELS, Observation

SHIPPED = Path(__file__).parents[1] / "rstar_exec/learn/data/dataset-small"


@pytest.fixture(scope="module")
def fitted() -> gp_model.GpFittedModel:
    ts = load_dataset(SHIPPED)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return fit_gp_model(ts, GpFitConfig(iterations=8))


@pytest.fixture()
def model_file(tmp_path: Path, fitted: gp_model.GpFittedModel) -> Path:
    p = tmp_path / "gp.json"
    p.write_bytes(encode_model(fitted, load_reward_config()))
    return p


def _rewrite(path: Path, change: Any) -> None:
    doc = json.loads(path.read_text())
    change(doc["payload"])
    doc["sha256"] = payload_sha256(doc["payload"])
    path.write_text(_dump(doc))


def _refusal(path: Path) -> str:
    with pytest.raises(InputError) as info:
        load_model(path, D, G)
    return "\n".join(d.format() for d in info.value.diagnostics)


def test_bad_fit_tunables_are_refused_before_any_fit() -> None:
    ts = load_dataset(SHIPPED)
    for bad in ({"min_lengthscale": 0.0}, {"min_lengthscale": float("nan")}, {"gamma": 1.0}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            fit_gp_model(ts, GpFitConfig(**bad))


def test_the_loaded_gp_predicts_what_the_fitted_one_did(model_file: Path, fitted) -> None:
    loaded = load_model(model_file, D, G)
    ts = load_dataset(SHIPPED)
    rng = np.random.default_rng(3)
    X = np.vstack([ts.S, ts.S[:20] + rng.normal(0, 0.5, (20, ts.S.shape[1]))])
    mu0, var0 = fitted.q.q_mean_var(X)
    mu1, var1 = loaded.q.q_mean_var(X)
    np.testing.assert_array_equal(np.isinf(mu0), np.isinf(mu1))
    finite = np.isfinite(mu0)
    np.testing.assert_allclose(mu1[finite], mu0[finite], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(var1, var0, rtol=1e-10, atol=1e-12)


def test_the_payload_says_what_it_was_fitted_on(model_file: Path, fitted) -> None:
    p = json.loads(model_file.read_text())["payload"]
    assert p["learner"] == "seed001-gp-fqi" and p["features"] == list(FEATURE_NAMES)
    assert set(p["columns"]) <= set(GP_FEATURES) and len(p["columns"]) == len(fitted.q.columns)
    scull = p["gps"][list(D.modes).index("SCULL")]
    assert scull["fitted"] is False and scull["inputs"] == []  # the shipped set has no SCULL row
    drive = p["gps"][list(D.modes).index("DRIVE")]
    assert (
        len(drive["inputs"]) == len(drive["targets"]) == int((load_dataset(SHIPPED).C == 0).sum())
    )
    assert p["reward"]["version"] == 2 and p["training"]["rows"] == load_dataset(SHIPPED).R.size
    assert p["fit"]["iterations"] == 8 and p["training"]["iterations_run"] <= 8


def test_the_json_schema_accepts_the_file(model_file: Path) -> None:
    import jsonschema

    from rstar_exec.learn.product_schema import model_schema

    jsonschema.Draft202012Validator(model_schema()).validate(json.loads(model_file.read_text()))


def test_inconsistent_gp_parts_are_refused_and_located(model_file: Path) -> None:
    def short_row(p: dict[str, Any]) -> None:
        p["gps"][0]["inputs"][3] = p["gps"][0]["inputs"][3][:-1]

    _rewrite(model_file, short_row)
    text = _refusal(model_file)
    assert "error[model-consistency]" in text and "an input row of" in text


def test_an_unfitted_mode_with_a_gp_is_refused(model_file: Path) -> None:
    def give(p: dict[str, Any]) -> None:
        k = [g["fitted"] for g in p["gps"]].index(False)
        p["gps"][k]["sigma_f"] = 1.0

    _rewrite(model_file, give)
    assert "is not fitted but has a GP" in _refusal(model_file)


def test_a_file_larger_than_the_door_reads_is_not_written(fitted, monkeypatch) -> None:
    from rstar_exec.learn import product

    monkeypatch.setattr(product, "MAX_MODEL_BYTES", 10_000)
    with pytest.raises(ValueError, match="the model door reads at most"):
        encode_model(fitted, load_reward_config())


def test_the_gate_of_a_gp_product_is_graded(model_file: Path) -> None:
    """Φ(μ/σ) per mode: strictly inside (0, 1) away from the data, and 0 for SCULL."""
    sel = LearnedSelector.from_product(load_model(model_file, D, G))
    ts = load_dataset(SHIPPED)
    far = ts.S[:1] + 50.0 * ts.S.std(axis=0)  # far from every training row: the GP's prior
    q = sel.qpdf(far)
    scull = list(D.modes).index("SCULL")
    assert q.p_positive[scull] == 0.0 and q.mean[scull] == -np.inf
    others = np.delete(q.p_positive, scull)
    assert ((others > 0.05) & (others < 0.95)).any()  # a mode back at its zero-mean prior
    near = sel.qpdf(ts.S[0])
    assert near.p_positive[0] > 0.8  # DRIVE at the first expert state: permitted


def test_the_cli_fits_and_validate_accepts_a_gp_product(tmp_path: Path, capsys) -> None:
    from test_sequence_bad_files import run_cli

    code, out, err = run_cli(
        ["learn", "fit", str(SHIPPED), "--out", str(tmp_path / "gp.json"), "--learner", "gp"],
        capsys,
    )
    assert code == 0, err
    assert f"fitted a GP Q on {load_dataset(SHIPPED).R.size} rows" in out
    assert "no rows in mode(s) SCULL" in err
    pin = json.loads((tmp_path / "gp.json").read_text())["sha256"]
    for selector in ("LEARNED", "GUARDED"):
        model, problems = check_selector_product(tmp_path, selector, "gp.json", pin, D, G)
        assert problems == [] and model.payload.learner == "seed001-gp-fqi"
    seq = selector_sequence(
        tmp_path,
        "  - cmd: TRAVERSE\n    args: {distance_m: 0.2, mode: DRIVE}\n",
        product="gp.json",
        pin=pin,
    )
    code, out, _ = run_cli(["validate", str(seq), "--format", "json"], capsys)
    assert (code, json.loads(out)) == (0, [])


def _observation(dem: np.ndarray) -> Observation:
    return Observation.build(
        np.arange(3) * 0.1,
        np.zeros((3, len(CHANNELS))),
        mode="DRIVE",
        posture="DRIVE_STANCE",
        time_in_mode_s=1.0,
        dem=dem,
    )


def test_on_board_the_assessment_carries_the_gp_gate(model_file: Path) -> None:
    pin = json.loads(model_file.read_text())["sha256"]
    record = {"selector": "LEARNED", "product": model_file.name, "sha256": pin}
    active, fault = activate(model_file.parent, record, D, G)
    assert fault is None
    step = np.where(np.arange(GRID.shape[0])[:, None] > 10, 0.2, 0.0) * np.ones(GRID.shape)
    seen, fault = assess(active, _observation(step))  # a 0.2 m step across the DEM
    assert fault is None and seen is not None
    p = np.array(seen.gate.p_positive)
    assert ((p >= 0.0) & (p <= 1.0)).all()
    assert ((p > 0.0) & (p < 1.0)).any(), p  # graded Φ(μ/σ), not the PWC's exact 0 or 1
    assert p[list(D.modes).index("SCULL")] == 0.0
    mode, fault = learned_mode(active, seen, "DRIVE", tuple(D.modes))
    if seen.gate.operator_call:
        assert mode is None and fault is None
    else:  # the permitted mode of highest mean (the selector has no switch margin)
        best = max(seen.gate.permitted, key=lambda k: seen.q[k])
        assert fault is None and mode == D.modes[best]


@pytest.mark.slow
def test_a_gp_product_flies_learned_on_the_pybullet_robot(model_file: Path) -> None:
    """Every seeing step under LEARNED runs a mode its GP gate permitted, the best one.

    The product is the GP fitted on the shipped dataset; the course is train-pallet. Each
    mobility row's telemetry carries the gate's ``qm_`` and ``qp_``: the step's mode has
    ``qp > 0.8`` and the highest ``qm`` of the permitted modes (the switch margin is 0).
    """
    import csv

    from selector_products import fly_on_pybullet

    pin = json.loads(model_file.read_text())["sha256"]
    body = "  - cmd: TRAVERSE\n    args: {distance_m: 0.6, mode: DRIVE}\n"
    seq = selector_sequence(model_file.parent, body, product=model_file.name, pin=pin)
    out = model_file.parent / "out"
    r = fly_on_pybullet(seq, out)
    assert r.returncode in (0, 5), r.stderr  # completed, or halted for the operator
    with (out / "telemetry.csv").open() as fh:
        rows = [row for row in csv.DictReader(fh) if row["kind"] == "mobility"]
    seeing = [row for row in rows if row["qp_DRIVE"] != ""]
    assert rows and seeing, "no step was decided on what the robot sensed"
    for row in seeing:
        p = {m: float(row[f"qp_{m}"]) for m in D.modes}
        q = {m: float(row[f"qm_{m}"]) if row[f"qm_{m}"] else -np.inf for m in D.modes}
        permitted = [m for m in D.modes if p[m] > 0.8]
        assert row["mode"] in permitted, (row["mode"], p)
        assert q[row["mode"]] == max(q[m] for m in permitted)


# -- a GP product that pins forests: the QPDF over Gibbs samples on board ---------------------


@pytest.fixture(scope="module")
def tiny_forests(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Forests for all 360 cells, 2 shallow trees each, from the shipped DEMs (~2 s)."""
    from tiny_forests import tiny_forests as train

    from rstar_exec.learn import occlusion

    models = train()
    path = tmp_path_factory.mktemp("forests") / "forests.npz"
    occlusion.save_forests(path, models, {"note": "test forests"})
    return path


@pytest.fixture()
def gp_with_forests(tmp_path: Path, fitted, tiny_forests: Path) -> Path:
    import shutil

    from rstar_exec.learn.gp_model import with_forests

    shutil.copyfile(tiny_forests, tmp_path / "forests.npz")
    p = tmp_path / "gp.json"
    p.write_bytes(
        encode_model(with_forests(fitted, tmp_path / "forests.npz"), load_reward_config())
    )
    return p


def _occluded_dem() -> np.ndarray:
    from rstar_exec.learn.dataset import raw_dems

    dem = raw_dems(SHIPPED)[0][30].astype(float)
    dem[10:] = np.nan  # the far half unseen
    return dem


def test_a_pinned_forests_file_loads_with_the_model(gp_with_forests: Path, tiny_forests) -> None:
    import hashlib

    p = json.loads(gp_with_forests.read_text())["payload"]["forests"]
    assert p["file"] == "forests.npz" and p["cells"] == 360
    assert p["sha256"] == hashlib.sha256(tiny_forests.read_bytes()).hexdigest()
    product = load_model(gp_with_forests, D, G)
    assert product.forests is not None and sorted(product.forests) == list(range(360))
    # the selector packs them when it is made (activation), not on its first Gibbs decision
    from rstar_exec.learn.forest import ForestBank

    sel = LearnedSelector.from_product(product)
    assert isinstance(sel.forests, ForestBank) and sorted(sel.forests) == list(range(360))


def test_a_changed_or_missing_forests_file_is_refused_at_its_pin(gp_with_forests: Path) -> None:
    forests = gp_with_forests.parent / "forests.npz"
    data = forests.read_bytes()
    forests.write_bytes(data[:-1] + bytes([data[-1] ^ 1]))
    text = _refusal(gp_with_forests)
    assert "error[model-forests]" in text and "the model pins" in text
    line = int(text.split(":")[1])
    assert '"sha256"' in gp_with_forests.read_text().splitlines()[line - 1]
    forests.unlink()
    assert "error[model-forests]" in _refusal(gp_with_forests)


def test_forests_with_cells_missing_are_refused_by_the_fit(tmp_path: Path, fitted) -> None:
    from rstar_exec.learn import occlusion
    from rstar_exec.learn.gp_model import with_forests

    rows = np.random.default_rng(1).normal(0, 0.05, (60, 362))
    cells = [c for c in range(360) if c != 5]
    models = occlusion.train_forests(
        rows, cells, n_trees=1, bins=4, max_depth=2, min_samples_leaf=5
    )
    occlusion.save_forests(tmp_path / "f.npz", models, {"note": "one cell short"})
    with pytest.raises(ValueError, match="forests for 359 cells"):
        with_forests(fitted, tmp_path / "f.npz")


def test_the_cli_bounds_the_length_scales_as_told_and_records_it(tmp_path: Path, capsys) -> None:
    from test_sequence_bad_files import run_cli

    fit = ["learn", "fit", str(SHIPPED), "--out", str(tmp_path / "gp.json")]
    code, _, err = run_cli([*fit, "--min-lengthscale", "0.5"], capsys)
    assert code == 2 and "--min-lengthscale goes with --learner gp" in err
    assert not (tmp_path / "gp.json").exists()
    for bad in ("0", "1e4", "nan"):
        code, _, _ = run_cli([*fit, "--learner", "gp", "--min-lengthscale", bad], capsys)
        assert code == 2 and not (tmp_path / "gp.json").exists()
    code, _, err = run_cli([*fit, "--learner", "gp", "--min-lengthscale", "0.5"], capsys)
    assert code == 0, err
    payload = json.loads((tmp_path / "gp.json").read_text())["payload"]
    assert payload["fit"]["min_lengthscale"] == 0.5
    ells = [min(g["lengthscales"]) for g in payload["gps"] if g["lengthscales"]]
    assert ells and min(ells) >= 0.5 * (1 - 1e-12)


def test_the_cli_pins_forests_only_beside_a_gp_model(
    tmp_path: Path, tiny_forests: Path, capsys
) -> None:
    import shutil

    from test_sequence_bad_files import run_cli

    out = tmp_path / "products"
    out.mkdir()
    fit = ["learn", "fit", str(SHIPPED), "--out", str(out / "gp.json")]
    code, _, err = run_cli([*fit, "--forests", str(tiny_forests)], capsys)
    assert code == 2 and "--forests goes with --learner gp" in err
    code, _, err = run_cli([*fit, "--learner", "gp", "--forests", str(tiny_forests)], capsys)
    assert code == 2 and "must sit in the --out file's folder" in err
    shutil.copyfile(tiny_forests, out / "forests.npz")
    code, stdout, err = run_cli(
        [*fit, "--learner", "gp", "--forests", str(out / "forests.npz")], capsys
    )
    assert code == 0, err
    assert "pins forests forests.npz (360 cells" in stdout
    assert load_model(out / "gp.json", D, G).forests is not None


def test_on_board_the_qpdf_is_the_mixture_over_gibbs_samples(gp_with_forests: Path) -> None:
    """The executive's assessment equals the benchmark's QPDF on the same state and seed."""
    from rstar_exec.learn.features import features
    from rstar_exec.learn.precision import GpQ, choose_qpdf
    from rstar_exec.learn.selector import GIBBS_SAMPLES, GIBBS_SEED

    pin = json.loads(gp_with_forests.read_text())["sha256"]
    record = {"selector": "LEARNED", "product": gp_with_forests.name, "sha256": pin}
    active, fault = activate(gp_with_forests.parent, record, D, G)
    assert fault is None
    obs = _observation(_occluded_dem())
    seen, fault = assess(active, obs)
    assert fault is None and seen is not None
    again, _ = assess(active, obs)
    assert again is not None and again.gate == seen.gate  # a decision replays exactly
    qpdf = active.learned.qpdf(features(obs), obs.dem)
    assert qpdf.mu.shape == (GIBBS_SAMPLES, len(D.modes))  # one Gaussian per Gibbs sample
    bench = choose_qpdf(
        GpQ(active.learned.q),
        features(obs),
        obs.dem,
        active.learned.forests,
        np.random.default_rng(GIBBS_SEED),
    )
    assert bench.mode == seen.gate.mode and bench.p_positive == seen.gate.p_positive
    whole = active.learned.qpdf(features(obs), np.nan_to_num(obs.dem))  # nothing missing
    assert whole.mu.shape == (1, len(D.modes))
