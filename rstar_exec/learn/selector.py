"""The learned mode selector (seed 000 eq. 2 with its damping): features in, a mode out.

Seed 000 §IV-A averages the Q-values over a 1 s window of samples before the argmax, to
keep the robot from oscillating between modes. Here a decision is made once per unit
primitive, so the window is the samples of the last primitive (its 10 Hz trace):
``Q̄(c) = mean_t Q(c, s_t)``, then ``c* = argmax_c Q̄(c)`` (ties: the lowest mode index),
and a switch away from the current mode needs ``Q̄(c*) − Q̄(c_now) > switch_margin`` (a
mode change walks the graph's transition path and costs energy; the margin is the
hysteresis that keeps a near-tie from flipping every step).

Pure and fast: one decision is a few small array operations (benchmarks/
bench_learn_decision.py measures it against a unit step's physics time).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from rstar_exec.learn.gp_model import GpLearnedQ
from rstar_exec.learn.model import LearnedQ
from rstar_exec.learn.product import ModelProduct

if TYPE_CHECKING:  # the gate imports scipy
    from rstar_exec.learn.gate import QPDF


GIBBS_BURN_IN = 20
"""Gibbs sweeps discarded before the samples (seed 001's reference values)."""
GIBBS_SAMPLES = 50
"""Gibbs samples the QPDF is the mixture over."""
GIBBS_SEED = 0
"""Every decision's Gibbs generator starts from this seed: the same senses, the same choice."""


class LearnedSelector:
    """Chooses the mode from the samples of the last primitive (module docstring).

    Args:
        q: the learned Q of the raw feature vector (seed 000's tables or seed 001's GPs).
        modes: the mode names, in the order ``q`` indexes them.
        switch_margin: how much better (in Q units) a mode must be to leave the current one.

    Raises:
        ValueError: a negative or non-finite margin, a mode count that disagrees with ``q``.
    """

    def __init__(
        self,
        q: LearnedQ | GpLearnedQ,
        modes: Sequence[str],
        switch_margin: float = 0.0,
        forests: Any = None,
    ) -> None:
        if not (np.isfinite(switch_margin) and switch_margin >= 0.0):
            raise ValueError(f"switch_margin must be finite and >= 0, got {switch_margin!r}")
        if len(modes) != q.n_modes:
            raise ValueError(f"{len(modes)} mode names for a Q of {q.n_modes} modes")
        if forests is not None and not isinstance(q, GpLearnedQ):
            raise ValueError("forests go with a GP Q (a QPDF needs the Q's variance)")
        self.q = q
        self.modes = tuple(modes)
        self.switch_margin = float(switch_margin)
        if forests is not None:
            from rstar_exec.learn.reconstruct import bank_of

            # packed once here, when the product is activated, not on the first decision
            # that meets a missing cell (seconds for 360 forests: a jitter in flight)
            forests = bank_of(forests)
        self.forests = forests

    @classmethod
    def from_product(cls, product: ModelProduct, switch_margin: float = 0.0) -> LearnedSelector:
        """Return the selector of a loaded model file (with its forests, if it pins any)."""
        return cls(product.q, product.modes, switch_margin, product.forests)

    @property
    def feature_names(self) -> tuple[str, ...]:
        """The feature vector the selector expects, in order."""
        return self.q.feature_names

    def q_values(self, features: np.ndarray) -> np.ndarray:
        """Return ``Q̄``: the Q of every mode averaged over the samples, ``(n_modes,)``.

        Args:
            features: one sample ``(F,)`` or the samples of the last primitive ``(T, F)``.

        Raises:
            ValueError: no sample, the wrong width, a non-finite feature.
        """
        X = np.asarray(features, dtype=float)
        X = X.reshape(1, -1) if X.ndim == 1 else X
        if X.ndim != 2 or X.shape[0] == 0:
            raise ValueError("features must be one sample (F,) or samples (T, F), T >= 1")
        return np.asarray(self.q.q(X).mean(axis=0), dtype=float)

    def qpdf(self, features: np.ndarray, dem: np.ndarray | None = None) -> QPDF:
        """Return the QPDF of every mode (seed 001 §III-C).

        A GP Q gives one Gaussian ``N(μ_c(x), σ_c²(x))`` per sample ``x``, and the QPDF is
        their mixture; seed 000's tables have no variance, so theirs is one point mass per
        sample. ``(T, F)`` samples, or one ``(F,)``. With forests and one state's ``dem``
        (NaN: missing) that has missing cells, the samples are Gibbs draws of them
        (:data:`GIBBS_BURN_IN` sweeps, then :data:`GIBBS_SAMPLES`; generator seeded with
        :data:`GIBBS_SEED` each decision, so a decision replays exactly); without, the
        features as computed (the least-squares plane filled the missing cells).

        Raises:
            ValueError: bad features (as :meth:`q_values`), a DEM of another shape.
        """
        from rstar_exec.learn.gate import QPDF

        if self.forests is not None and dem is not None and np.isnan(dem).any():
            from rstar_exec.learn.precision import qpdf_gibbs

            assert isinstance(self.q, GpLearnedQ)
            S = np.asarray(features, dtype=float).reshape(-1)
            return qpdf_gibbs(
                self.q.q_mean_var,
                S,
                np.asarray(dem, dtype=float),
                self.forests,
                np.random.default_rng(GIBBS_SEED),
                burn_in=GIBBS_BURN_IN,
                samples=GIBBS_SAMPLES,
            )
        X = np.asarray(features, dtype=float)
        X = X.reshape(1, -1) if X.ndim == 1 else X
        if X.ndim != 2 or X.shape[0] == 0:
            raise ValueError("features must be one sample (F,) or samples (T, F), T >= 1")
        if isinstance(self.q, GpLearnedQ):
            mu, var = self.q.q_mean_var(X)
        else:
            mu = np.asarray(self.q.q(X), dtype=float)
            var = np.zeros_like(mu)
        return QPDF(mu, var)

    def choose(
        self,
        features: np.ndarray,
        mode_now: int | None,
        allowed: Sequence[bool] | None = None,
    ) -> int:
        """Return the index of the mode for the next primitive.

        Args:
            features: the samples of the last primitive, ``(T, F)``, or one sample ``(F,)``.
            mode_now: the current mode's index, or None (no mode yet: no hysteresis).
            allowed: per mode, whether it may be chosen now (default: all). The current
                mode stays only while it is allowed.

        Raises:
            ValueError: bad features, ``mode_now`` out of range, no mode allowed, or only
                modes without a learned Q allowed.
        """
        return self.pick(self.q_values(features), mode_now, allowed)

    def pick(
        self, q: np.ndarray, mode_now: int | None, allowed: Sequence[bool] | None = None
    ) -> int:
        """:meth:`choose` from ``Q̄`` already computed (:meth:`q_values`); same rules, errors."""
        q = np.asarray(q, dtype=float)
        ok = np.ones(q.size, bool) if allowed is None else np.asarray(allowed, bool)
        if ok.shape != q.shape or not ok.any():
            raise ValueError(f"allowed must mark at least one of {q.size} modes")
        if mode_now is not None and not 0 <= mode_now < q.size:
            raise ValueError(f"mode_now {mode_now} is not a mode index (0..{q.size - 1})")
        masked = np.where(ok, q, -np.inf)
        if not np.isfinite(masked).any():
            raise ValueError("no allowed mode has a learned Q (the data never took them)")
        best = int(np.argmax(masked))
        if mode_now is None or best == mode_now or not ok[mode_now]:
            return best
        return best if q[best] - q[mode_now] > self.switch_margin else int(mode_now)
