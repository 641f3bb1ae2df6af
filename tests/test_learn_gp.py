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


def test_the_lengthscale_bound_holds_and_binds_where_the_likelihood_would_collapse():
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, size=(30, 2))
    y = rng.normal(size=30)  # white noise: the likelihood pulls some ℓ towards 0
    free = GaussianProcessQ(sigma_n=0.01, optimize=True, restarts=0).fit(X, y)
    bound = GaussianProcessQ(sigma_n=0.01, optimize=True, restarts=0, min_lengthscale=0.5)
    bound.fit(X, y)
    assert free.lengthscales_.min() < 0.5  # without the bound the search goes below it
    assert bound.lengthscales_.min() >= 0.5 * (1 - 1e-12)
    assert bound.log_marginal_likelihood_ <= free.log_marginal_likelihood_ + 1e-9
    for bad in (0.0, 1e-5, math.inf, math.nan, 1e4):
        with pytest.raises(ValueError, match="min_lengthscale"):
            GaussianProcessQ(min_lengthscale=bad).fit(X, y)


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


def _dense_lml(theta, X, y):
    """Log L and its gradient the textbook way: explicit inverse, slogdet, ∂K by finite sums."""
    sf, al, sn = np.exp(theta[0]), np.exp(theta[1]), np.exp(theta[-1])
    ell = np.exp(theta[2:-1])
    diff = (X[:, None, :] - X[None, :, :]) / ell  # (N, N, D)
    r2 = (diff**2).sum(-1)
    u = 1 + r2 / (2 * al)
    Kf = sf**2 * u**-al
    K = Kf + sn**2 * np.eye(len(y))
    Ki = np.linalg.inv(K)
    a = Ki @ y
    lml = -0.5 * y @ a - 0.5 * np.linalg.slogdet(K)[1] - 0.5 * len(y) * math.log(2 * math.pi)
    W = np.outer(a, a) - Ki
    dK = [2 * Kf, Kf * (r2 / (2 * u) - al * np.log(u))]
    dK += [Kf / u * diff[:, :, k] ** 2 for k in range(X.shape[1])]
    dK += [2 * sn**2 * np.eye(len(y))]
    return lml, np.array([0.5 * np.sum(W * D) for D in dK])


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 40), st.integers(1, 5))
def test_likelihood_and_gradient_equal_the_dense_textbook_form(seed, n, d):
    # The evaluation (dpotri inverse, in-place passes, α-derivative rewritten as
    # α K_f ∘ (1 − 1/u − log u)) against explicit formulas, sizes across the 256 block.
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    y = rng.normal(size=n)
    theta = rng.normal(0.0, 0.5, size=d + 3)
    v, g = log_marginal_likelihood(theta, X, y)
    v_ref, g_ref = _dense_lml(theta, X, y)
    assert v == pytest.approx(v_ref, rel=1e-9, abs=1e-9)
    np.testing.assert_allclose(g, g_ref, rtol=1e-7, atol=1e-8)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 30), st.integers(1, 8))
