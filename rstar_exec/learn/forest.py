"""Conditional models of missing-able features by regression forests (seed 001 §III-C).

For every feature ``i`` that can be missing (a DEM cell), ``p(x_i | x_J)`` with ``J`` all
other features is a forest of binary regression trees. Splits follow the seed's greedy
rule ``argmin_(j,s) |R1|·var(x_i, R1) + |R2|·var(x_i, R2)`` — scikit-learn's
``DecisionTreeRegressor`` with the squared error criterion is exactly that rule, so the
trees are grown with it and read back through ``tree_``.

What scikit-learn does *not* do is the seed's rule for unknown values: "if the value of
the splitting feature is unknown, the sample descends into both sub-trees" (scikit-learn
sends a NaN to one learned side). So after growing, the leaves are filled here: every
training sample is routed through the tree with that both-ways rule and adds to the
histogram of every leaf it reaches (a fixed grid of ``bins`` over the feature's training
range) — with weight ``1/k`` in each of the ``k`` leaves it reaches, our choice where the
seed is silent, so that occluded samples do not swamp the leaves. At prediction, a
sample's conditional is the mean of the histograms of the leaves it reaches in a tree,
averaged over the trees.
"""

from __future__ import annotations

import array
import bisect
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from scipy.sparse import csr_matrix


