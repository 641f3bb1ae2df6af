"""Fitted Q-iteration (seed 000 Alg. 1, lines 4-7) with one regressor per mode.

Samples are ``(s^i, c^i, r^i, s^{i+1}, done^i)``. Start with ``Q ≡ 0``; repeat: targets
``y^i = r^i + γ·max_{c'} Q(c', s^{i+1})`` (just ``r^i`` where the episode ended at ``i``,
Alg. 1 line 5), then refit every ``Q_c`` on the samples whose mode is ``c`` (line 6).
Stop after ``iterations`` or when no training prediction moved by more than
``tol × (range of the targets)`` (line 7), and say which.

Any regressor with ``fit(X, y)`` / ``predict(X)`` plugs in. A regressor that also has
``refit(y)`` (same samples, new targets — :class:`~rstar_exec.learn.pwc.PiecewiseConstantQ`)
is fitted once per mode and then only refitted: its design matrix never changes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from rstar_exec.learn.pwc import PiecewiseConstantQ


class Regressor(Protocol):
    """What fitted Q-iteration needs of a per-mode regressor."""

    def fit(self, X: Any, y: Any) -> Any:
        """Fit on samples ``X`` and targets ``y``."""
        ...

    def predict(self, X: Any) -> np.ndarray:
        """Predict one value per row of ``X``."""
        ...


@dataclass(frozen=True)
class FittedQ:
    """The result of :func:`fitted_q_iteration`.

    Attributes:
        regressors: one fitted regressor per mode, in mode order ``0..n_modes−1``.
        gamma: the discount factor used.
        iterations_run: how many iterations ran.
        converged: True if it stopped on ``tol``, False if on the iteration count.
        max_change: per iteration, the largest change of any training prediction.
    """

    regressors: tuple[Any, ...]
    gamma: float
    iterations_run: int
    converged: bool
    max_change: tuple[float, ...] = field(default=())

    @property
    def n_modes(self) -> int:
        """The number of modes."""
        return len(self.regressors)

    def q(self, S: Any) -> np.ndarray:
        """Return ``Q(c, s)`` for every row of ``S`` and every mode: ``(N, n_modes)``."""
        S = np.asarray(S, dtype=float)
        return np.column_stack([r.predict(S) for r in self.regressors])

    def greedy(self, S: Any) -> np.ndarray:
        """Return ``argmax_c Q(c, s)`` (eq. 2) per row; ties go to the lowest mode index."""
        return np.asarray(np.argmax(self.q(S), axis=1), dtype=np.intp)


def _check_inputs(
    S: Any, C: Any, R: Any, S_next: Any, done: Any, n_modes: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    S_a = np.asarray(S, dtype=float)
    S_n = np.asarray(S_next, dtype=float)
    if S_a.ndim != 2 or S_n.shape != S_a.shape:
        raise ValueError(f"S and S_next must be 2-D of one shape, got {S_a.shape} and {S_n.shape}")
    n = S_a.shape[0]
    C_a = np.asarray(C).reshape(-1)
    R_a = np.asarray(R, dtype=float).reshape(-1)
    d_a = np.asarray(done).reshape(-1).astype(bool)
    if not (C_a.size == R_a.size == d_a.size == n):
        raise ValueError(f"C, R and done must hold one value per sample ({n})")
    if not np.isfinite(R_a).all():
        raise ValueError("R holds NaN or infinite rewards")
    if not isinstance(n_modes, int) or n_modes < 1:
        raise ValueError(f"n_modes must be a positive integer, got {n_modes!r}")
    if C_a.size and (
        not np.issubdtype(C_a.dtype, np.integer) or C_a.min() < 0 or C_a.max() >= n_modes
    ):
        raise ValueError(f"C must hold integer modes in 0..{n_modes - 1}")
    # s^{i+1} is meaningless where the episode ended there: never evaluated, so any value
    # (NaN included) is accepted; the state itself stands in.
    S_n = np.where(d_a[:, None], S_a, S_n)
    missing = sorted(set(range(n_modes)) - set(C_a.tolist()))
    if missing:
        raise ValueError(f"no samples for mode(s) {missing}: every mode needs data")
    return S_a, C_a.astype(np.intp), R_a, S_n, d_a


def fitted_q_iteration(
    S: Any,
    C: Any,
    R: Any,
    S_next: Any,
    done: Any,
    n_modes: int,
    regressor: Callable[[], Any] = lambda: PiecewiseConstantQ(bins=10),
    gamma: float = 0.8,
    iterations: int = 30,
    tol: float = 0.0,
) -> FittedQ:
    """Run fitted Q-iteration (seed 000 Alg. 1) and return the per-mode Q-functions.

    Args:
        S: states ``s^i``, ``(N, M)``.
        C: modes taken, integers ``0..n_modes−1`` in the dictionary's mode order, ``(N,)``.
        R: rewards ``r^i``, ``(N,)``.
        S_next: next states ``s^{i+1}``, ``(N, M)`` (ignored where ``done``).
        done: True where the episode ended at sample ``i``, ``(N,)``.
        n_modes: the number of modes.
        regressor: builds a fresh, unfitted regressor (one per mode).
        gamma: the discount factor γ (seed 000 §IV-A: 0.8).
        iterations: the most iterations to run (seed 000 §IV-A: 30).
        tol: stop early when no training prediction changes by more than
            ``tol × (max(y) − min(y))`` in one iteration.

    Returns:
        FittedQ: the regressors, and how and when the iteration stopped.

    Raises:
        ValueError: inconsistent shapes, non-finite rewards, modes out of range, a mode
            without samples, or ``gamma``/``iterations``/``tol`` out of their domains.
    """
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma must be in [0, 1), got {gamma!r}")
    if not isinstance(iterations, int) or iterations < 1:
        raise ValueError(f"iterations must be an integer >= 1, got {iterations!r}")
    if not tol >= 0.0:
        raise ValueError(f"tol must be >= 0, got {tol!r}")
    S_a, C_a, R_a, S_n, d_a = _check_inputs(S, C, R, S_next, done, n_modes)
    members = [np.flatnonzero(C_a == c) for c in range(n_modes)]
    live = ~d_a
    regs: list[Any] = [None] * n_modes
    pred = np.zeros(S_a.shape[0])  # Q(c^i, s^i) on the training samples; Q ≡ 0 to start
    q_next = np.zeros((S_a.shape[0], n_modes))
    changes: list[float] = []
    converged = False
    run = 0
    for run in range(1, iterations + 1):  # noqa: B007 - `run` is reported after the loop
        y = R_a + gamma * np.where(live, q_next.max(axis=1), 0.0)  # Alg. 1 line 5
        new_pred = np.empty_like(pred)
        for c, idx in enumerate(members):  # Alg. 1 line 6, per mode
            reg = regs[c]
            if reg is not None and hasattr(reg, "refit"):
                reg.refit(y[idx])
            else:
                reg = regressor()
                reg.fit(S_a[idx], y[idx])
                regs[c] = reg
            new_pred[idx] = reg.predict(S_a[idx])
        change = float(np.max(np.abs(new_pred - pred))) if pred.size else 0.0
        changes.append(change)
        pred = new_pred
        q_next = np.column_stack([r.predict(S_n) for r in regs])
        span = float(y.max() - y.min()) if y.size else 0.0
        if run > 1 and change <= tol * span:  # Alg. 1 line 7
            converged = True
            break
    return FittedQ(tuple(regs), gamma, run, converged, tuple(changes))


def as_int_modes(modes: Sequence[str], order: Sequence[str]) -> np.ndarray:
    """Map mode names to their index in ``order`` (the dictionary's mode order).

    Raises:
        ValueError: a name that is not in ``order``.
    """
    index = {m: i for i, m in enumerate(order)}
    try:
        return np.array([index[m] for m in modes], dtype=np.intp)
    except KeyError as exc:
        raise ValueError(f"unknown mode {exc.args[0]!r}; modes are {list(order)}") from None
