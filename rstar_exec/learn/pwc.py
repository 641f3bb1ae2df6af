"""Piecewise-constant regression (seed 000 §III-B, eq. 3-6): ``Q(s) = Σ_k Λ[k, Ω(s_k)]``.

Each feature is standardised with its training mean and standard deviation and cut into
``U`` equal bins between its training minimum and maximum; the first and last bins are
open (seed 000, footnote 2), so a value outside the training range falls into a border
bin. The fit is the minimum-norm least-squares solution ``λ = A⁺ y`` of eq. 6, where ``A``
is the one-hot design matrix of eq. 5 (one 1 per feature per row).

``A`` is rank-deficient by at least ``K − 1`` (every feature's ``U`` columns sum to the
same all-ones column), and by one more per empty bin; ``A⁺`` handles both. Since
``A⁺ = (AᵀA)⁺ Aᵀ`` and ``AᵀA`` is only ``KU × KU``, the fit factors the Gram matrix once
(a symmetric eigendecomposition) and keeps ``P = (AᵀA)⁺``; a new target vector on the same
samples is then ``λ = P (Aᵀ y)``: a matrix-vector product, not a new pseudo-inverse.
That is what fitted Q-iteration needs (only ``y`` changes between its iterations):
:meth:`PiecewiseConstantQ.refit`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Self

import numpy as np

_RANK_TOL = 1e-10
"""Eigenvalues of ``AᵀA`` below this fraction of the largest are treated as zero."""


@dataclass(frozen=True, slots=True)
class Binning:
    """Per-feature standardisation and equal-width bins with open border bins.

    Attributes:
        keep: indices of the input columns used (zero-variance columns dropped).
        mean: training mean of each kept column.
        std: training standard deviation of each kept column (> 0).
        low: standardised training minimum of each kept column.
        width: standardised bin width ``(max − min) / U`` of each kept column.
        bins: ``U``, the number of bins per feature.
    """

    keep: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    low: np.ndarray
    width: np.ndarray
    bins: int

    @classmethod
    def from_training(cls, X: np.ndarray, bins: int, *, warn: bool = True) -> Binning:
        """Fit the binning to training samples ``X`` (N × M); warn about dropped columns."""
        mean = X.mean(axis=0)
        std = X.std(axis=0)
        # Constant by range, not by std: the std of a constant column can round to 1e-17.
        spread = np.ptp(X, axis=0) if X.shape[0] else np.zeros(X.shape[1])
        keep = np.flatnonzero(spread > 0.0)
        dropped = X.shape[1] - keep.size
        if dropped and warn:
            warnings.warn(
                f"{dropped} zero-variance feature(s) dropped: columns "
                f"{np.flatnonzero(spread <= 0.0).tolist()}",
                stacklevel=3,
            )
        mean, std = mean[keep], std[keep]
        Z = (X[:, keep] - mean) / std
        low = Z.min(axis=0) if Z.size else np.zeros(0)
        high = Z.max(axis=0) if Z.size else np.zeros(0)
        return cls(keep, mean, std, low, (high - low) / bins, bins)

    @property
    def n_features(self) -> int:
        """The number of features kept."""
        return int(self.keep.size)

    def index(self, X: np.ndarray) -> np.ndarray:
        """Return Ω: the bin of every kept feature of every row, ``(N, K)`` ints in ``[0, U)``."""
        Z = (X[:, self.keep] - self.mean) / self.std
        raw = np.floor((Z - self.low) / self.width)
        return np.asarray(np.clip(raw, 0, self.bins - 1), dtype=np.intp)

    def columns(self, X: np.ndarray) -> np.ndarray:
        """Return the column of ``A`` (eq. 5) that each (row, feature) activates, ``(N, K)``."""
        return self.index(X) + self.bins * np.arange(self.n_features)


def _check_X(X: Any, name: str = "X") -> np.ndarray:
    arr = np.asarray(X, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array (samples × features), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} holds NaN or infinite values; reconstruct missing cells first")
    return arr


def _check_y(y: Any, n: int) -> np.ndarray:
    arr = np.asarray(y, dtype=float).reshape(-1)
    if arr.size != n:
        raise ValueError(f"y has {arr.size} values for {n} samples")
    if not np.isfinite(arr).all():
        raise ValueError("y holds NaN or infinite values")
    return arr


def _gram(cols: np.ndarray, n_cols: int, chunk: int = 4096) -> np.ndarray:
    """Return ``AᵀA`` of the one-hot design (eq. 5), built in row chunks to bound memory."""
    gram = np.zeros((n_cols, n_cols))
    k = cols.shape[1]
    for start in range(0, cols.shape[0], chunk):
        block = cols[start : start + chunk]
        A = np.zeros((block.shape[0], n_cols))
        A[np.repeat(np.arange(block.shape[0]), k), block.reshape(-1)] = 1.0
        gram += A.T @ A
    return gram


class PiecewiseConstantQ:
    """A sum of per-feature piecewise-constant functions (seed 000 eq. 3), fitted by eq. 6.

    Follows scikit-learn's estimator conventions: constructor parameters only, ``fit``
    returns ``self``, learned attributes end with ``_``.

    Args:
        bins: ``U``, the number of equal bins per feature (the border bins are open).
    """

    def __init__(self, bins: int = 10) -> None:
        self.bins = bins

    @classmethod
    def from_parts(
        cls, binning: Binning, table: np.ndarray, intercept: float, n_features_in: int
    ) -> PiecewiseConstantQ:
        """Rebuild a fitted regressor from its stored parts, for prediction only (no refit).

        Args:
            binning: the fitted standardisation and bins.
            table: ``(binning.n_features, U)`` bin constants Λ.
            intercept: added to every prediction (the mean when every feature was constant).
            n_features_in: the width of the rows it predicts on.
        """
        out = cls(bins=binning.bins)
        out.binning_ = binning
        out.table_ = np.asarray(table, dtype=float).reshape(binning.n_features, binning.bins)
        out.intercept_ = float(intercept)
        out.n_features_in_ = int(n_features_in)
        return out

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Return the constructor parameters (scikit-learn convention)."""
        return {"bins": self.bins}

    def set_params(self, **params: Any) -> Self:
        """Set constructor parameters (scikit-learn convention)."""
        for key, value in params.items():
            if key != "bins":
                raise ValueError(f"unknown parameter {key!r} for PiecewiseConstantQ")
            self.bins = value
        return self

    def fit(self, X: Any, y: Any) -> Self:
        """Fit ``λ = A⁺ y`` on samples ``X`` (N × M) and targets ``y`` (N).

        Raises:
            ValueError: bad shapes, non-finite values, no samples, or ``bins < 1``.
        """
        if not isinstance(self.bins, int) or isinstance(self.bins, bool) or self.bins < 1:
            raise ValueError(f"bins must be an integer >= 1, got {self.bins!r}")
        Xa = _check_X(X)
        if Xa.shape[0] == 0:
            raise ValueError("no samples to fit")
        ya = _check_y(y, Xa.shape[0])
        self.binning_ = Binning.from_training(Xa, self.bins)
        self._cols = self.binning_.columns(Xa)
        n_cols = self.bins * self.binning_.n_features
        self.n_features_in_ = Xa.shape[1]
        if n_cols == 0:  # every feature constant: the best constant is the mean
            self._pinv_gram = np.zeros((0, 0))
            self.intercept_ = float(ya.mean())
            self.table_ = np.zeros((0, self.bins))
            return self
        gram = _gram(self._cols, n_cols)
        w, V = np.linalg.eigh(gram)
        inv = np.where(w > _RANK_TOL * max(float(w[-1]), 1.0), 1.0 / np.where(w > 0, w, 1.0), 0.0)
        self._pinv_gram = (V * inv) @ V.T
        self.intercept_ = 0.0
        return self.refit(ya)

    def refit(self, y: Any) -> Self:
        """Refit on the samples of the last :meth:`fit` with new targets: ``λ = (AᵀA)⁺ Aᵀ y``.

        Raises:
            ValueError: called before ``fit``, or ``y`` of the wrong length or non-finite.
        """
        if not hasattr(self, "_cols"):
            raise ValueError("refit needs a fit first")
        ya = _check_y(y, self._cols.shape[0])
        if self._pinv_gram.size == 0:
            self.intercept_ = float(ya.mean())
            return self
        n_cols = self._pinv_gram.shape[0]
        aty = np.bincount(
            self._cols.reshape(-1), weights=np.repeat(ya, self._cols.shape[1]), minlength=n_cols
        )
        lam = self._pinv_gram @ aty
        self.table_ = lam.reshape(self.binning_.n_features, self.bins)
        return self

    def predict(self, X: Any) -> np.ndarray:
        """Return ``Q(s) = Σ_k Λ[k, Ω(s_k)]`` (eq. 3) for every row of ``X``.

        Raises:
            ValueError: not fitted, or ``X`` of the wrong width or non-finite.
        """
        if not hasattr(self, "binning_"):
            raise ValueError("PiecewiseConstantQ is not fitted")
        Xa = _check_X(X)
        if Xa.shape[1] != self.n_features_in_:
            raise ValueError(f"X has {Xa.shape[1]} features, the model {self.n_features_in_}")
        if self.table_.size == 0:
            return np.full(Xa.shape[0], self.intercept_)
        idx = self.binning_.index(Xa)
        k = np.arange(self.binning_.n_features)
        return np.asarray(self.table_[k, idx].sum(axis=1) + self.intercept_, dtype=float)
