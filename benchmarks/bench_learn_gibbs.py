"""Seed 001's on-board decision: forest training, Gibbs reconstruction and the QPDF gate.

Synthetic terrain in the robot's DEM grid (20 x 18 cells of 10 cm: random planes, steps
and bumps, plus two proprioceptive features, pitch and roll, that follow the ground
under the wheels), with the front p % of the rows hidden. It measures, in one process:

- forest training: 24 trees per DEM cell on ``--train`` samples with synthetic
  occlusions, timed on ``--cells`` cells and scaled to the whole DEM;
- one reconstruction (burn-in 20, 50 samples): its time, the time of one draw, and its
  mean absolute error against the true heights next to the LSq plane's;
- one QPDF decision for 4 modes: the reconstruction plus 4 GP Q-functions (N = 2,000
  training points each, fixed hyperparameters) on the 50 samples, and the gate; then its
  two parts alone (median of 5): the reconstruction next to the previous one
  (``reconstruct.reference_gibbs``: a closure per forest, a dense CDF row per leaf, a
  level-wise start per cell), and the GP + gate next to the previous prediction (kept below as
  ``reference_predict``) at the process's default BLAS threads and at one; and the whole
  decision both ways (median of 5), with the ratio.

The forests are packed into a ``ForestBank`` once, untimed, as a model is loaded.

    python benchmarks/bench_learn_gibbs.py [--train N] [--cells K] [--occlusion P]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
from scipy.linalg import solve_triangular
from threadpoolctl import threadpool_limits

from rstar_exec.learn import GaussianProcessQ, rq_ard_kernel
from rstar_exec.learn.forest import ForestBank, fit_conditional
from rstar_exec.learn.gate import gate, qpdf_from_samples
from rstar_exec.learn.reconstruct import gibbs_reconstruct, lsq_plane_fill, reference_gibbs

ROWS, COLS, CELL = 18, 20, 0.1  # y by x, as the scanner's DEM
XS = 0.35 + CELL * (np.arange(COLS) + 0.5)
YS = -0.9 + CELL * (np.arange(ROWS) + 0.5)


def terrain(n: int, rng: np.random.Generator) -> np.ndarray:
    """Return ``n`` feature rows: the 360 DEM cells (row-major, x fastest), pitch, roll."""
    gx, gy = np.meshgrid(XS, YS)
    out = np.empty((n, ROWS * COLS + 2))
    for k in range(n):
        a, b = rng.normal(0, 0.08, 2)
        z = a * gx + b * gy
        if rng.random() < 0.6:  # a step across the track at a random distance
            z = z + rng.choice([-1, 1]) * rng.uniform(0.05, 0.3) * (gx > rng.uniform(0.4, 2.2))
        if rng.random() < 0.5:  # a bump
            cx, cy, r = rng.uniform(0.4, 2.3), rng.uniform(-0.8, 0.8), rng.uniform(0.1, 0.4)
            z = z + rng.uniform(0.05, 0.25) * np.exp(-((gx - cx) ** 2 + (gy - cy) ** 2) / r**2)
        z = z + rng.normal(0, 0.005, z.shape)
        out[k, :-2] = z.ravel()
        out[k, -2:] = np.degrees([np.arctan(a), np.arctan(b)]) + rng.normal(0, 0.3, 2)
    return out


def hide_front(X: np.ndarray, fraction: float) -> np.ndarray:
    """Hide the front ``fraction`` of the DEM columns (the farthest first), NaN."""
    out = X.copy()
    k = int(round(fraction * COLS))
    cols = np.arange(COLS - k, COLS)
    idx = (np.arange(ROWS)[:, None] * COLS + cols[None, :]).ravel()
    out[..., idx] = np.nan
    return out


def reference_predict(gp: GaussianProcessQ, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``GaussianProcessQ.predict(S, return_var=True)`` as it was before 2026-12-22."""
    Ks = rq_ard_kernel(S, gp.X_train_, gp.sigma_f_, gp.alpha_, gp.lengthscales_)
    V = solve_triangular(gp.L_, Ks.T, lower=True)
    return Ks @ gp.a_, np.maximum(gp.sigma_f_**2 - (V * V).sum(0), 0.0)


