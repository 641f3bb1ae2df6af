"""Gaussian-process Q-function with the rational-quadratic ARD kernel (seed 001 §III-B).

    k(x, x') = σ_f² · (1 + (x − x')ᵀ Λ⁻² (x − x') / (2α))^(−α),   Λ = diag(ℓ_1 … ℓ_D)

plus i.i.d. noise σ_n² on the diagonal of the training covariance. Prediction gives the
mean and the variance of the *latent* Q (σ_n² not added):
``μ = k*ᵀ (K + σ_n² I)⁻¹ y``, ``σ² = k(x, x) − k*ᵀ (K + σ_n² I)⁻¹ k*``, by Cholesky.

Hyperparameters ``θ = log(σ_f, α, ℓ_1..ℓ_D, σ_n)`` maximise the log marginal likelihood
with analytic gradients (L-BFGS-B, restarts). Every gradient is ``½ tr(W ∂K/∂θ)`` with
``W = a aᵀ − K⁻¹`` and ``a = K⁻¹ y``; for the length scales,

    ∂k/∂log ℓ_d = (k / u) · (x_d − x'_d)² / ℓ_d²,   u = 1 + r² / (2α),

so with ``B = W ∘ K_f / u`` and ``Z = X / ℓ``:
``tr(W ∂K/∂log ℓ_d) = 2 Σ_i Z_id² (B 1)_i − 2 (Zᵀ B Z)_dd`` — one N × N matrix and an
N × D product, O(N²) memory, not the N × N × D array of a generic kernel-gradient API.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Self

import numpy as np
from scipy.linalg import cho_solve, cholesky, lapack, solve_triangular
from scipy.optimize import minimize
from threadpoolctl import ThreadpoolController

_LOG_BOUNDS = (math.log(1e-4), math.log(1e4))
_JITTERS = (0.0, 1e-10, 1e-8, 1e-6, 1e-4)
FTOL = 1e-6
"""L-BFGS-B's stop: the log likelihood's relative change in one iteration (scipy's default is
2.2e-9). At N = 2,000, D = 100 (``benchmarks/bench_learn_gp.py``) it stops within 0.3 of the
converged log likelihood (of ~1,700) at half the evaluations; the rest is the irrelevant
length scales' slow walk to the bound, which moves neither the fit nor held-out error."""
_CONTROLLER: ThreadpoolController | None = None


def _one_blas_thread() -> Any:
    """A context in which BLAS/LAPACK run on one thread (the controller built once)."""
    global _CONTROLLER
    if _CONTROLLER is None:
        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")


def rq_ard_kernel(X1: Any, X2: Any, sigma_f: float, alpha: float, lengthscales: Any) -> np.ndarray:
    """Return the rational-quadratic ARD kernel matrix ``(N1, N2)`` (seed 001's kernel).

    Args:
        X1: ``(N1, D)`` inputs.
        X2: ``(N2, D)`` inputs.
        sigma_f: the signal standard deviation σ_f (> 0).
        alpha: the shape α (> 0).
        lengthscales: ℓ, a scalar or ``D`` values (> 0).
    """
    A = np.atleast_2d(np.asarray(X1, dtype=float))
    B = np.atleast_2d(np.asarray(X2, dtype=float))
    ell = np.broadcast_to(np.asarray(lengthscales, dtype=float), (A.shape[1],))
    if sigma_f <= 0 or alpha <= 0 or not (ell > 0).all():
        raise ValueError("sigma_f, alpha and every length scale must be > 0")
    return sigma_f**2 * (1.0 + _sqdist(A / ell, B / ell) / (2.0 * alpha)) ** (-alpha)


