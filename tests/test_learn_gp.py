"""GP Q-function (seed 001): the RQ-ARD kernel and GP by hand, gradients by finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.learn import GaussianProcessQ, fitted_q_iteration, rq_ard_kernel
from rstar_exec.learn.gp import log_marginal_likelihood, stratified_subsample


def test_kernel_by_hand():
    # x - x' = (1, 2), ℓ = (1, 2): r² = 1 + 1 = 2; α = 0.5: (1 + 2/1)^(-0.5) = 3^-0.5.
    k = rq_ard_kernel([[0.0, 0.0]], [[1.0, 2.0]], sigma_f=2.0, alpha=0.5, lengthscales=[1.0, 2.0])
    assert k.shape == (1, 1)
    assert k[0, 0] == pytest.approx(4.0 / math.sqrt(3.0), rel=1e-12)
    # On the diagonal the kernel is σ_f².
    K = rq_ard_kernel(np.eye(3), np.eye(3), 1.5, 2.0, 0.7)
    np.testing.assert_allclose(np.diag(K), 2.25)
    np.testing.assert_allclose(K, K.T)


def test_kernel_tends_to_the_squared_exponential_for_large_alpha():
    x, z = np.array([[0.3, -1.0]]), np.array([[1.0, 0.5]])
    ell = np.array([0.8, 1.7])
    r2 = float(np.sum(((x - z) / ell) ** 2))
    k = rq_ard_kernel(x, z, 1.0, 1e7, ell)[0, 0]
    assert k == pytest.approx(math.exp(-r2 / 2), rel=1e-6)


def test_kernel_refuses_non_positive_parameters():
    with pytest.raises(ValueError, match="> 0"):
        rq_ard_kernel([[0.0]], [[1.0]], 1.0, 1.0, [0.0])


def test_gp_prediction_by_hand_one_training_point():
    # One point x0 = 0, y0 = 2; σ_f = 1, σ_n = 0.5: K = 1 + 0.25 = 1.25.
    # At x = 1, ℓ = 1, α = 1: k* = (1 + 1/2)^-1 = 2/3; μ = k* · 2 / 1.25; σ² = 1 − k*²/1.25.
    gp = GaussianProcessQ(sigma_f=1.0, alpha=1.0, lengthscales=1.0, sigma_n=0.5).fit([[0.0]], [2.0])
    mean, var = gp.predict([[1.0]], return_var=True)
    ks = 2.0 / 3.0
    assert mean[0] == pytest.approx(ks * 2.0 / 1.25, rel=1e-12)
    assert var[0] == pytest.approx(1.0 - ks**2 / 1.25, rel=1e-12)
    assert gp.predict([[1.0]])[0] == pytest.approx(mean[0])


def test_latent_variance_excludes_the_noise_and_vanishes_at_noise_free_data():
    X = np.array([[0.0], [1.0], [2.0]])
    gp = GaussianProcessQ(sigma_f=1.0, sigma_n=1e-4).fit(X, [0.0, 1.0, 0.0])
    mean, var = gp.predict(X, return_var=True)
    np.testing.assert_allclose(mean, [0.0, 1.0, 0.0], atol=1e-6)
    assert (var < 1e-6).all()
    _, far = gp.predict([[100.0]], return_var=True)
    assert far[0] == pytest.approx(1.0, rel=1e-3)  # prior variance σ_f², no σ_n² added


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 4))
def test_gradient_matches_finite_differences(seed, d):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(12, d))
    y = np.sin(X[:, 0]) + 0.1 * rng.normal(size=12)
    theta = rng.normal(0.0, 0.4, size=d + 3)
    _, g = log_marginal_likelihood(theta, X, y)
    h = 1e-6
    fd = np.empty_like(g)
    for i in range(theta.size):
        e = np.zeros_like(theta)
        e[i] = h
        fd[i] = (
            log_marginal_likelihood(theta + e, X, y)[0]
            - log_marginal_likelihood(theta - e, X, y)[0]
        ) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-4, atol=1e-5)


def test_optimisation_raises_the_likelihood_and_finds_the_relevant_feature():
    rng = np.random.default_rng(3)
    X = rng.uniform(-2, 2, size=(120, 3))
    y = np.sin(2.0 * X[:, 0]) + 0.05 * rng.normal(size=120)  # only feature 0 matters
    start = GaussianProcessQ(lengthscales=1.0).fit(X, y)
    opt = GaussianProcessQ(lengthscales=1.0, optimize=True, restarts=1).fit(X, y)
    assert opt.log_marginal_likelihood_ > start.log_marginal_likelihood_ + 10
    ell = opt.lengthscales_
    assert ell[0] < ell[1] and ell[0] < ell[2]  # automatic relevance detection
    Xt = rng.uniform(-2, 2, size=(50, 3))
    assert np.mean(np.abs(opt.predict(Xt) - np.sin(2.0 * Xt[:, 0]))) < 0.1


def test_refit_holds_hyperparameters_and_factorisation():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(30, 2))
    gp = GaussianProcessQ(sigma_n=0.2).fit(X, X[:, 0])
    L = gp.L_.copy()
    gp.refit(2 * X[:, 0])
    fresh = GaussianProcessQ(sigma_n=0.2).fit(X, 2 * X[:, 0])
    np.testing.assert_array_equal(gp.L_, L)
    np.testing.assert_allclose(gp.predict(X), fresh.predict(X), atol=1e-10)


def test_stratified_subsample_covers_the_target_range():
    y = np.arange(10_000, dtype=float)
    idx = stratified_subsample(y, 500, seed=0)
    assert idx.size <= 500 and np.unique(idx).size == idx.size
    assert y[idx].min() < 100 and y[idx].max() > 9_900
    np.testing.assert_array_equal(stratified_subsample(y[:50], 500, 0), np.arange(50))


def test_gp_plugs_into_fitted_q_iteration():
    # The 2-state chain of the FQI tests: the GP interpolates both states nearly exactly.
    S = np.array([[0.0], [0.0], [1.0], [1.0]] * 3)
    C = np.array([0, 1, 0, 1] * 3)
    R = np.array([1.0, 0.5, 0.0, 0.2] * 3)
    S2 = 1.0 - S
    fq = fitted_q_iteration(
        S,
        C,
        R,
        S2,
        np.zeros(12, bool),
        2,
        regressor=lambda: GaussianProcessQ(sigma_n=1e-3, lengthscales=0.3),
        iterations=60,
    )
    v0 = 1.16 / 0.36
    v1 = 0.2 + 0.8 * v0
    np.testing.assert_allclose(fq.q([[0.0]])[0], [1 + 0.8 * v1, 0.5 + 0.8 * v1], rtol=2e-3)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="finite"):
        GaussianProcessQ().fit([[np.nan]], [1.0])
    with pytest.raises(ValueError, match="not fitted"):
        GaussianProcessQ().predict([[0.0]])
    with pytest.raises(ValueError, match="> 0"):
        GaussianProcessQ(sigma_n=0.0).fit([[0.0]], [1.0])
