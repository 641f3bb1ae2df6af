"""GP hyperparameter fit at N = 2,000, D = 100 (seed 001's GP Q): time and peak memory.

The analytic gradient keeps memory O(N²): a handful of N × N matrices, never N × N × D.
For scale, the same number of log-likelihood evaluations without gradients is timed in
the same process (what a gradient-free search would pay per step, before its extra
evaluations).

    python benchmarks/bench_learn_gp.py [N] [D]
"""

from __future__ import annotations

import resource
import sys
import time

import numpy as np

from rstar_exec.learn import GaussianProcessQ
from rstar_exec.learn.gp import log_marginal_likelihood


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    d = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    rng = np.random.default_rng(0)
    X = rng.normal(size=(n, d))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=n)
    t0 = time.perf_counter()
    gp = GaussianProcessQ(lengthscales=3.0, optimize=True, restarts=0).fit(X, y)
    t_fit = time.perf_counter() - t0
    theta = gp.theta_
    t0 = time.perf_counter()
    log_marginal_likelihood(theta, X, y)
    t_one = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"GP RQ-ARD hyperparameter fit, N = {n:,}, D = {d}, one L-BFGS-B start")
    print(
        f"  fit (optimise + factorise): {t_fit:6.1f} s, "
        f"{gp.optimisation_['evaluations']} evaluations"
    )
    print(f"  one likelihood + gradient : {t_one:6.2f} s  (fit = {t_fit / t_one:.0f} evaluations)")
    print(f"  peak resident memory      : {peak:6.0f} MiB")
    print(
        f"  length scales of the two relevant features: {gp.lengthscales_[:2].round(2)}"
        f", median of the rest {np.median(gp.lengthscales_[2:]):.1f}"
    )


if __name__ == "__main__":
    main()
