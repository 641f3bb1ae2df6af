"""Per-replica uniform streams that replay exactly what a scalar policy would draw.

A scalar randomised policy draws ``rng.random(2)`` per step. For a PCG64-family generator,
``random(k)`` then ``random(m)`` yields the same numbers as one ``random(k + m)``, so the
batched form keeps one generator per replica and refills a per-replica buffer in chunks:
replica ``n`` sees the very sequence its scalar twin would, however many steps it sat out.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rstar_exec.errors import ConfigError
from rstar_exec.policy.generator_state import check_generator

# Cap on the buffer (bytes, over all replicas): refills cost ~1 µs per replica, so long
# rows amortise them, but 10⁵ replicas × 512 doubles would be 400 MB: 64 MB is the cap.
_BUFFER_BYTES = 64 * 2**20


class UniformStream:
    """``per_step`` uniforms per replica per step, from one generator per replica.

    Args:
        rngs: one seeded ``numpy.random.Generator`` per replica (owned from now on).
        per_step: uniforms consumed by one step of one replica.
        buffer_steps: steps buffered per replica; default from a 64 MB cap, in [8, 256].
    """

    def __init__(
        self,
        rngs: Sequence[np.random.Generator],
        per_step: int = 2,
        buffer_steps: int | None = None,
    ) -> None:
        self._rngs = [check_generator(r) for r in rngs]
        n = len(self._rngs)
        if n == 0:
            raise ConfigError("rngs must hold one generator per replica (got none)")
        if len({id(r) for r in self._rngs}) != n:
            raise ConfigError("rngs must be distinct generators, one per replica")
        if buffer_steps is None:
            buffer_steps = int(min(256, max(8, _BUFFER_BYTES // (8 * per_step * n))))
        if buffer_steps < 1:
            raise ConfigError(f"buffer_steps must be >= 1, got {buffer_steps}")
        self._per_step = per_step
        self._width = per_step * buffer_steps
        self._buf = np.zeros((n, self._width))
        # Every row starts "used up": the first draw fills it from its generator.
        self._ptr = np.full(n, self._width, dtype=np.int64)
        self._offsets = np.arange(per_step)[:, None]
        self._row_base = np.arange(n, dtype=np.int64) * self._width

    @property
    def n(self) -> int:
        """The number of replicas."""
        return len(self._rngs)

    def draw(self, valid: np.ndarray | None = None) -> np.ndarray:
        """Return the next uniforms as ``(per_step, N)``; replicas with ``valid`` False draw none.

        Column ``n`` holds replica n's next ``per_step`` uniforms in stream order; replicas
        that do not draw get stale numbers there, to be ignored.
        """
        ptr = self._ptr
        need = ptr + self._per_step > self._width
        if valid is not None:
            need &= valid
        if need.any():
            buf = self._buf
            for k in np.flatnonzero(need).tolist():
                self._rngs[k].random(out=buf[k])
            ptr[need] = 0
        if valid is None:
            p0 = int(ptr[0])
            if (ptr == p0).all():  # lockstep, the common case: a slice, no gather
                u = self._buf[:, p0 : p0 + self._per_step].T
            else:
                u = self._buf.reshape(-1)[self._row_base + ptr + self._offsets]
            ptr += self._per_step
            return np.asarray(u)
        # Rows sitting out may be used up: clip their (ignored) read into the buffer.
        start = np.minimum(ptr, self._width - self._per_step)
        u = self._buf.reshape(-1)[self._row_base + start + self._offsets]
        ptr += np.where(valid, self._per_step, 0)
        return np.asarray(u)