def resident_mib() -> float:
    """This process's resident memory now (Linux ``/proc/self/statm``), MiB."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def held_mib(bank: ForestBank) -> float:
    """What the bank's arrays and lists hold, MiB (an object shared by lists counted once)."""
    seen: set[int] = set()
    total = 0
    for v in vars(bank).values():
        for a in v.values() if isinstance(v, dict) else v if isinstance(v, tuple) else [v]:
            if isinstance(a, np.ndarray):
                total += a.nbytes
            elif isinstance(a, list):
                total += sys.getsizeof(a)
                for o in a:
                    if id(o) not in seen:
                        seen.add(id(o))
                        total += sys.getsizeof(o)
    return total / 2**20


def median_ms(f, repeats: int = 5) -> float:  # type: ignore[no-untyped-def]
    """The median wall time of ``f()`` in ms."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)


def main() -> None:
    """Run the three measurements and print them."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", type=int, default=4000, help="forest training samples")
    ap.add_argument("--cells", type=int, default=12, help="cells whose forest training is timed")
    ap.add_argument("--occlusion", type=float, default=0.5, help="front fraction hidden")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    X = terrain(args.train, rng)
    train = X.copy()
    for k in range(train.shape[0]):  # synthetic occlusions, as the seed adds them
        train[k] = hide_front(train[k], float(rng.choice([0.0, 0.25, 0.5, 0.75, 1.0])))
    truth = terrain(1, np.random.default_rng(99))[0]
    x = hide_front(truth, args.occlusion)
    missing = np.flatnonzero(np.isnan(x))
    timed = missing[: args.cells]
    t0 = time.perf_counter()
    models = {int(i): fit_conditional(train, int(i), max_depth=8, seed=int(i)) for i in timed}
    t_train = (time.perf_counter() - t0) / len(timed)
    for i in missing[args.cells :]:  # the rest untimed, with fewer samples
        models[int(i)] = fit_conditional(train[:1500], int(i), max_depth=8, seed=int(i))
    cells = ROWS * COLS
    print(f"DEM {ROWS} x {COLS}, {missing.size} of {cells} cells hidden ({args.occlusion:.0%})")
    print(
        f"  forest training (24 trees, {args.train:,} samples): {t_train:.2f} s per cell, "
        f"{t_train * cells / 60:.1f} min for all {cells} on one core (aim: 15 min on 2 cores)"
    )
    for m in models.values():
        _ = m.packed  # packing is part of loading a model, not of a decision
        _ = m.packed.bin_sampler()  # (the reference's closures too)
    rss0 = resident_mib()
    t0 = time.perf_counter()
    bank = ForestBank(models)
    t_bank = time.perf_counter() - t0
    print(
        f"  packing the {len(models)} forests into one bank (at load): {t_bank:.1f} s, "
        f"{resident_mib() - rss0:.0f} MiB more resident, {held_mib(bank):.0f} MiB held by "
        "the bank"
    )
    t0 = time.perf_counter()
    one = gibbs_reconstruct(x, bank, rng=np.random.default_rng(1))
    t_one = time.perf_counter() - t0
    err = float(np.abs(one.reconstruction[missing] - truth[missing]).mean())
    lsq = lsq_plane_fill(x[:-2].reshape(ROWS, COLS), XS, YS).ravel()
    err_lsq = float(np.abs(lsq[missing] - truth[missing]).mean())
    n_cond = missing.size * 70
    print(
        f"  Gibbs (20 + 50 sweeps)  : {t_one * 1e3:7.1f} ms, {t_one / n_cond * 1e6:.1f} us a draw; "
        f"error {err * 100:.1f} cm (LSq plane {err_lsq * 100:.1f} cm)"
    )
    gps = []
    Xg = terrain(2000, np.random.default_rng(7))
    for c in range(4):
        yq = np.tanh(1.0 - (c + 1) * np.abs(Xg[:, -2]) / 5.0)
        gps.append(GaussianProcessQ(lengthscales=3.0, sigma_n=0.1).fit(Xg, yq))

    def modes(one):  # type: ignore[no-untyped-def]
        def predict(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            both = [one(g, S) for g in gps]
            return np.column_stack([b[0] for b in both]), np.column_stack([b[1] for b in both])

        return predict

    predict = modes(lambda g, S: g.predict(S, return_var=True))
    previous = modes(reference_predict)

    t0 = time.perf_counter()
    res = gibbs_reconstruct(x, bank, rng=np.random.default_rng(2))
    decision = gate(qpdf_from_samples(predict, res.samples))
    t_dec = time.perf_counter() - t0
    print(
        f"  one QPDF decision, 4 modes: {t_dec * 1e3:7.1f} ms (aim: 100 ms); "
        f"chose {decision.mode}, P(Q>0) {np.round(decision.p_positive, 2).tolist()}"
    )
    old = reference_gibbs(x, models, rng=np.random.default_rng(2))
    t_gibbs = median_ms(lambda: gibbs_reconstruct(x, bank, rng=np.random.default_rng(2)))
    t_gibbs_ref = median_ms(lambda: reference_gibbs(x, models, rng=np.random.default_rng(2)))
    miss = tuple(int(i) for i in missing)

    def reference_start() -> list[int]:
        return [int(np.argmax(models[i].probability_missing(x))) for i in miss]

    t_start = median_ms(lambda: bank.start_bins(x, miss))
    t_start_ref = median_ms(reference_start)
    print(
        f"    the start alone (median of 5) {t_start:.1f} ms, the previous one "
        f"{t_start_ref:.1f} ms (ratio {t_start / t_start_ref:.2f}); the same bins: "
        f"{bank.start_bins(x, miss).tolist() == reference_start()}"
    )
    print(
        f"    reconstruction (median of 5) {t_gibbs:.1f} ms, the previous one "
        f"{t_gibbs_ref:.1f} ms (ratio {t_gibbs / t_gibbs_ref:.2f}); the same samples: "
        f"{np.array_equal(old.samples, res.samples)}"
    )
    t_gp = median_ms(lambda: gate(qpdf_from_samples(predict, res.samples)))
    t_ref = median_ms(lambda: gate(qpdf_from_samples(previous, res.samples)))
    with threadpool_limits(1):
        t_ref1 = median_ms(lambda: gate(qpdf_from_samples(previous, res.samples)))
    same = gate(qpdf_from_samples(previous, res.samples)).mode == decision.mode
    mu0, var0 = previous(res.samples)
    mu1, var1 = predict(res.samples)
    print(
        f"    its parts (median of 5): reconstruction {t_gibbs:.1f} ms; 4 GPs + gate "
        f"{t_gp:.1f} ms, the previous prediction {t_ref:.1f} ms (ratio {t_gp / t_ref:.2f}) "
        f"and {t_ref1:.1f} ms on one BLAS thread (ratio {t_gp / t_ref1:.2f}); same mode "
        f"{same}, means equal to {np.abs(mu0 - mu1).max():.0e}, variances to "
        f"{np.abs(var0 - var1).max():.0e}"
    )

    def whole(gibbs, predict_fn):  # type: ignore[no-untyped-def]
        return lambda: gate(qpdf_from_samples(predict_fn, gibbs().samples))

    t_new = median_ms(
        whole(lambda: gibbs_reconstruct(x, bank, rng=np.random.default_rng(2)), predict)
    )
    t_old = median_ms(
        whole(lambda: reference_gibbs(x, models, rng=np.random.default_rng(2)), previous)
    )
    print(
        f"  one QPDF decision (median of 5): {t_new:.1f} ms, the previous code {t_old:.1f} ms "
        f"(ratio {t_new / t_old:.2f}; aim: 100 ms)"
    )


if __name__ == "__main__":
    main()
