"""Cost-feedback noise: every kind exercised, by hand and statistically; the loop survives."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import ValidationError

from rstar_exec.sim.noise import NOISE_KINDS, NoiseLevel, NoiseStream, perturb, transform_block

N = 6_000


def _level(*components: dict) -> NoiseLevel:
    return NoiseLevel(name="x", components=list(components))


def _draws(n: int = N, seed: int = 0) -> np.ndarray:
    return NoiseStream([np.random.default_rng([seed, i]) for i in range(n)]).draw(
        np.ones(n, dtype=bool)
    )


def test_every_kind_is_a_component() -> None:
    for kind in NOISE_KINDS:
        assert _level({"kind": kind, "magnitude": 0.5}).components[0].kind == kind


def test_no_noise_is_the_identity() -> None:
    c = np.array([0.0, 12.0, 45.5])
    noisy, valid = perturb(NoiseLevel(name="none"), c, _draws(3), np.zeros(3))
    assert np.array_equal(noisy, c) and valid.all()


def test_additive_gaussian_has_the_stated_sigma() -> None:
    noisy, valid = perturb(
        _level({"kind": "additive", "magnitude": 5.0}), np.full(N, 100.0), _draws(), np.zeros(N)
    )
    assert valid.all()
    assert abs(noisy.mean() - 100.0) < 0.3 and noisy.std() == pytest.approx(5.0, rel=0.03)


def test_multiplicative_gaussian_scales_with_the_cost() -> None:
    noisy, _ = perturb(
        _level({"kind": "multiplicative", "magnitude": 0.1}),
        np.full(N, 200.0),
        _draws(),
        np.zeros(N),
    )
    assert noisy.std() == pytest.approx(20.0, rel=0.03)


def test_outliers_are_rare_heavy_tailed_and_never_negative() -> None:
    base = np.full(N, 50.0)
    noisy, valid = perturb(
        _level({"kind": "outliers", "magnitude": 10.0, "rate": 0.05}), base, _draws(), np.zeros(N)
    )
    hit = noisy != base
    assert hit.mean() == pytest.approx(0.05, abs=0.01) and valid.all()
    assert (noisy >= 0.0).all() and np.isfinite(noisy).all()
    spikes = np.abs(noisy[hit] - 50.0)
    assert spikes.max() > 50 * np.median(spikes)  # Cauchy: a few enormous spikes


def test_dropout_removes_measurements_at_the_stated_rate() -> None:
    noisy, valid = perturb(
        _level({"kind": "dropout", "magnitude": 0.3}), np.full(N, 12.0), _draws(), np.zeros(N)
    )
    assert (~valid).mean() == pytest.approx(0.3, abs=0.02)
    assert (noisy[valid] == 12.0).all()


def test_drift_grows_with_distance_by_hand() -> None:
    noisy, _ = perturb(
        _level({"kind": "drift", "magnitude": 2.0}),
        np.array([12.0, 12.0, 12.0]),
        _draws(3),
        np.array([0.0, 1.5, 10.0]),
    )
    assert noisy.tolist() == [12.0, 15.0, 32.0]
    low, _ = perturb(
        _level({"kind": "drift", "magnitude": -2.0}), np.array([12.0]), _draws(1), np.array([10.0])
    )
    assert low.tolist() == [0.0]  # clipped: a cost is never negative


def test_plant_without_measurement_is_not_fed_back() -> None:
    noisy, valid = perturb(
        _level({"kind": "additive", "magnitude": 1.0}),
        np.array([np.nan, 10.0]),
        _draws(2),
        np.zeros(2),
    )
    assert valid.tolist() == [False, True] and noisy[0] == 0.0


@given(
    st.lists(st.sampled_from(NOISE_KINDS), max_size=5),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1e4),
    st.integers(0, 1000),
)
def test_fed_back_costs_are_always_finite_and_non_negative(
    kinds: list[str], mag: float, cost: float, seed: int
) -> None:
    level = _level(*({"kind": k, "magnitude": mag} for k in kinds))
    noisy, valid = perturb(level, np.full(8, cost), _draws(8, seed), np.linspace(0, 5, 8))
    assert (noisy >= 0).all() and np.isfinite(noisy).all()


def test_stream_rows_do_not_depend_on_block_size_or_idle_steps() -> None:
    rng_a = [np.random.default_rng(5)]
    rng_b = [np.random.default_rng(5)]
    a, b = NoiseStream(rng_a, block=3), NoiseStream(rng_b, block=64)
    one, none = np.ones(1, dtype=bool), np.zeros(1, dtype=bool)
    rows_a = [a.draw(one) for _ in range(10)]
    rows_b = []
    for _ in range(10):
        b.draw(none)  # an idle step draws nothing
        rows_b.append(b.draw(one))
    assert np.array_equal(np.array(rows_a), np.array(rows_b))
    expect = transform_block(np.random.default_rng(5).random((10, 5)))
    assert np.array_equal(np.array(rows_a)[:, 0], expect)


def test_bad_magnitudes_are_refused() -> None:
    with pytest.raises(ValidationError):
        _level({"kind": "dropout", "magnitude": 1.5})
    with pytest.raises(ValidationError):
        _level({"kind": "additive", "magnitude": -1.0})
    with pytest.raises(ValidationError):
        _level({"kind": "gamma-rays", "magnitude": 1.0})