def _sqdist(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    d2 = (A * A).sum(1)[:, None] + (B * B).sum(1)[None, :] - 2.0 * A @ B.T
    return np.asarray(np.maximum(d2, 0.0))


def _cholesky(K: np.ndarray) -> tuple[np.ndarray, float]:
    scale = float(np.mean(np.diag(K))) or 1.0
    for jitter in _JITTERS:
        try:
            Kj = K if not jitter else K + jitter * scale * np.eye(K.shape[0])
            return cholesky(Kj, lower=True, check_finite=False), jitter * scale
        except np.linalg.LinAlgError:
            continue
    raise np.linalg.LinAlgError("covariance not positive definite even with jitter 1e-4")


def log_marginal_likelihood(
    theta: np.ndarray, X: np.ndarray, y: np.ndarray
) -> tuple[float, np.ndarray]:
    """Return the log marginal likelihood and its gradient in ``θ = log(σ_f, α, ℓ…, σ_n)``.

    Cost: one Cholesky factorisation and one inverse from it (LAPACK ``dpotri``, a third of
    the floating-point work of solving against the identity), one ``N × N × D`` product
    each way, and nine passes over ``N × N`` arrays, two of them transcendental. At most
    four ``N × N`` arrays are alive at once. All of it runs on one BLAS thread: on the
    project's two shared cores a second OpenBLAS thread made the factorisation and the
    products 2–10× slower whenever another process held a core (a 300-point evaluation
    230 ms against 20 ms; ``benchmarks/bench_learn_gp.py`` measures with ``--threads``).
    """
    with _one_blas_thread():
        return _log_marginal_likelihood(theta, X, y)


def _log_marginal_likelihood(
    theta: np.ndarray, X: np.ndarray, y: np.ndarray
) -> tuple[float, np.ndarray]:
    n, d = X.shape
    sf, al, sn = math.exp(theta[0]), math.exp(theta[1]), math.exp(theta[-1])
    ell = np.exp(theta[2:-1])
    Z = X / ell
    half = 0.5 / al
    sq = np.einsum("ij,ij->i", Z, Z)
    u = Z @ Z.T  # u = 1 + r² / (2α), r² = |z|² + |z'|² − 2 z·z', built in place
    u *= -2.0 * half
    u += half * sq[:, None]
    u += half * sq[None, :]
    np.maximum(u, 0.0, out=u)
    u += 1.0
    u[np.diag_indices(n)] = 1.0
    log_u = np.log(u)  # once: both K_f and its α-derivative need it
    Kf = np.multiply(log_u, -al)
    np.exp(Kf, out=Kf)
    Kf *= sf**2
    K = Kf + np.diag(np.full(n, sn**2))
    L, _ = _cholesky(K)
    del K
    a = cho_solve((L, True), y, check_finite=False)
    lml = -0.5 * y @ a - np.log(np.diag(L)).sum() - 0.5 * n * math.log(2 * math.pi)
    W = _inverse_from_cholesky(L)
    del L
    tr_kinv = float(np.trace(W))
    W *= -1.0  # W = a aᵀ − K⁻¹, then W ∘ K_f in place
    W += np.outer(a, a)
    W *= Kf
    del Kf
    grad = np.empty(theta.size)
    grad[0] = float(W.sum())  # ½ tr(W ∂K/∂log σ_f), ∂K/∂log σ_f = 2 K_f
    # ∂K/∂log α = α K_f ∘ (r²/(2αu) − log u) = α K_f ∘ (1 − 1/u − log u)
    wk_log_u = float(np.vdot(W, log_u))
    del log_u
    np.reciprocal(u, out=u)
    W *= u  # B = W ∘ K_f / u
    b1 = W.sum(1)
    grad[1] = 0.5 * al * (grad[0] - float(b1.sum()) - wk_log_u)
    grad[2 : 2 + d] = (Z * Z).T @ b1 - np.einsum("ij,ij->j", Z, W @ Z)
    grad[-1] = (float(a @ a) - tr_kinv) * sn**2  # ½ tr(W ∂K/∂log σ_n), ∂K/∂log σ_n = 2σ_n² I
    return float(lml), grad


def _inverse_from_cholesky(L: np.ndarray, block: int = 256) -> np.ndarray:
    """Return ``(L Lᵀ)⁻¹`` as a full symmetric C-ordered array, from the lower factor ``L``.

    LAPACK ``dpotri`` writes the inverse's lower triangle only; the upper one is then
    filled by blocks, which keeps the transposed copy cache-friendly.
    """
    lower, info = lapack.dpotri(L, lower=1)
    if info:
        raise np.linalg.LinAlgError(f"dpotri failed (info {info})")
    upper = lower.T  # C-ordered view: its upper triangle is the inverse's
    n = upper.shape[0]
    out = np.empty((n, n))
    for i in range(0, n, block):
        diag = upper[i : i + block, i : i + block]
        out[i : i + block, i : i + block] = np.triu(diag) + np.triu(diag, 1).T
        for j in range(i + block, n, block):
            blk = upper[i : i + block, j : j + block]
            out[i : i + block, j : j + block] = blk
            out[j : j + block, i : i + block] = blk.T
    return out


def data_start(X: np.ndarray, y: np.ndarray, alpha: float = 1.0) -> np.ndarray:
    """Return a start ``θ`` for the likelihood search read off the training set.

    ``σ_f`` = the targets' standard deviation, ``σ_n`` = 0.3 of it (a tenth of the
    variance as noise), and ``ℓ_d = s_d √(2D)`` with ``s_d`` feature ``d``'s standard
    deviation: two independent samples are then at ``r² = Σ_d 2 s_d² / ℓ_d² = 1`` on
    average, the scale where the kernel neither saturates nor vanishes, whatever ``D``.
    A constant feature (or target) takes 1 for its deviation.

    At N = 2,000, D = 100 (``benchmarks/bench_learn_gp.py``) the search from here took
    98 evaluations against 180 from ``σ_f = α = 1, ℓ = 3, σ_n = 0.1``, to the same optimum.
    """
    n, d = X.shape
    sd = X.std(axis=0)
    sd = np.where(sd > 0, sd, 1.0)
    sy = float(y.std()) or 1.0
    raw = np.concatenate([[sy, alpha], sd * math.sqrt(2.0 * d), [0.3 * sy]])
    return np.asarray(np.clip(np.log(raw), *_LOG_BOUNDS))


def stratified_subsample(y: np.ndarray, max_points: int, seed: int) -> np.ndarray:
    """Return at most ``max_points`` indices, drawn evenly across the quantiles of ``y``."""
    n = y.size
    if n <= max_points:
        return np.arange(n)
    order = np.argsort(y, kind="stable")
    strata = np.array_split(order, max_points // 10 or 1)
    rng = np.random.default_rng(seed)
    per = max_points / n
    picked = [
        rng.choice(s, size=max(1, round(per * s.size)), replace=False) for s in strata if s.size
    ]
    idx = np.sort(np.concatenate(picked))
    return idx[:max_points]


class GaussianProcessQ:
    """A zero-mean GP regressor with the RQ-ARD kernel; plugs into ``fitted_q_iteration``.

    scikit-learn estimator conventions: constructor parameters only, ``fit`` returns self.

    Args:
        sigma_f: σ_f (the start value when ``optimize``).
        alpha: α.
        lengthscales: ℓ, scalar or one per feature.
        sigma_n: the noise standard deviation σ_n.
        optimize: maximise the log marginal likelihood from the given values.
        restarts: extra L-BFGS-B starts, perturbed from the given values (seeded).
        max_points: fit on at most this many samples (a stratified subsample).
        seed: seeds the restarts and the subsample.
        ftol: L-BFGS-B's relative-reduction stop (:data:`FTOL`).
        start: where the search starts: ``"given"``, the values above; ``"data"``, from
            the training set (:func:`data_start`; α as given). Only with ``optimize``.
        min_lengthscale: the search's lower bound on every ℓ_d (the other bounds are
            1e-4 … 1e4 in each parameter). At the default 1e-4 a lengthscale can collapse:
            the GP then sees white noise in that feature and predicts its prior off the
            training points. On standardised inputs a bound near 0.1 keeps it smooth.
    """

    def __init__(
        self,
        sigma_f: float = 1.0,
        alpha: float = 1.0,
        lengthscales: Any = 1.0,
        sigma_n: float = 0.1,
        optimize: bool = False,
        restarts: int = 2,
        max_points: int = 2000,
        seed: int = 0,
        ftol: float = FTOL,
        start: str = "given",
        min_lengthscale: float = 1e-4,
    ) -> None:
        self.sigma_f = sigma_f
        self.alpha = alpha
        self.lengthscales = lengthscales
        self.sigma_n = sigma_n
        self.optimize = optimize
        self.restarts = restarts
        self.max_points = max_points
        self.seed = seed
        self.ftol = ftol
        self.start = start
        self.min_lengthscale = min_lengthscale

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Return the constructor parameters (scikit-learn convention)."""
        keys = ("sigma_f", "alpha", "lengthscales", "sigma_n", "optimize", "restarts")
        more = ("max_points", "seed", "ftol", "start", "min_lengthscale")
        return {k: getattr(self, k) for k in (*keys, *more)}

    def fit(self, X: Any, y: Any) -> Self:
        """Fit on ``(X, y)``; with ``optimize`` the hyperparameters first.

        Raises:
            ValueError: bad shapes, non-finite values or non-positive hyperparameters.
        """
        Xa = np.asarray(X, dtype=float)
        ya = np.asarray(y, dtype=float).reshape(-1)
        if Xa.ndim != 2 or Xa.shape[0] != ya.size or ya.size == 0:
            raise ValueError(f"X must be (N, D) with N = len(y) > 0, got {Xa.shape}, {ya.size}")
        if not (np.isfinite(Xa).all() and np.isfinite(ya).all()):
            raise ValueError("X and y must be finite (reconstruct missing cells first)")
        self.subsample_ = stratified_subsample(ya, self.max_points, self.seed)
        self.X_train_ = Xa[self.subsample_]
        self.n_features_in_ = Xa.shape[1]
        ell = np.broadcast_to(np.asarray(self.lengthscales, float), (Xa.shape[1],)).copy()
        raw = np.concatenate([[self.sigma_f, self.alpha], ell, [self.sigma_n]])
        if not (np.isfinite(raw).all() and (raw > 0).all()):
            raise ValueError("sigma_f, alpha, lengthscales and sigma_n must be finite and > 0")
        if not (math.isfinite(self.min_lengthscale) and 1e-4 <= self.min_lengthscale < 1e4):
            raise ValueError(f"min_lengthscale must be in [1e-4, 1e4), got {self.min_lengthscale}")
        if self.start not in ("given", "data"):
            raise ValueError(f"start must be 'given' or 'data', got {self.start!r}")
        theta = np.log(raw)
        if self.optimize and self.start == "data":
            theta = data_start(self.X_train_, ya[self.subsample_], self.alpha)
        if self.optimize:
            theta = self._optimise(theta, self.X_train_, ya[self.subsample_])
        self.theta_ = theta
        self.sigma_f_, self.alpha_ = math.exp(theta[0]), math.exp(theta[1])
        self.lengthscales_ = np.exp(theta[2:-1])
        self.sigma_n_ = math.exp(theta[-1])
        self._z_train = self.X_train_ / self.lengthscales_
        self._z_sq = np.einsum("ij,ij->i", self._z_train, self._z_train)
        with _one_blas_thread():  # as the likelihood's evaluation
            K = rq_ard_kernel(
                self.X_train_, self.X_train_, self.sigma_f_, self.alpha_, self.lengthscales_
            )
            K[np.diag_indices_from(K)] += self.sigma_n_**2
            self.L_, self.jitter_ = _cholesky(K)
        if self.jitter_:
            warnings.warn(f"GP covariance needed jitter {self.jitter_:.1e}", stacklevel=2)
        return self.refit(ya)

    def refit(self, y: Any) -> Self:
        """New targets on the same samples, hyperparameters and factorisation held."""
        ya = np.asarray(y, dtype=float).reshape(-1)
        if not hasattr(self, "L_"):
            raise ValueError("refit needs a fit first")
        if not np.isfinite(ya).all():
            raise ValueError("y must be finite")
        self.y_train_ = ya[self.subsample_]
        with _one_blas_thread():
            self.a_ = cho_solve((self.L_, True), self.y_train_)
        self.log_marginal_likelihood_ = float(
            -0.5 * self.y_train_ @ self.a_
            - np.log(np.diag(self.L_)).sum()
            - 0.5 * self.y_train_.size * math.log(2 * math.pi)
        )
        return self

    def _optimise(self, theta0: np.ndarray, X: np.ndarray, y: np.ndarray) -> np.ndarray:
        rng = np.random.default_rng(self.seed)
        starts = [theta0] + [
            theta0 + rng.normal(0.0, 1.0, theta0.size) for _ in range(self.restarts)
        ]
        bounds = [_LOG_BOUNDS] * theta0.size
        bounds[2:-1] = [(math.log(self.min_lengthscale), _LOG_BOUNDS[1])] * (theta0.size - 3)
        best = _search(starts, X, y, self.ftol, bounds)
        self.optimisation_ = best[1]  # evaluations, converged (benchmarks read it)
        return best[0]

    def predict(self, X: Any, return_var: bool = False) -> Any:
        """Return the latent mean, or ``(mean, var)`` with ``return_var`` (σ_n² not added)."""
        if not hasattr(self, "a_"):
            raise ValueError("GaussianProcessQ is not fitted")
        Xa = np.atleast_2d(np.asarray(X, dtype=float))
        if Xa.shape[1] != self.n_features_in_:
            raise ValueError(f"X has {Xa.shape[1]} features, the model {self.n_features_in_}")
        # The training inputs scaled by ℓ and their squared norms are kept from the fit:
        # a decision's kernel is then one (S × D)·(D × N) product and two passes. One BLAS
        # thread: at these sizes a second one only cost (bench_learn_gibbs.py).
        with _one_blas_thread():
            Zs = Xa / self.lengthscales_
            r2 = Zs @ self._z_train.T
            r2 *= -2.0
            r2 += np.einsum("ij,ij->i", Zs, Zs)[:, None]
            r2 += self._z_sq[None, :]
            np.maximum(r2, 0.0, out=r2)
            Ks = self.sigma_f_**2 * (1.0 + r2 / (2.0 * self.alpha_)) ** (-self.alpha_)
            mean = Ks @ self.a_
            if not return_var:
                return mean
            V = solve_triangular(self.L_, Ks.T, lower=True, check_finite=False)
        var = np.maximum(self.sigma_f_**2 - np.einsum("ij,ij->j", V, V), 0.0)
        return mean, var


def _search(
    starts: list[np.ndarray],
    X: np.ndarray,
    y: np.ndarray,
    ftol: float = FTOL,
    bounds: list[tuple[float, float]] | None = None,
) -> tuple[np.ndarray, dict[str, Any]]:
    """Return the best L-BFGS-B optimum of the log likelihood over ``starts`` and a record.

    ``bounds``: per parameter of ``θ`` (log values); default :data:`_LOG_BOUNDS` for all.
    """

    def nll(th: np.ndarray) -> tuple[float, np.ndarray]:
        try:
            v, g = log_marginal_likelihood(th, X, y)
        except np.linalg.LinAlgError:
            return 1e25, np.zeros_like(th)
        if not (math.isfinite(v) and np.isfinite(g).all()):
            return 1e25, np.zeros_like(th)
        return -v, -g

    if bounds is None:
        bounds = [_LOG_BOUNDS] * starts[0].size
    lo, hi = np.array(bounds).T
    best, best_val, evaluations, converged = starts[0], math.inf, 0, False
    for start in starts:
        res = minimize(
            nll,
            np.clip(start, lo, hi),
            jac=True,
            method="L-BFGS-B",
            bounds=bounds,
            options={"ftol": ftol},
        )
        evaluations += int(res.nfev)
        if np.isfinite(res.fun) and res.fun < best_val:
            best, best_val, converged = res.x, float(res.fun), bool(res.success)
    return np.asarray(best), {"evaluations": evaluations, "converged": converged}
