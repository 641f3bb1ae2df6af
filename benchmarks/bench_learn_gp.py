"""GP hyperparameter fit at N = 2,000, D = 100 (seed 001's GP Q): time, memory, quality.

One process, one data set (two relevant features of 100, N(0, 1) inputs), one L-BFGS-B
start each, three fits:

- **today's**: ``GaussianProcessQ(optimize=True, start="data")`` — the likelihood
  evaluation of ``rstar_exec/learn/gp.py`` (inverse by LAPACK ``dpotri``, fused in-place
  passes), L-BFGS-B stopped at ``gp.FTOL`` (relative change of log L in one iteration),
  from the start read off the data (``gp.data_start``);
- **given start**: the same from the fixed start ``σ_f = α = 1, ℓ = 3, σ_n = 0.1`` (the
  benchmark's fit before 2026-12-22 afternoon; ``--no-given`` skips it);
- **the reference**: the previous evaluation, kept verbatim below (inverse by a Cholesky
  solve against the identity), with scipy's default stop (ftol 2.2e-9), i.e. run to
  convergence, from that fixed start.

For each: wall time, evaluations, the log likelihood at the optimum, the relevant length
scales, and the RMS error of the posterior mean on 2,000 held-out points against the
noise-free target. Peak resident memory is read after today's fit, before the reference
runs. Both run on ``--threads`` BLAS threads (default 1: on this two-core shared machine
a second OpenBLAS thread made every factorisation 2-8x slower whenever another process
held a core).

    python benchmarks/bench_learn_gp.py [--n N] [--d D] [--threads T] [--no-given]
        [--no-reference]
"""

from __future__ import annotations

import argparse
import math
import resource
import time

import numpy as np
from scipy.linalg import cho_solve
from scipy.optimize import minimize
from threadpoolctl import threadpool_limits

from rstar_exec.learn import GaussianProcessQ
from rstar_exec.learn.gp import _LOG_BOUNDS, _cholesky, _sqdist, log_marginal_likelihood


def reference_lml(theta: np.ndarray, X: np.ndarray, y: np.ndarray) -> tuple[float, np.ndarray]:
    """The evaluation as it was before 2026-12-22 (K⁻¹ by solving against the identity)."""
    n, d = X.shape
    sf, al, sn = math.exp(theta[0]), math.exp(theta[1]), math.exp(theta[-1])
    ell = np.exp(theta[2:-1])
    Z = X / ell
    r2 = _sqdist(Z, Z)
    u = 1.0 + r2 / (2.0 * al)
    log_u = np.log(u)
    Kf = sf**2 * np.exp(-al * log_u)
    K = Kf.copy()
    K[np.diag_indices(n)] += sn**2
    L, _ = _cholesky(K)
    a = cho_solve((L, True), y, check_finite=False)
    lml = -0.5 * y @ a - np.log(np.diag(L)).sum() - 0.5 * n * math.log(2 * math.pi)
    W = np.outer(a, a)
    W -= cho_solve((L, True), np.eye(n), check_finite=False)
    grad = np.empty(theta.size)
    grad[0] = float(np.vdot(W, Kf))
    grad[1] = 0.5 * float(np.vdot(W, Kf * (r2 / (2.0 * u) - al * log_u)))
    Bm = W * Kf / u
    grad[2 : 2 + d] = (Z * Z * Bm.sum(1)[:, None]).sum(0) - (Z * (Bm @ Z)).sum(0)
    grad[-1] = np.trace(W) * sn**2
    return float(lml), grad


def reference_fit(theta0: np.ndarray, X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, int]:
    """The previous search: L-BFGS-B with scipy's default tolerances, one start."""

    def nll(th: np.ndarray) -> tuple[float, np.ndarray]:
        v, g = reference_lml(th, X, y)
        return -v, -g

    res = minimize(nll, theta0, jac=True, method="L-BFGS-B", bounds=[_LOG_BOUNDS] * theta0.size)
    return np.asarray(res.x), int(res.nfev)


