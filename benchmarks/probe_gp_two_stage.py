"""A two-stage GP likelihood search, measured and rejected (docs/learning.md, GP speed).

``bench_learn_gp.py``'s data set (N = 2,000, D = 100, two relevant features): the search
first on a stratified subsample of ``--m`` points from ``gp.data_start`` to ``gp.FTOL``,
then on all points from that optimum with σ_f, α and σ_n reset to the full set's data
start. Prints both stages' evaluations and time, the log likelihood on all points and the
held-out RMS error (compare with ``bench_learn_gp.py``'s fit from the data start).

    flock /tmp/rstar-numeric.lock python benchmarks/probe_gp_two_stage.py [--m M]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_learn_gp import held_out_rmse
from threadpoolctl import threadpool_limits

from rstar_exec.learn.gp import _search, data_start, log_marginal_likelihood, stratified_subsample


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--m", type=int, default=400, help="subsample size of the first stage")
    args = ap.parse_args()
    n, d = 2000, 100
    rng = np.random.default_rng(0)
    X = rng.normal(size=(n, d))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=n)
    Xt = np.random.default_rng(1).normal(size=(2000, d))
    ft = np.sin(Xt[:, 0]) + 0.5 * Xt[:, 1]
    with threadpool_limits(1):
        t0 = time.perf_counter()
        idx = stratified_subsample(y, args.m, 0)
        th1, rec1 = _search([data_start(X[idx], y[idx])], X[idx], y[idx])
        t1 = time.perf_counter() - t0
        th2 = th1.copy()
        th2[[0, 1, -1]] = data_start(X, y)[[0, 1, -1]]
        th, rec = _search([th2], X, y)
        t = time.perf_counter() - t0
        lml = log_marginal_likelihood(th, X, y)[0]
    ell = np.exp(th[2:-1])
    print(
        f"stage 1 ({args.m} points): {rec1['evaluations']} evaluations, {t1:.1f} s; "
        f"stage 2: {rec['evaluations']} evaluations; total {t:.1f} s; log L {lml:.3f}; "
        f"ℓ relevant {ell[:2].round(2).tolist()}, median of the rest {np.median(ell[2:]):.0f}; "
        f"held-out RMSE {held_out_rmse(th, X, y, Xt, ft):.4f}"
    )


if __name__ == "__main__":
    main()
