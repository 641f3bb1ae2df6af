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

from bisect import bisect_right
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rstar_exec.learn.forest import FeatureConditional, ForestBank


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
        models: the conditional of every feature that may be missing: a
            :class:`~rstar_exec.learn.forest.ForestBank`, or any mapping (packed into a
            bank on first use and kept, :func:`bank_of`).
        burn_in: sweeps discarded first (default 20).
        samples: sweeps kept after burn-in (default 50).
        rng: the random generator (handed in: the core owns no random state); every
            uniform the sweeps use is drawn from it up front, three per draw (the tree,
            the bin, the place in the bin), in the order of the draws.

    The sweeps run in scalar Python over the bank's flat lists: each draw descends one
    tree (picked by its first uniform; the forest's conditional is the uniform mixture of
    its trees) and bisects that leaf's sparse CDF. Same seed, same samples, bit for bit,
    as the per-forest closures this replaced (``tests/test_learn_gibbs_bank.py``).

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
    bank = bank_of(models)
    n_sweeps, n_miss = burn_in + samples, len(missing)
    u = rng.random((n_sweeps, n_miss, 3))  # the same stream, the same order as ever
    # the start: each missing cell's conditional argmax, the others both ways (NaN)
    for i, b in zip(missing, bank.start_bins(state, missing).tolist(), strict=True):
        state[i] = bank[i].centres[b]
    # each draw's tree, picked by its first uniform, as the root of that tree's nodes
    roots = np.zeros((n_miss, max(r.size for r in bank.roots.values()) + 1), dtype=np.intp)
    n_trees = np.empty(n_miss)
    for k, i in enumerate(missing):
        r = bank.root_code[i]
        roots[k, : r.size], roots[k, r.size :], n_trees[k] = r, r[-1], r.size
    pick = (u[:, :, 0] * n_trees).astype(np.intp)  # int(u·T); u·T = T by rounding: the last
    start_nodes = roots[np.arange(n_miss), pick].tolist()
    u_bin, u_in = u[:, :, 1].tolist(), u[:, :, 2].tolist()
    feature, threshold, left, right, cum, span_end, low, width = bank.lists
    row = state.tolist()  # scalar Python from here: one draw at a time (forest.py)
    kept = []
    for sweep in range(n_sweeps):
        for i, node, ub, ui in zip(
            missing, start_nodes[sweep], u_bin[sweep], u_in[sweep], strict=True
        ):
            while node >= 0:  # a leaf is coded ~(its CDF span's start) (ForestBank)
                node = right[node] if row[feature[node]] > threshold[node] else left[node]
            k = ~node
            if cum[k] <= ub:  # not the first non-empty bin: search the rest of the span
                end = span_end[k]
                if end < 0:  # a leaf no training sample reached: the forest's mean
                    row[i] = _empty_leaf_draw(bank[i], row, ub, ui)
                    continue
                k = bisect_right(cum, ub, k + 1, end)
            row[i] = low[k] + width[k] * ui
        if sweep >= burn_in:
            kept.append(list(row))
    out = np.array(kept)
    return GibbsResult(out, out.mean(axis=0), missing)


def reference_gibbs(
    x: Any,
    models: Mapping[int, FeatureConditional],
    *,
    burn_in: int = 20,
    samples: int = 50,
    rng: np.random.Generator,
) -> GibbsResult:
    """:func:`gibbs_reconstruct` the plain way: the oracle and the baseline of the fast one.

    The sampler as it was before the ForestBank (2026-12-22): each missing feature starts
    at the argmax of its own forest's ``probability_missing``, then each draw calls that
    forest's ``FeatureConditional.sampler`` closure (a fixed-depth descent, a dense CDF
    row per leaf). The same draw order and the same three uniforms per draw, so from the
    same ``rng`` it gives the same samples as :func:`gibbs_reconstruct`, bit for bit
    (``tests/test_learn_gibbs_bank.py``); ``benchmarks/bench_learn_gibbs.py`` times the
    two against each other. Several times slower: not for flight.
    """
    state = np.asarray(x, dtype=float).reshape(-1).copy()
    missing = tuple(int(i) for i in np.flatnonzero(np.isnan(state)))
    if not missing:
        return GibbsResult(state[None, :].copy(), state.copy(), ())
    start = state.copy()
    for i in missing:
        m = models[i]
        state[i] = m.centres[int(np.argmax(m.probability_missing(start)))]
    row = state.tolist()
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


_BANKS: list[tuple[Mapping[int, FeatureConditional], tuple[Any, ...], ForestBank]] = []
_KEEP = 2


def bank_of(models: Mapping[int, FeatureConditional]) -> ForestBank:
    """Return ``models`` as a :class:`~rstar_exec.learn.forest.ForestBank`.

    A bank is returned as it is. Another mapping is packed (seconds for 360 forests) and
    the bank kept for the next call with the same mapping holding the same models (by
    identity, checked on every call: a mapping changed in place is packed again). The
    last :data:`_KEEP` are kept, with references to their mappings and models.
    """
    if isinstance(models, ForestBank):
        return models
    items = tuple(models.items())
    for k, (m, held, bank) in enumerate(_BANKS):
        if m is models and len(held) == len(items):
            if all(a[0] == b[0] and a[1] is b[1] for a, b in zip(held, items, strict=True)):
                _BANKS.insert(0, _BANKS.pop(k))
                return bank
    bank = ForestBank(models)
    _BANKS.insert(0, (models, items, bank))
    del _BANKS[_KEEP:]
    return bank


def _empty_leaf_draw(model: FeatureConditional, row: list[float], u_bin: float, u: float) -> float:
    """The value :meth:`FeatureConditional.sampler` draws when its tree's leaf is empty."""
    p = model.packed.conditional_rows(np.asarray(row, dtype=float)[None, :])[0]
    total = float(p.sum())
    top = p.size - 1
    c = np.cumsum(p / total) if total > 0 else np.arange(1, top + 2) / (top + 1)
    b = int(min(bisect_right(c, u_bin), top))
    lo = float(model.edges[b])
    return lo + (float(model.edges[b + 1]) - lo) * u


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
