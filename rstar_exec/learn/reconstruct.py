"""Reconstruction of missing features: seed 001's Gibbs sampler and the LSq baseline.

**Gibbs** (seed 001 §III-C). Each missing feature starts at the argmax of its conditional
given the known features (the other missing ones descend both ways in the trees). Then
sweeps: for each missing feature in turn, draw from its conditional given the current
values of all others — a histogram bin, then a value uniform inside it. ``burn_in`` sweeps
are discarded, the next ``samples`` sweeps' states are kept; the reconstruction is the
mean of the samples ("mean of generated samples").

**LSq** (the seed's baseline): a least-squares plane ``z = a + b·x + c·y`` through the
visible DEM cells, evaluated at the missing ones; with fewer than 3 visible cells, the
plane of the wheel contacts (zero height).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rstar_exec.learn.forest import FeatureConditional


@dataclass(frozen=True)
class GibbsResult:
    """Samples of the full feature vector and their mean."""

    samples: np.ndarray  # (S, D), missing entries drawn, known entries as given
    reconstruction: np.ndarray  # (D,), the mean of the samples
    missing: tuple[int, ...]


def gibbs_reconstruct(
    x: Any,
    models: Mapping[int, FeatureConditional],
    *,
    burn_in: int = 20,
    samples: int = 50,
    rng: np.random.Generator,
) -> GibbsResult:
    """Sample the missing (NaN) entries of ``x`` from their joint by Gibbs sweeps.

    Args:
        x: one feature vector, NaN where missing.
        models: the conditional of every feature that may be missing.
        burn_in: sweeps discarded first (default 20).
        samples: sweeps kept after burn-in (default 50).
        rng: the random generator (handed in: the core owns no random state); every
            uniform the sweeps use is drawn from it up front, three per draw.

    Raises:
        ValueError: a missing entry without a conditional model, or bad counts.
    """
    if burn_in < 0 or samples < 1:
        raise ValueError("burn_in must be >= 0 and samples >= 1")
    state = np.asarray(x, dtype=float).reshape(-1).copy()
    missing = tuple(int(i) for i in np.flatnonzero(np.isnan(state)))
    absent = [i for i in missing if i not in models]
    if absent:
        raise ValueError(f"no conditional model for missing feature(s) {absent[:10]}")
    if not missing:
        return GibbsResult(state[None, :].copy(), state.copy(), ())
    start = state.copy()  # every missing one NaN: both-ways in the trees
    for i in missing:
        m = models[i]
        state[i] = m.centres[int(np.argmax(m.probability_missing(start)))]
    row = state.tolist()  # scalar Python from here: one draw at a time (forest.py)
    uniforms = rng.random((burn_in + samples, len(missing), 3)).tolist()
    order = [(i, models[i].sampler()) for i in missing]
    kept = []
    for sweep, us in enumerate(uniforms):
        for (i, draw), u in zip(order, us, strict=True):
            row[i] = draw(row, u)
        if sweep >= burn_in:
            kept.append(list(row))
    out = np.array(kept)
    return GibbsResult(out, out.mean(axis=0), missing)


def lsq_plane_fill(dem: Any, xs: Any, ys: Any) -> np.ndarray:
    """Fill the NaN cells of a DEM with the least-squares plane through the visible ones.

    Args:
        dem: heights ``(rows, cols)``, NaN where missing.
        xs: the x coordinate of each column (forward, m).
        ys: the y coordinate of each row (left, m).

    Returns:
        A copy of ``dem`` with every NaN replaced (zeros if fewer than 3 cells are visible).
    """
    Z = np.asarray(dem, dtype=float)
    gx, gy = np.meshgrid(np.asarray(xs, float), np.asarray(ys, float))
    seen = ~np.isnan(Z)
    out = Z.copy()
    if seen.sum() < 3:
        out[~seen] = 0.0
        return out
    A = np.column_stack([np.ones(seen.sum()), gx[seen], gy[seen]])
    coef = np.linalg.lstsq(A, Z[seen], rcond=None)[0]
    out[~seen] = coef[0] + coef[1] * gx[~seen] + coef[2] * gy[~seen]
    return out
