"""Per-replica random numbers drawn a block at a time, readable by several consumers.

Replica ``i``'s rows come from its own generator in order, so a consumer that reads row
``k`` of replica ``i`` sees the k-th draw that a scalar loop with the same generator would
make, however the block size and whoever else reads the same rows. The V&V runner shares
one :class:`BlockDraws` per world stream across every (policy, noise level) cell of a
chunk: the same worlds, built once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

DrawBlock = Callable[[np.random.Generator, int], np.ndarray]


def normal_pairs(rng: np.random.Generator, block: int) -> np.ndarray:
    """Return ``block`` rows of two standard normals (the surrogate's per-step draw)."""
    return rng.standard_normal((block, 2))


class BlockDraws:
    """Rows ``(n, steps, width)`` from one generator per replica, extended on demand.

    Args:
        rngs: one seeded generator per replica (owned from now on).
        width: numbers per row.
        draw_block: ``(rng, block) -> (block, width)`` rows from one generator.
        block: rows drawn per replica at a time.
    """

    def __init__(
        self,
        rngs: Sequence[np.random.Generator],
        width: int,
        draw_block: DrawBlock,
        block: int = 64,
    ) -> None:
        self._rngs = list(rngs)
        self.n = len(self._rngs)
        self.width = width
        self._draw = draw_block
        self._block = block
        self.data = np.empty((self.n, 0, width))

    def ensure(self, steps: int) -> np.ndarray:
        """Make at least ``steps`` rows per replica available and return all rows."""
        while steps > self.data.shape[1]:
            more = np.stack([self._draw(g, self._block) for g in self._rngs])
            self.data = np.concatenate(
                [self.data, more.reshape(self.n, self._block, self.width)], axis=1
            )
        return self.data


class Cursor:
    """One consumer of a :class:`BlockDraws`, with its own step count per replica."""

    def __init__(self, source: BlockDraws) -> None:
        self._src = source
        self._step = np.zeros(source.n, dtype=np.int64)
        self._rows = np.arange(source.n)

    def next(self, active: np.ndarray) -> np.ndarray:
        """Return the next row of every replica; only the ``active`` ones advance.

        Rows of inactive replicas are stale values, to be ignored.
        """
        if not active.any():
            return np.zeros((self._src.n, self._src.width))
        data = self._src.ensure(int(self._step[active].max()) + 1)
        rows = data[self._rows, np.minimum(self._step, data.shape[1] - 1)]
        self._step = self._step + active
        return rows