def test_inverse_from_cholesky_fills_both_triangles(seed, n, block):
    from rstar_exec.learn.gp import _inverse_from_cholesky

    A = np.random.default_rng(seed).normal(size=(n, n))
    K = A @ A.T + n * np.eye(n)
    Ki = _inverse_from_cholesky(np.linalg.cholesky(K), block=block)
    np.testing.assert_allclose(Ki, np.linalg.inv(K), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(Ki, Ki.T)


def test_prediction_equals_the_kernel_formula():
    # predict keeps X/ℓ and |X/ℓ|² from the fit; the result is the kernel's own formula.
    rng = np.random.default_rng(5)
    X, Xs = rng.normal(size=(60, 4)), rng.normal(size=(9, 4))
    ell = np.array([0.5, 1.0, 2.0, 4.0])
    gp = GaussianProcessQ(sigma_f=1.3, alpha=0.7, lengthscales=ell, sigma_n=0.2)
    gp.fit(X, np.sin(X[:, 0]))
    K = rq_ard_kernel(X, X, 1.3, 0.7, ell) + 0.04 * np.eye(60)
    Ks = rq_ard_kernel(Xs, X, 1.3, 0.7, ell)
    mean, var = gp.predict(Xs, return_var=True)
    np.testing.assert_allclose(mean, Ks @ np.linalg.solve(K, np.sin(X[:, 0])), atol=1e-10)
    np.testing.assert_allclose(var, 1.69 - np.sum(Ks * np.linalg.solve(K, Ks.T).T, 1), atol=1e-10)


def test_prediction_leaves_the_blas_thread_setting_as_it_was():
    from threadpoolctl import threadpool_info

    before = [i["num_threads"] for i in threadpool_info()]
    gp = GaussianProcessQ().fit([[0.0], [1.0]], [0.0, 1.0])
    gp.predict([[0.5]], return_var=True)
    log_marginal_likelihood(np.zeros(4), np.array([[0.0], [1.0]]), np.array([0.0, 1.0]))
    assert [i["num_threads"] for i in threadpool_info()] == before


def test_the_stopping_rule_saves_evaluations_and_keeps_the_optimum():
    # FTOL (relative change of log L in one iteration) against scipy's default 2.2e-9, run
    # to convergence: fewer evaluations; log L within 1 nat (a 95 % likelihood-ratio
    # interval of one parameter is ±1.92); held-out error within 10 %; the same relevance.
    from rstar_exec.learn.gp import FTOL

    rng = np.random.default_rng(11)
    X = rng.normal(size=(150, 6))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=150)
    Xt = rng.normal(size=(500, 6))
    ft = np.sin(Xt[:, 0]) + 0.5 * Xt[:, 1]
    kw = {"lengthscales": 3.0, "optimize": True, "restarts": 0}
    loose = GaussianProcessQ(**kw).fit(X, y)
    tight = GaussianProcessQ(**kw, ftol=2.2e-9).fit(X, y)
    assert loose.get_params()["ftol"] == FTOL
    assert loose.optimisation_["evaluations"] < tight.optimisation_["evaluations"]
    assert abs(tight.log_marginal_likelihood_ - loose.log_marginal_likelihood_) < 1.0
    rmse = [np.sqrt(np.mean((g.predict(Xt) - ft) ** 2)) for g in (loose, tight)]
    assert rmse[0] <= 1.1 * rmse[1]
    assert set(np.argsort(loose.lengthscales_)[:2]) == {0, 1}
    assert set(np.argsort(tight.lengthscales_)[:2]) == {0, 1}


def test_the_data_start_by_hand():
    from rstar_exec.learn.gp import data_start

    # columns of standard deviation 2 and 0 (constant: 1), targets of deviation 3, D = 2:
    # ℓ = s·√(2D) = (4, 2), σ_f = 3, σ_n = 0.9, α as given
    X = np.array([[-2.0, 5.0], [2.0, 5.0]])
    y = np.array([-3.0, 3.0])
    np.testing.assert_allclose(np.exp(data_start(X, y, alpha=0.5)), [3.0, 0.5, 4.0, 2.0, 0.9])
    # the mean r² of two independent rows at that start is 1 (the scale it is chosen for)
    rng = np.random.default_rng(3)
    Z = rng.normal(0.0, [1.0, 5.0, 0.2], size=(4000, 3))
    ell = np.exp(data_start(Z, Z[:, 0])[2:-1])
    r2 = (((Z[:2000] - Z[2000:]) / ell) ** 2).sum(axis=1)
    assert float(r2.mean()) == pytest.approx(1.0, abs=0.05)


def test_the_data_start_reaches_the_given_starts_optimum():
    # (the saving in evaluations shows at D = 100, not here: benchmarks/bench_learn_gp.py)
    rng = np.random.default_rng(12)
    X = rng.normal(size=(150, 6))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=150)
    Xt = rng.normal(size=(500, 6))
    ft = np.sin(Xt[:, 0]) + 0.5 * Xt[:, 1]
    given = GaussianProcessQ(lengthscales=3.0, optimize=True, restarts=0).fit(X, y)
    data = GaussianProcessQ(optimize=True, restarts=0, start="data").fit(X, y)
    assert data.get_params()["start"] == "data"
    assert data.log_marginal_likelihood_ > given.log_marginal_likelihood_ - 1.0
    rmse = [np.sqrt(np.mean((g.predict(Xt) - ft) ** 2)) for g in (data, given)]
    assert rmse[0] <= 1.1 * rmse[1]
    assert set(np.argsort(data.lengthscales_)[:2]) == {0, 1}
    with pytest.raises(ValueError, match="start must be"):
        GaussianProcessQ(optimize=True, start="median").fit(X, y)
