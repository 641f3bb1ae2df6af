"""Batched replica-steps per second (one core) against the scalar loop on the same streams.

For each policy: N replicas advance T steps on one cost stream (N × T, 5 % dropouts for
the ``+dropout`` rows); the scalar loop runs the first ``N_SCALAR`` replicas of the same
stream through the scalar policy. The figure is the ratio batched / scalar (and the
absolute batched rate; aim >= 1e7 replica-steps/s for R*).
Run: ``python benchmarks/bench_policy_batched.py`` (~30 s).
"""

from __future__ import annotations

import time

import numpy as np

from rstar_exec.policy import make_policy
from rstar_exec.policy.batched import make_batched_policy

BOUNDS = {"DRIVE": 12.0, "INCHWORM": 45.0, "SCULL": 70.0, "WALK": 140.0}
PARAMS = {"alpha": 0.1, "delta": 3.0, "lam": 5.0, "rho": 0.05, "epsilon": 0.1}
TAKES = {
    "rstar": ("alpha", "delta", "lam", "rho"),
    "epsilon-rstar": ("alpha", "delta", "lam", "rho", "epsilon"),
    "mab": ("epsilon",),
    "mab-nonstationary": ("epsilon", "alpha"),
}
N_SCALAR = 200


def stream(n: int, steps: int, seed: int) -> np.ndarray:
    g = np.random.default_rng(seed)
    nominal = g.choice([12.0, 12.0, 12.0, 45.0, 70.0, 140.0, 300.0], size=(steps, n))
    return np.abs(nominal + g.normal(0.0, 3.0, size=(steps, n)))


def batched_rate(name: str, n: int, costs: np.ndarray, valid: np.ndarray | None) -> float:
    params = {k: PARAMS[k] for k in TAKES[name]}
    batch = make_batched_policy(
        name,
        n,
        lower_bounds=BOUNDS,
        reference="DRIVE",
        params=params,
        rngs=[np.random.default_rng(k) for k in range(n)],
    )
    batch.update(costs[0], None if valid is None else valid[0])  # first fill of the buffers
    t0 = time.perf_counter()
    for t in range(1, costs.shape[0]):
        batch.update(costs[t], None if valid is None else valid[t])
    return n * (costs.shape[0] - 1) / (time.perf_counter() - t0)


def scalar_rate(name: str, costs: np.ndarray, valid: np.ndarray | None) -> float:
    params = {k: PARAMS[k] for k in TAKES[name]}
    cols = costs[:, :N_SCALAR].T.tolist()
    oks = None if valid is None else valid[:, :N_SCALAR].T.tolist()
    t0 = time.perf_counter()
    done = 0
    for k in range(N_SCALAR):
        p = make_policy(
            name,
            lower_bounds=BOUNDS,
            reference="DRIVE",
            params=params,
            rng=np.random.default_rng(k),
        )
        row = cols[k]
        if oks is None:
            for c in row:
                p.update(c)
            done += len(row)
        else:
            for c, ok in zip(row, oks[k], strict=True):
                if ok:
                    p.update(c)
            done += len(row)
    return done / (time.perf_counter() - t0)


def main() -> None:
    print(f"{'policy':<26} {'N':>7} {'batched steps/s':>16} {'scalar steps/s':>15} {'ratio':>7}")
    for name in ("rstar", "epsilon-rstar", "mab", "mab-nonstationary"):
        for n, steps, dropout in ((10_000, 300, False), (100_000, 60, False), (100_000, 60, True)):
            costs = stream(n, steps, seed=n)
            valid = None
            if dropout:
                valid = np.random.default_rng(1).random((steps, n)) > 0.05
            fast = batched_rate(name, n, costs, valid)
            slow = scalar_rate(name, costs, valid)
            label = name + ("+dropout" if dropout else "")
            print(f"{label:<26} {n:>7} {fast:>16.3e} {slow:>15.3e} {fast / slow:>7.1f}")


if __name__ == "__main__":
    main()
