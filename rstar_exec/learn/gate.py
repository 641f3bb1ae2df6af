"""QPDF and the safety gate (seed 001 §III-C): choose a mode, or stop and call the operator.

For each mode ``c`` the QPDF is the mixture of the GP's Gaussians over the Gibbs samples
``x^s``: ``QPDF_c = (1/S) Σ_s N(μ_c(x^s), σ_c²(x^s))``, so
``P(Q_c > 0) = (1/S) Σ_s Φ(μ_c(x^s) / σ_c(x^s))``. Modes with ``P(Q_c > 0) > 0.8`` are
permitted; the permitted mode with the highest mixture mean ``(1/S) Σ_s μ_c(x^s)`` is
chosen. If no mode is permitted the robot stops and the operator is called.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.special import ndtr

THRESHOLD = 0.8
"""The seed's safety threshold on ``P(Q > 0)``."""


@dataclass(frozen=True)
class QPDF:
    """Per-mode Gaussian mixtures: the components' means and variances, ``(S, M)``."""

    mu: np.ndarray
    var: np.ndarray

    @property
    def mean(self) -> np.ndarray:
        """The mixture mean of each mode, ``(M,)``."""
        return np.asarray(self.mu.mean(axis=0))

    @property
    def p_positive(self) -> np.ndarray:
        """``P(Q_c > 0)`` of each mode, ``(M,)`` (a zero-variance component: μ > 0)."""
        sd = np.sqrt(self.var)
        z = np.divide(self.mu, sd, out=np.where(self.mu > 0, np.inf, -np.inf), where=sd > 0)
        return np.asarray(ndtr(z).mean(axis=0))

    def density(self, q: Any) -> np.ndarray:
        """The mixture density of every mode at the values ``q``, ``(len(q), M)``."""
        qa = np.asarray(q, dtype=float).reshape(-1, 1, 1)
        sd = np.sqrt(np.maximum(self.var, 1e-300))
        comp = np.exp(-0.5 * ((qa - self.mu) / sd) ** 2) / (sd * np.sqrt(2 * np.pi))
        return np.asarray(comp.mean(axis=1))


@dataclass(frozen=True)
class GateDecision:
    """What the gate decided: a mode index, or ``None`` and the operator call."""

    mode: int | None
    permitted: tuple[int, ...]
    p_positive: tuple[float, ...]
    mean: tuple[float, ...]

    @property
    def operator_call(self) -> bool:
        """True when no mode is permitted: stop and call the operator."""
        return self.mode is None


def qpdf_from_samples(predict: Any, samples: np.ndarray) -> QPDF:
    """Evaluate every mode's GP on every sample: ``predict(X) -> (mean (S, M), var (S, M))``."""
    mu, var = predict(np.atleast_2d(samples))
    return QPDF(np.asarray(mu, float), np.asarray(var, float))


def gate(qpdf: QPDF, threshold: float = THRESHOLD) -> GateDecision:
    """Permit modes with ``P(Q > 0) > threshold``; choose the highest mean, or none."""
    p = qpdf.p_positive
    mean = qpdf.mean
    permitted = tuple(int(c) for c in np.flatnonzero(p > threshold))
    mode = None
    if permitted:
        # Ties on the mean go to the lowest mode index (the dictionary's mode order).
        mode = max(permitted, key=lambda c: (mean[c], -c))
    return GateDecision(mode, permitted, tuple(map(float, p)), tuple(map(float, mean)))
