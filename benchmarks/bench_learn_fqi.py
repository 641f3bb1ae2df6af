"""Fitted Q-iteration speed: the once-factored PWC fit against a dense pinv per iteration.

Seed 000's regressor solves ``λ = A⁺ y`` (eq. 6) every FQI iteration, but ``A`` never
changes, only ``y``. This runs 30 iterations on 10,000 samples × 50 features × 4 modes
(U = 10) both ways in one process and prints the ratio, plus the cost of one on-board
decision (one feature vector -> argmax over modes).

    python benchmarks/bench_learn_fqi.py
"""

from __future__ import annotations

import time

import numpy as np

from rstar_exec.learn import PiecewiseConstantQ, fitted_q_iteration


class DensePinvQ(PiecewiseConstantQ):
    """The same model, solved with a fresh dense ``numpy.linalg.pinv(A)`` on every fit."""

    def refit(self, y):  # noqa: D102 - the baseline: recompute A⁺ each time
        cols = self._cols
        n_cols = self.binning_.n_features * self.bins
        A = np.zeros((cols.shape[0], n_cols))
        A[np.repeat(np.arange(cols.shape[0]), cols.shape[1]), cols.reshape(-1)] = 1.0
        self.table_ = (np.linalg.pinv(A) @ np.asarray(y, float)).reshape(-1, self.bins)
        return self


def dataset(n: int = 10_000, m: int = 50, modes: int = 4, seed: int = 0):
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(n, m))
    S_next = S + 0.1 * rng.normal(size=(n, m))
    C = rng.integers(0, modes, size=n)
    R = np.tanh(S[:, 0]) - 0.5 * (C == 2) + 0.1 * rng.normal(size=n)
    done = rng.random(n) < 0.02
    return S, C, R, S_next, done, modes


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main() -> None:
    S, C, R, S2, done, modes = dataset()
    ours, t_ours = timed(lambda: fitted_q_iteration(S, C, R, S2, done, modes, iterations=30))
    dense, t_dense = timed(
        lambda: fitted_q_iteration(
            S, C, R, S2, done, modes, regressor=lambda: DensePinvQ(bins=10), iterations=30
        )
    )
    gap = float(np.max(np.abs(ours.q(S[:500]) - dense.q(S[:500]))))
    print(f"FQI 30 iterations, {S.shape[0]:,} samples x {S.shape[1]} features x {modes} modes")
    print(f"  once-factored Gram (ours): {t_ours:6.2f} s  ({ours.iterations_run} iterations)")
    print(f"  dense pinv per iteration : {t_dense:6.2f} s")
    print(f"  ratio ours / dense       : {t_ours / t_dense:6.3f}   max |ΔQ| {gap:.2e}")
    x = S[:1]
    reps = 2000
    t0 = time.perf_counter()
    for _ in range(reps):
        ours.greedy(x)
    per = (time.perf_counter() - t0) / reps
    print(f"  one decision (features -> mode): {per * 1e6:.0f} µs")


if __name__ == "__main__":
    main()