@dataclass(frozen=True)
class FlatTree:
    """One tree as arrays: the split column (absolute, −1 at a leaf), threshold, children."""

    feature: np.ndarray
    threshold: np.ndarray
    left: np.ndarray
    right: np.ndarray
    hist: np.ndarray  # (n_nodes, bins), rows of leaves normalised to sum 1, others 0

    def reach(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return every (row, leaf) pair a row reaches, NaN splits descending both ways."""
        rows_out: list[np.ndarray] = []
        leaves_out: list[np.ndarray] = []
        stack = [(0, np.arange(X.shape[0]))]
        while stack:
            node, rows = stack.pop()
            if rows.size == 0:
                continue
            f = self.feature[node]
            if f < 0:
                rows_out.append(rows)
                leaves_out.append(np.full(rows.size, node))
                continue
            v = X[rows, f]
            unknown = np.isnan(v)
            stack.append((int(self.right[node]), rows[(v > self.threshold[node]) | unknown]))
            stack.append((int(self.left[node]), rows[(v <= self.threshold[node]) | unknown]))
        if not rows_out:
            return np.zeros(0, np.intp), np.zeros(0, np.intp)
        return np.concatenate(rows_out), np.concatenate(leaves_out)

    def conditional(self, X: np.ndarray) -> np.ndarray:
        """Return each row's mean leaf histogram over the leaves it reaches, ``(N, bins)``."""
        rows, leaves = self.reach(X)
        out = np.zeros((X.shape[0], self.hist.shape[1]))
        np.add.at(out, rows, self.hist[leaves])
        counts = np.bincount(rows, minlength=X.shape[0])
        return out / np.maximum(counts, 1)[:, None]


def _flatten(sk_tree: Any, columns: np.ndarray, bins: int) -> FlatTree:
    t = sk_tree.tree_
    leaf = t.children_left < 0
    feature = np.where(leaf, -1, columns[np.maximum(t.feature, 0)])
    return FlatTree(
        feature.astype(np.intp),
        t.threshold.astype(float),
        t.children_left.astype(np.intp),
        t.children_right.astype(np.intp),
        np.zeros((t.node_count, bins)),
    )


@dataclass(frozen=True)
class PackedForest:
    """All trees of a forest in padded ``(T, max_nodes)`` arrays, for a vectorised descent.

    A leaf (and a padding node) is its own child on both sides, splitting column 0 at
    +inf: every descent then takes ``depth`` identical steps with no leaf test, four
    array operations a level, for one row or many at once (the Gibbs chains).
    """

    feature: np.ndarray  # (T, nodes) split column, 0 at a leaf
    threshold: np.ndarray  # (T, nodes), +inf at a leaf
    children: np.ndarray  # (T, nodes, 2): left, right; a leaf's both itself
    hist: np.ndarray  # (T, max_nodes, bins)
    depth: int

    @classmethod
    def pack(cls, trees: tuple[FlatTree, ...]) -> PackedForest:
        """Stack the trees; padding nodes are leaves with an empty histogram."""
        n = max(t.feature.size for t in trees)
        bins = trees[0].hist.shape[1]
        feature = np.zeros((len(trees), n), dtype=np.intp)
        threshold = np.full((len(trees), n), np.inf)
        children = np.empty((len(trees), n, 2), dtype=np.intp)
        children[:] = np.arange(n)[None, :, None]
        hist = np.zeros((len(trees), n, bins))
        for k, t in enumerate(trees):
            inner = np.flatnonzero(t.feature >= 0)
            feature[k, inner] = t.feature[inner]
            threshold[k, inner] = t.threshold[inner]
            children[k, inner, 0] = t.left[inner]
            children[k, inner, 1] = t.right[inner]
            hist[k, : t.hist.shape[0]] = t.hist
        depth = max(_depth(t) for t in trees)
        return cls(feature, threshold, children, hist, depth)

    def draw_bin(self, x: Sequence[float], u_tree: float, u_bin: float) -> int:
        """Draw one histogram bin of the conditional given the fully known row ``x``.

        The conditional is the mean of the trees' leaf histograms, a uniform mixture over
        the trees: a draw is exact by picking one tree (``u_tree``), descending only it,
        and drawing a bin from its leaf's CDF (``u_bin``), one descent instead of ``T``.
        A leaf no training sample reached is drawn from the normalised mean of all trees
        instead, as :meth:`conditional_rows` gives it (uniform if every leaf is empty).

        Args:
            x: the row (a list is fastest), no value missing.
            u_tree: a uniform in [0, 1) that picks the tree.
            u_bin: a uniform in [0, 1) that picks the bin.
        """
        return self.bin_sampler()(x, u_tree, u_bin)

    def bin_sampler(self) -> Callable[[Sequence[float], float, float], int]:
        """Return :meth:`draw_bin` as a closure over flat arrays (built once, then kept).

        Scalar Python on ``array.array``: a Gibbs sweep draws one value at a time, and for
        one row a numpy call costs more than the whole descent (docs/learning.md).
        """
        cached = self.__dict__.get("_sampler")
        if cached is not None:
            return cast(Callable[[Sequence[float], float, float], int], cached)
        n_trees, nodes = self.feature.shape
        hist = self.hist.reshape(-1, self.hist.shape[2])
        feature = array.array("q", self.feature.ravel().tolist())
        threshold = array.array("d", self.threshold.ravel().tolist())
        children = array.array("q", self.children.reshape(-1).tolist())
        mass = array.array("d", hist.sum(axis=1).tolist())
        cdf = np.cumsum(hist, axis=1)
        depth, last, right = range(self.depth), n_trees - 1, bisect.bisect_right
        top = cdf.shape[1] - 1

        def draw(x: Sequence[float], u_tree: float, u_bin: float) -> int:
            base = min(int(u_tree * n_trees), last) * nodes
            node = 0
            for _ in depth:
                at = base + node
                node = children[2 * at + (x[feature[at]] > threshold[at])]
            leaf = base + node
            if mass[leaf] > 0.0:
                return int(min(right(cdf[leaf], u_bin), top))
            p = self.conditional_rows(np.asarray(x, dtype=float)[None, :])[0]
            total = float(p.sum())
            c = np.cumsum(p / total) if total > 0 else np.arange(1, top + 2) / (top + 1)
            return int(min(right(c, u_bin), top))

        object.__setattr__(self, "_sampler", draw)
        return draw

    def conditional_missing(self, x: np.ndarray) -> np.ndarray:
        """Mean leaf histogram for one row with missing (NaN) values: both ways at those.

        The same as :meth:`FlatTree.conditional` averaged over the trees, computed level
        by level over every node of every tree at once: each node's routing is fixed by
        the row, so the set of reached nodes grows by two array scatters a level (the
        Gibbs start, where most of the row may be missing).
        """
        n_trees, n = self.feature.shape
        xv = x[self.feature]
        unknown = np.isnan(xv)
        inner = self.children[:, :, 0] != np.arange(n)[None, :]
        go_left = inner & (unknown | (xv <= self.threshold))
        go_right = inner & (unknown | (xv > self.threshold))
        frontier = np.zeros((n_trees, n), dtype=bool)
        frontier[:, 0] = True
        leaves = np.zeros_like(frontier)
        for _ in range(self.depth + 1):
            leaves |= frontier & ~inner
            nxt = np.zeros_like(frontier)
            for side, go in ((0, go_left), (1, go_right)):
                t, k = np.nonzero(frontier & go)
                nxt[t, self.children[t, k, side]] = True
            frontier = nxt
            if not frontier.any():
                break
        per_tree = np.einsum("tn,tnb->tb", leaves.astype(float), self.hist)
        return np.asarray((per_tree / leaves.sum(axis=1)[:, None]).mean(axis=0))

    def conditional(self, x: np.ndarray) -> np.ndarray:
        """Mean leaf histogram over the trees for one fully known row ``x`` (no NaN)."""
        return np.asarray(self.conditional_rows(x[None, :])[0])

    def conditional_rows(self, X: np.ndarray) -> np.ndarray:
        """Mean leaf histogram over the trees for each fully known row of ``X`` (R, bins)."""
        t = np.arange(self.feature.shape[0])[None, :]
        r = np.arange(X.shape[0])[:, None]
        node = np.zeros((X.shape[0], t.size), dtype=np.intp)
        for _ in range(self.depth):
            right = X[r, self.feature[t, node]] > self.threshold[t, node]
            node = self.children[t, node, right.view(np.int8)]
        return np.asarray(self.hist[t, node].mean(axis=1))


def _depth(tree: FlatTree) -> int:
    depth, frontier = 0, [0]
    while frontier:
        nxt = [c for n in frontier if tree.feature[n] >= 0 for c in (tree.left[n], tree.right[n])]
        if not nxt:
            break
        depth, frontier = depth + 1, [int(c) for c in nxt]
    return depth


@dataclass(frozen=True)
class FeatureConditional:
    """``p(x_i | x_J)`` for one feature: its trees and the histogram grid of ``x_i``."""

    feature: int
    edges: np.ndarray  # (bins + 1,) over the training range of x_i
    trees: tuple[FlatTree, ...]

    @property
    def packed(self) -> PackedForest:
        """The trees packed for the fast descent (built on first use, then kept)."""
        cached = self.__dict__.get("_packed")
        if cached is None:
            cached = PackedForest.pack(self.trees)
            object.__setattr__(self, "_packed", cached)
        return cached

    def probability_known(self, x: np.ndarray) -> np.ndarray:
        """The conditional histogram for one row with no missing value (the Gibbs sweep)."""
        return np.asarray(self.probability_known_rows(x[None, :])[0])

    def probability_missing(self, x: np.ndarray) -> np.ndarray:
        """The conditional histogram (sums 1) for one row with NaN where values are missing."""
        p = self.packed.conditional_missing(np.asarray(x, dtype=float))
        total = p.sum()
        return np.asarray(p / total) if total > 0 else np.full(self.bins, 1.0 / self.bins)

    def probability_known_rows(self, X: np.ndarray) -> np.ndarray:
        """The conditional histograms, rows sum 1, for rows with no missing value (R, bins)."""
        p = self.packed.conditional_rows(X)
        total = p.sum(axis=1, keepdims=True)
        return np.asarray(np.where(total > 0, p / np.where(total > 0, total, 1), 1.0 / self.bins))

    def sampler(self) -> Callable[[Sequence[float], Sequence[float]], float]:
        """Return a draw of ``x_i`` given a fully known row: a bin, then uniform inside it.

        The closure takes the row (no value missing; a list is fastest) and three
        uniforms in [0, 1): the tree, the bin, the place inside the bin.
        """
        draw_bin = self.packed.bin_sampler()
        edges = [float(e) for e in self.edges]

        def draw(x: Sequence[float], u: Sequence[float]) -> float:
            b = draw_bin(x, u[0], u[1])
            lo = edges[b]
            return lo + (edges[b + 1] - lo) * u[2]

        return draw

    @property
    def bins(self) -> int:
        """The number of histogram bins."""
        return int(self.edges.size - 1)

    @property
    def centres(self) -> np.ndarray:
        """The centre of every bin."""
        return np.asarray(0.5 * (self.edges[1:] + self.edges[:-1]))

    def probabilities(self, X: Any) -> np.ndarray:
        """Return the conditional histogram of ``x_i`` for every row, ``(N, bins)``, rows sum 1."""
        Xa = np.atleast_2d(np.asarray(X, dtype=float))
        p = np.mean([t.conditional(Xa) for t in self.trees], axis=0)
        total = p.sum(axis=1, keepdims=True)
        return np.asarray(np.where(total > 0, p / np.where(total > 0, total, 1), 1.0 / self.bins))


def fit_conditional(
    X: np.ndarray,
    feature: int,
    *,
    n_trees: int = 24,
    bins: int = 32,
    max_depth: int = 10,
    min_samples_leaf: int = 20,
    max_samples: int | None = 20_000,
    max_features: float | str | None = "sqrt",
    seed: int = 0,
) -> FeatureConditional:
    """Grow the forest of ``p(x_feature | all other columns)`` on rows where it is known.

    Args:
        X: training samples, ``(N, D)``, NaN where a value is missing (synthetic
            occlusions included, so the trees learn to route around them).
        feature: the column ``i`` to model.
        n_trees: trees per forest (the seed: 24).
        bins: histogram bins over the training range of ``x_i``.
        max_depth: the trees' depth limit.
        min_samples_leaf: the least samples in a leaf.
        max_samples: each tree's bootstrap sample size (None: N).
        max_features: columns tried per split (scikit-learn's meaning).
        seed: seeds the bootstrap and the trees.

    Raises:
        ValueError: no row where the feature is known, or a constant feature.
    """
    from sklearn.tree import DecisionTreeRegressor  # heavy: only when a forest is grown

    Xa = np.asarray(X, dtype=float)
    known = ~np.isnan(Xa[:, feature])
    if not known.any():
        raise ValueError(f"feature {feature} is never known in the training data")
    target = Xa[known, feature]
    low, high = float(target.min()), float(target.max())
    if high <= low:
        high = low + 1e-9  # a constant feature: one populated bin is still a distribution
    edges = np.linspace(low, high, bins + 1)
    columns = np.array([j for j in range(Xa.shape[1]) if j != feature], dtype=np.intp)
    inputs = Xa[known][:, columns]
    rng = np.random.default_rng(seed)
    n = inputs.shape[0]
    size = n if max_samples is None else min(n, max_samples)
    cell = np.clip(np.searchsorted(edges, target, side="right") - 1, 0, bins - 1)
    trees = []
    for k in range(n_trees):
        idx = rng.integers(0, n, size=size)
        sk = DecisionTreeRegressor(
            max_depth=max_depth,
            min_samples_leaf=min_samples_leaf,
            max_features=max_features,
            random_state=int(rng.integers(0, 2**31 - 1)) + k,
        ).fit(inputs[idx], target[idx])
        flat = _flatten(sk, columns, bins)
        rows, leaves = flat.reach(Xa[known][idx])  # both-ways: every leaf each sample reaches
        # A sample reaching k leaves adds 1/k to each (total weight 1 per tree, as C4.5
        # splits an unknown case across branches); with weight 1 in every leaf, the
        # occluded samples would swamp each leaf's histogram.
        k_reached = np.bincount(rows, minlength=size)
        np.add.at(flat.hist, (leaves, cell[idx][rows]), 1.0 / k_reached[rows])
        sums = flat.hist.sum(axis=1, keepdims=True)
        np.divide(flat.hist, sums, out=flat.hist, where=sums > 0)
        trees.append(flat)
    return FeatureConditional(feature, edges, tuple(trees))


class ForestBank(Mapping[int, FeatureConditional]):
    """Every forest of a model map in one set of flat node arrays: the Gibbs sampler's form.

    A mapping like the one it is built from (cell → :class:`FeatureConditional`), so it
    stands wherever that map does. Build it once when the models are loaded and hand it to
    :func:`~rstar_exec.learn.reconstruct.gibbs_reconstruct` (which packs any other mapping
    on first use and keeps it, ``reconstruct.bank_of``); packing takes ~4 ms a forest of 24
    trees, and the bank ~0.6 MB a forest (docs/learning.md).

    The nodes of all trees of all forests are numbered depth first (a node, its left
    subtree, its right subtree), so a subtree is the node range ``[n, end[n])``. The sweep
    reads Python lists (:attr:`lists`): a leaf child is coded as the bitwise complement of
    the start of its CDF's span, so a descent is ``while node >= 0`` and stops at the
    leaf. A leaf's CDF is sparse, the cumulative sums at its non-empty bins only, each
    with its bin's low edge and width: ``bisect_right`` on them picks the same bin as on
    the full CDF, because an empty bin repeats its predecessor's cumulative sum exactly.

    The Gibbs start (every missing cell's conditional, the other missing cells descending
    both ways) walks the reached nodes of all those cells' trees at once, level by level,
    and stops at any node whose subtree splits on no known column: every leaf below it is
    reached, and their histogram sum is a difference of the tree's prefix sums.
    """

    def __init__(self, models: Mapping[int, FeatureConditional]) -> None:
        self._models = dict(models)
        models_ = list(self._models.values())
        parts: list[tuple[np.ndarray, ...]] = []
        self.roots: dict[int, np.ndarray] = {}
        self._cell_trees: dict[int, tuple[int, int]] = {}  # cell → (first tree id, count)
        at = n_tree = 0
        self.depth = 0
        for cell, model in self._models.items():
            roots = []
            for tree in model.trees:
                f, t, lc, rc, end, leaf, h, d = _preorder(tree)
                parts.append((f, t, lc + at, rc + at, end + at, leaf, h))
                roots.append(at)
                at += f.size
                self.depth = max(self.depth, d)
            self.roots[cell] = np.asarray(roots, dtype=np.intp)
            self._cell_trees[cell] = (n_tree, len(roots))
            n_tree += len(roots)
        if not parts:
            raise ValueError("a forest bank needs at least one tree")
        cols = list(zip(*parts, strict=True))
        self.feature = np.concatenate(cols[0])
        self.threshold = np.concatenate(cols[1])
        self.left = np.concatenate(cols[2])
        self.right = np.concatenate(cols[3])
        self.end = np.concatenate(cols[4])
        self.leaf = np.concatenate(cols[5])
        sizes = np.array([f.size for f in cols[0]])
        self.tree_of = np.repeat(np.arange(n_tree), sizes)
        # leaf ranks: leaf_rank[n] leaves come before node n (one more entry, the total)
        self.leaf_rank = np.concatenate([[0], np.cumsum(self.leaf)])
        # the leaves' histograms in node order, forests with fewer bins padded with zeros
        # (an empty bin never wins an argmax that something else can win)
        bins = max(h.shape[1] for h in cols[6])
        hist = np.concatenate(
            [
                h if h.shape[1] == bins else np.pad(h, ((0, 0), (0, bins - h.shape[1])))
                for h in cols[6]
            ]
        )
        # each tree's inclusive prefix sums over its leaves, after one zero row: the sum of
        # the leaves of ranks [lo, hi) of tree t is prefix[hi + t] − prefix[lo + t]
        leaves_per_tree = np.bincount(self.tree_of[self.leaf], minlength=n_tree)
        prefix = np.zeros((hist.shape[0] + n_tree, bins))
        at_leaf = 0
        for t_id, k in enumerate(leaves_per_tree.tolist()):
            out = prefix[at_leaf + t_id + 1 : at_leaf + t_id + 1 + k]
            np.cumsum(hist[at_leaf : at_leaf + k], axis=0, out=out)
            at_leaf += k
        self.prefix = prefix
        # the sweep's lists: each leaf's CDF in sparse form, a span of ``cum`` (the
        # cumulative sums at its non-empty bins) ending at ``span_end[lo]``; past the
        # span, +inf and the top bin, where bisect_right lands when u is at or above the
        # leaf's total (PackedForest.draw_bin clips to the top bin); each entry's bin as
        # its low edge and width, for the draw's value low + width · u. An empty leaf's
        # span is one −inf entry with span_end −1.
        n_leaves = hist.shape[0]
        leaf_tree = self.tree_of[self.leaf]
        cell_of_tree = np.repeat(np.arange(len(self._models)), [len(m.trees) for m in models_])
        edges = np.zeros((len(self._models), bins + 1))
        top = np.empty(len(self._models), dtype=np.intp)
        for k, m in enumerate(models_):
            edges[k, : m.edges.size] = m.edges
            top[k] = m.edges.size - 2
        leaf_cell = cell_of_tree[leaf_tree]
        nz_leaf, nz_bin = np.nonzero(hist > 0.0)  # by leaf, bins ascending within one
        count = np.bincount(nz_leaf, minlength=n_leaves)
        span = count + 1  # the non-empty bins and one entry past them
        first = np.concatenate([[0], np.cumsum(span)[:-1]])
        size = int(span.sum())
        rank = np.arange(nz_leaf.size) - np.concatenate([[0], np.cumsum(count)[:-1]])[nz_leaf]
        at = first[nz_leaf] + rank
        past = first + count
        entry_bin = np.zeros(size, dtype=np.intp)
        entry_bin[at] = nz_bin
        entry_bin[past] = top[leaf_cell]
        entry_cell = np.repeat(leaf_cell, span)
        cum_a = np.empty(size)
        cum_a[at] = np.cumsum(hist, axis=1)[nz_leaf, nz_bin]
        cum_a[past] = np.where(count > 0, np.inf, -np.inf)
        # low edges and widths as shared float objects, one per (cell, bin): a million
        # entries cost a pointer each, not a float each
        n_cols = bins + 1
        pair = entry_cell * n_cols + entry_bin
        pair[np.repeat(count == 0, span)] = edges.size  # an empty leaf's entry: 0.0
        low_of = [*edges.ravel().tolist(), 0.0]
        steps = np.zeros_like(edges)
        steps[:, :-1] = edges[:, 1:] - edges[:, :-1]
        width_of = [*steps.ravel().tolist(), 0.0]
        ids = pair.tolist()
        low, width = [low_of[j] for j in ids], [width_of[j] for j in ids]
        end_a = np.zeros(size, dtype=np.intp)  # read at a span's start only
        end_a[first] = np.where(count > 0, past, -1)
        span_end = end_a.tolist()
        cum = cum_a.tolist()
        leaf_span = np.full(self.left.size, -1, dtype=np.intp)
        leaf_span[self.leaf] = first
        # children as the sweep reads them: a leaf child as the bitwise complement of its
        # span's start (< 0), so a descent is ``while node >= 0`` and stops at the leaf
        leaf_code = ~leaf_span

        def code(child: np.ndarray) -> np.ndarray:
            return np.asarray(np.where(self.leaf[child], leaf_code[child], child))

        self.root_code = {c: code(r) for c, r in self.roots.items()}
        self.lists = (
            self.feature.tolist(),
            self.threshold.tolist(),
            np.where(self.leaf, leaf_code, code(self.left)).tolist(),
            np.where(self.leaf, leaf_code, code(self.right)).tolist(),
            cum,
            span_end,
            low,
            width,
        )

    def __getitem__(self, key: int) -> FeatureConditional:
        return self._models[key]

    def __iter__(self) -> Iterator[int]:
        return iter(self._models)

    def __len__(self) -> int:
        return len(self._models)

    def start_bins(self, x: np.ndarray, cells: Sequence[int]) -> np.ndarray:
        """Return each cell's argmax bin of its conditional given ``x`` (NaN: both ways).

        Equal to ``argmax(self[c].probability_missing(x))`` for every cell ``c`` but for
        the rounding of the sums (which only an exact tie between two bins could expose).
        """
        x = np.asarray(x, dtype=float)
        first = np.array([self._cell_trees[c][0] for c in cells], dtype=np.intp)
        count = np.array([self._cell_trees[c][1] for c in cells], dtype=np.intp)
        v_all = x[self.feature]
        inner = ~self.leaf
        known = np.concatenate([[0], np.cumsum(inner & ~np.isnan(v_all))])
        node = np.concatenate([self.roots[c] for c in cells])
        lo: list[np.ndarray] = []
        for _ in range(self.depth + 1):
            free = known[self.end[node]] == known[node]  # no known split below: all leaves
            lo.append(node[free])
            node = node[~free]
            if node.size == 0:
                break
            v = v_all[node]
            unknown = np.isnan(v)
            right = v > self.threshold[node]
            node = np.concatenate(
                [self.left[node[unknown | ~right]], self.right[node[unknown | right]]]
            )
        start = np.concatenate(lo)
        tree = self.tree_of[start]
        r_lo, r_hi = self.leaf_rank[start], self.leaf_rank[self.end[start]]
        n_trees = self.tree_of[-1] + 1
        reached = np.bincount(tree, weights=r_hi - r_lo, minlength=n_trees)
        cell_pos = np.full(n_trees, -1, dtype=np.intp)
        for k, (f, c) in enumerate(zip(first.tolist(), count.tolist(), strict=True)):
            cell_pos[f : f + c] = k
        pos = cell_pos[tree]
        w = 1.0 / (reached[tree] * count[pos])
        # p[k] = sum over the subtrees reached for cell k of w (prefix[hi] - prefix[lo]):
        # one sparse (cells x prefix rows) product, not a (subtrees x bins) array gathered,
        # sorted by cell and reduced (a third of the time at 255 missing cells)
        mix = csr_matrix(
            (
                np.concatenate([w, -w]),
                (np.tile(pos, 2), np.concatenate([r_hi, r_lo]) + np.tile(tree, 2)),
            ),
            shape=(len(cells), self.prefix.shape[0]),
        )
        return np.asarray(np.argmax(mix @ self.prefix, axis=1))


def _preorder(
    tree: FlatTree,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """One tree numbered depth first from its root (a node, its left, then right subtree).

    Returns the split column (0 at a leaf), threshold (+inf at a leaf), left and right
    children (the node itself at a leaf), each subtree's end (exclusive), the leaf mask,
    the leaves' histograms in node order, and the depth.
    """
    f_list, l_list, r_list = tree.feature.tolist(), tree.left.tolist(), tree.right.tolist()
    order: list[int] = []
    depth_of: list[int] = []
    stack = [(0, 0)]
    while stack:  # iterative depth first: right pushed first so left comes out next
        n, d = stack.pop()
        order.append(n)
        depth_of.append(d)
        if f_list[n] >= 0:
            stack.append((r_list[n], d + 1))
            stack.append((l_list[n], d + 1))
    old = np.asarray(order, dtype=np.intp)
    new_of = np.full(tree.feature.size, -1, dtype=np.intp)
    new_of[old] = np.arange(old.size)
    leaf = tree.feature[old] < 0
    idx = np.arange(old.size)
    feature = np.where(leaf, 0, tree.feature[old])
    threshold = np.where(leaf, np.inf, tree.threshold[old])
    left = np.where(leaf, idx, new_of[np.where(leaf, 0, tree.left[old])])
    right = np.where(leaf, idx, new_of[np.where(leaf, 0, tree.right[old])])
    # a subtree's end: the node after its last descendant, found from the deepest up
    end_list = list(range(1, old.size + 1))
    leaf_list, right_list = leaf.tolist(), right.tolist()
    for n in reversed(range(old.size)):
        if not leaf_list[n]:
            end_list[n] = end_list[right_list[n]]
    end = np.asarray(end_list, dtype=np.intp)
    return (
        feature.astype(np.intp),
        threshold.astype(float),
        left.astype(np.intp),
        right.astype(np.intp),
        end.astype(np.intp),
        leaf,
        tree.hist[old[leaf]],
        max(depth_of),
    )
