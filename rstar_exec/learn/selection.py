"""Forward stage-wise feature selection (seed 000 Alg. 2), validated on whole episodes.

The printed Alg. 2 is garbled at line 3; this is the reading the project builds to:

1. Residuals start at ``Δy = y``: the Monte-Carlo discounted returns of the expert
   episodes (:func:`discounted_returns`), so selection needs no Q-function yet.
2. At each stage, for every feature ``k`` not yet chosen (constant features never are),
   fit its one-feature piecewise-constant function to the current residuals, separately
   per mode (the minimum-norm fit of one feature is the mean residual of each bin; an
   empty bin gets 0), and take its training residual error summed over the modes.
3. Choose the ``k`` with the smallest error (ties: the lowest index), subtract its fit
   from the residuals, and measure the model built so far on a validation set of whole
   held-out episodes (20 % by default).
4. Stop when the validation error no longer decreases, keeping the set with the lowest
   validation error, or at ``max_features``.

Errors are reported as mean squared errors (the argmin is that of the sums).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from rstar_exec.learn.pwc import Binning


@dataclass(frozen=True, slots=True)
class Stage:
    """One stage of the selection: the feature it chose and the errors after it."""

    feature: int
    name: str
    train_mse: float
    validation_mse: float


@dataclass(frozen=True, slots=True)
class FeatureSelection:
    """The outcome of :func:`select_features`.

    Attributes:
        selected: the chosen feature columns, in the order they were chosen.
        names: their names.
        stages: every stage run, including the last one that did not improve validation.
        baseline_validation_mse: the validation error of the empty model (predicting 0).
        stopped: why it stopped: ``validation`` (no longer decreasing), ``max_features``,
            or ``pool`` (no candidate left).
        validation_episodes: the held-out episode ids.
    """

    selected: tuple[int, ...]
    names: tuple[str, ...]
    stages: tuple[Stage, ...]
    baseline_validation_mse: float
    stopped: Literal["validation", "max_features", "pool"]
    validation_episodes: tuple[int, ...]


def discounted_returns(R: Any, episodes: Any, gamma: float, done: Any = None) -> np.ndarray:
    """Return each sample's discounted return ``G_i = r_i + γ G_{i+1}`` within its episode.

    Samples of one episode must be contiguous and in time order; the return restarts at
    every change of episode id and after every ``done``.
    """
    r = np.asarray(R, dtype=float).reshape(-1)
    ep = np.asarray(episodes).reshape(-1)
    d = np.zeros(r.size, bool) if done is None else np.asarray(done, bool).reshape(-1)
    if not (ep.size == r.size == d.size):
        raise ValueError("R, episodes and done must hold one value per sample")
    out = np.empty_like(r)
    acc = 0.0
    for i in range(r.size - 1, -1, -1):
        last = i == r.size - 1 or ep[i + 1] != ep[i] or d[i]
        acc = r[i] + (0.0 if last else gamma * acc)
        out[i] = acc
    return out


def _split(episodes: np.ndarray, fraction: float, seed: int) -> tuple[np.ndarray, tuple[int, ...]]:
    ids = np.unique(episodes)
    if ids.size < 2:
        raise ValueError("feature selection needs at least 2 episodes (one held out)")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"validation_fraction must be in (0, 1), got {fraction!r}")
    n_val = min(max(1, round(fraction * ids.size)), ids.size - 1)
    held = np.sort(np.random.default_rng(seed).permutation(ids)[:n_val])
    return np.isin(episodes, held), tuple(int(v) for v in held)


def select_features(
    S: Any,
    C: Any,
    y: Any,
    episodes: Any,
    n_modes: int,
    *,
    bins: int = 10,
    max_features: int | None = None,
    validation_fraction: float = 0.2,
    seed: int = 0,
    names: Sequence[str] | None = None,
) -> FeatureSelection:
    """Select features by seed 000 Alg. 2 (forward stage-wise), see the module docstring.

    Args:
        S: the feature pool, ``(N, M)``.
        C: the mode of each sample, integers ``0..n_modes−1``.
        y: the targets (the expert episodes' discounted returns).
        episodes: the episode id of each sample (validation holds out whole episodes).
        n_modes: the number of modes.
        bins: ``U``, the bins per feature.
        max_features: stop after this many features (None: the pool's size).
        validation_fraction: the share of episodes held out.
        seed: chooses the held-out episodes.
        names: the feature names (default ``f0, f1, …``).

    Raises:
        ValueError: inconsistent shapes, non-finite values, too few episodes.
    """
    X = np.asarray(S, dtype=float)
    if X.ndim != 2 or not np.isfinite(X).all():
        raise ValueError("S must be a finite 2-D array (samples × features)")
    n, m = X.shape
    c = np.asarray(C).reshape(-1).astype(np.intp)
    t = np.asarray(y, dtype=float).reshape(-1)
    ep = np.asarray(episodes).reshape(-1)
    if not (c.size == t.size == ep.size == n) or not np.isfinite(t).all():
        raise ValueError("C, y and episodes must hold one finite value per sample")
    if n and (c.min() < 0 or c.max() >= n_modes):
        raise ValueError(f"C must hold modes in 0..{n_modes - 1}")
    label = list(names) if names is not None else [f"f{k}" for k in range(m)]
    if len(label) != m:
        raise ValueError(f"{len(label)} names for {m} features")
    val, held = _split(ep, validation_fraction, seed)
    tr = ~val
    Xt, Xv, ct, cv, r, tv = X[tr], X[val], c[tr], c[val], t[tr].copy(), t[val]
    binning = Binning.from_training(Xt, bins, warn=False)
    pool = [int(k) for k in binning.keep]  # constant features are never candidates
    kept_pos = {k: j for j, k in enumerate(pool)}
    it, iv = binning.index(Xt), binning.index(Xv)
    cells_t = ct[:, None] * bins + it  # (mode, bin) cell of each sample and feature
    cells_v = cv[:, None] * bins + iv
    n_cells = n_modes * bins
    limit = len(pool) if max_features is None else min(max_features, len(pool))
    chosen: list[int] = []
    stages: list[Stage] = []
    val_pred = np.zeros(tv.size)
    base = float(np.mean(tv**2)) if tv.size else 0.0
    best, best_len = base, 0
    stopped: Literal["validation", "max_features", "pool"] = "pool"
    while len(chosen) < limit:
        best_k, best_err, best_table = -1, np.inf, np.zeros(0)
        for k in pool:
            if k in chosen:
                continue
            cell = cells_t[:, kept_pos[k]]
            sums = np.bincount(cell, weights=r, minlength=n_cells)
            counts = np.bincount(cell, minlength=n_cells)
            table = np.divide(sums, counts, out=np.zeros(n_cells), where=counts > 0)
            err = float(np.sum((r - table[cell]) ** 2))
            if err < best_err:
                best_k, best_err, best_table = k, err, table
        j = kept_pos[best_k]
        r -= best_table[cells_t[:, j]]
        val_pred += best_table[cells_v[:, j]]
        v_mse = float(np.mean((tv - val_pred) ** 2)) if tv.size else 0.0
        chosen.append(best_k)
        stages.append(Stage(best_k, label[best_k], best_err / max(r.size, 1), v_mse))
        if v_mse >= best:
            stopped = "validation"
            break
        best, best_len = v_mse, len(chosen)
    else:
        stopped = "max_features" if limit < len(pool) else "pool"
    sel = tuple(chosen[:best_len])
    return FeatureSelection(sel, tuple(label[k] for k in sel), tuple(stages), base, stopped, held)