def held_out_rmse(theta: np.ndarray, X, y, Xt, ft) -> float:  # type: ignore[no-untyped-def]
    """RMS error of the posterior mean at θ (fixed) on held-out points, noise-free target."""
    p = np.exp(theta)
    gp = GaussianProcessQ(sigma_f=p[0], alpha=p[1], lengthscales=p[2:-1], sigma_n=p[-1])
    return float(np.sqrt(np.mean((gp.fit(X, y).predict(Xt) - ft) ** 2)))


def report(name: str, t: float, nfev: int, theta: np.ndarray, X, y, Xt, ft) -> None:  # type: ignore[no-untyped-def]
    ell = np.exp(theta[2:-1])
    lml = log_marginal_likelihood(theta, X, y)[0]
    print(
        f"  {name:9s}: {t:6.1f} s, {nfev:3d} evaluations ({t / nfev:.2f} s each); "
        f"log L {lml:9.3f}; ℓ relevant {ell[:2].round(2).tolist()}, median of the rest "
        f"{np.median(ell[2:]):7.1f}; held-out RMSE {held_out_rmse(theta, X, y, Xt, ft):.4f}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--d", type=int, default=100)
    ap.add_argument("--threads", type=int, default=1, help="BLAS threads (0: library default)")
    ap.add_argument("--no-given", action="store_true", help="skip the fixed-start fit")
    ap.add_argument("--no-reference", action="store_true", help="skip the reference fit")
    args = ap.parse_args()
    n, d = args.n, args.d
    rng = np.random.default_rng(0)
    X = rng.normal(size=(n, d))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=n)
    Xt = np.random.default_rng(1).normal(size=(2000, d))
    ft = np.sin(Xt[:, 0]) + 0.5 * Xt[:, 1]
    theta0 = np.log(np.r_[1.0, 1.0, np.full(d, 3.0), 0.1])
    limit = threadpool_limits(args.threads) if args.threads else None
    print(
        f"GP RQ-ARD hyperparameters, N = {n:,}, D = {d}, one L-BFGS-B start, "
        f"{args.threads or 'default'} BLAS thread(s)"
    )
    # One evaluation each at the start (after one untimed call each), and their agreement.
    log_marginal_likelihood(theta0, X, y)
    reference_lml(theta0, X, y)
    t0 = time.perf_counter()
    v_new, g_new = log_marginal_likelihood(theta0, X, y)
    t_new = time.perf_counter() - t0
    t0 = time.perf_counter()
    v_ref, g_ref = reference_lml(theta0, X, y)
    t_ref = time.perf_counter() - t0
    print(
        f"  one evaluation: {t_new:.2f} s against {t_ref:.2f} s (ratio {t_new / t_ref:.2f}); "
        f"log L equal to {abs(v_new - v_ref):.1e}, gradient to "
        f"{np.abs(g_new - g_ref).max() / np.abs(g_ref).max():.1e} (relative)"
    )
    t0 = time.perf_counter()
    gp = GaussianProcessQ(optimize=True, restarts=0, start="data").fit(X, y)
    t_fit = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    report("today", t_fit, gp.optimisation_["evaluations"], gp.theta_, X, y, Xt, ft)
    print(f"  peak resident memory after today's fit: {peak:.0f} MiB")
    if not args.no_given:
        t0 = time.perf_counter()
        given = GaussianProcessQ(lengthscales=3.0, optimize=True, restarts=0).fit(X, y)
        t_given = time.perf_counter() - t0
        report("given", t_given, given.optimisation_["evaluations"], given.theta_, X, y, Xt, ft)
        print(f"  time ratio today / given start: {t_fit / t_given:.3f}")
    if not args.no_reference:
        t0 = time.perf_counter()
        theta_ref, nfev = reference_fit(theta0, X, y)
        t_ref_fit = time.perf_counter() - t0
        report("reference", t_ref_fit, nfev, theta_ref, X, y, Xt, ft)
        print(f"  time ratio today / reference: {t_fit / t_ref_fit:.3f}")
    if limit is not None:
        limit.unregister()


if __name__ == "__main__":
    main()
