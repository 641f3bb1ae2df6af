"""What a Gibbs draw costs and why the sweep stays scalar (figures for docs/learning.md).

On ``bench_learn_gibbs.py``'s synthetic DEMs and forests (24 trees, depth 8, trained here
on ``--train`` samples for every hidden cell), one reconstruction's chain is replayed to
print:

- the mean number of descent steps per draw (the bank's descent stops at the leaf) and
  the share of non-empty histogram bins in the leaves (the sparse CDFs);
- for a vectorised sweep (all cells of one sweep drawn at once from the previous values,
  then iterated until nothing changes, which ends at the sequential chain), the number
  of passes each sweep needs — computed here in scalar Python, draw by draw, and checked
  against the sequential chain.

    python benchmarks/probe_gibbs_sweep.py [--train N] [--occlusion P]
"""

from __future__ import annotations

import argparse
from bisect import bisect_right

import numpy as np
from bench_learn_gibbs import hide_front, terrain

from rstar_exec.learn.forest import ForestBank, fit_conditional
from rstar_exec.learn.reconstruct import gibbs_reconstruct


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", type=int, default=1500, help="forest training samples")
    ap.add_argument("--occlusion", type=float, default=0.5, help="front fraction hidden")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    train = terrain(args.train, rng)
    for k in range(train.shape[0]):
        train[k] = hide_front(train[k], float(rng.choice([0.0, 0.25, 0.5, 0.75, 1.0])))
    x = hide_front(terrain(1, np.random.default_rng(99))[0], args.occlusion)
    missing = [int(i) for i in np.flatnonzero(np.isnan(x))]
    bank = ForestBank({i: fit_conditional(train, i, max_depth=8, seed=i) for i in missing})
    feature, threshold, left, right, cum, span_end, low, width = bank.lists
    nonempty = float(
        np.mean(np.concatenate([t.hist[t.feature < 0] for i in missing for t in bank[i].trees]) > 0)
    )
    res = gibbs_reconstruct(x, bank, rng=np.random.default_rng(2))
    n = len(missing)
    u = np.random.default_rng(5).random((70, n, 3))
    roots = np.array([bank.root_code[i] for i in missing])
    first = roots[np.arange(n), (u[:, :, 0] * roots.shape[1]).astype(np.intp)].tolist()
    steps = [0, 0]  # descent steps and descents, of the sequential chain

    def draw(view: list[float], node: int, ub: float, ui: float, count: int = 0) -> float:
        steps[1] += count
        while node >= 0:
            node = right[node] if view[feature[node]] > threshold[node] else left[node]
            steps[0] += count
        k = ~node
        if cum[k] <= ub:
            k = bisect_right(cum, ub, k + 1, span_end[k])
        return low[k] + width[k] * ui

    prev = res.samples[0].tolist()
    passes = []
    for s in range(70):
        row = list(prev)
        for k, i in enumerate(missing):
            row[i] = draw(row, first[s][k], u[s, k, 1], u[s, k, 2], count=1)
        cur, p = list(prev), 0
        while True:  # Jacobi: a draw sees this pass's guesses for the cells before it
            p += 1
            new = list(cur)
            for k, i in enumerate(missing):
                view = list(prev)
                for j in missing[:k]:
                    view[j] = cur[j]
                new[i] = draw(view, first[s][k], u[s, k, 1], u[s, k, 2])
            if new == cur:
                break
            cur = new
        assert cur == row, "the iteration must end at the sequential chain"
        passes.append(p)
        prev = row
    print(f"{n} hidden cells ({args.occlusion:.0%}), forests on {args.train:,} samples")
    print(f"  non-empty bins in the leaves: {nonempty:.1%}")
    print(f"  vectorised sweep: passes a sweep mean {np.mean(passes):.1f}, max {max(passes)}")
    print(f"  descent steps per draw: {steps[0] / steps[1]:.2f} (the forests' depth: {bank.depth})")


if __name__ == "__main__":
    main()
