"""A primitive's reference laid out tick by tick, and cut where its wheel laws change.

The stepping loop (``PhysicsWorld.run``) used to ask the gait for its reference at every
physics step: a phase search and a smooth step in Python, ~10 % of the loop. A
:class:`ReferenceTable` holds the same values for every tick of a run at once (computed
vectorised by ``Motion.reference_table``, or sampled from any ``t -> reference``
callable), so the loop only indexes rows. :func:`segments` cuts the table into runs of
ticks with the same wheel modes and charged joints: inside one, the torque law's gains
are constant vectors (``motor.law_gains``), and the held wheels' anchors can only change
at a segment's first tick.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# A reference provider: t -> (q_ref[32], qd_ref[32], wheel_mode[4], charged[32])
Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class ReferenceTable:
    """The reference at ticks ``0 .. n-1`` (tick ``i`` is time ``i * dt`` into the run).

    Attributes:
        q: (n, 32) reference joint angles (wheel slots: the held wheels' counter-rotation).
        qd: (n, 32) reference joint speeds (wheel slots: driven wheels' speed commands).
        wheel_mode: (n, 4) per wheel WHEEL_DRIVE, WHEEL_HOLD or WHEEL_FREE.
        charged: (n, 32) per joint: True = motor (energy charged), False = brake or idle.
    """

    q: np.ndarray
    qd: np.ndarray
    wheel_mode: np.ndarray
    charged: np.ndarray

    def __post_init__(self) -> None:
        """Check the shapes agree (a table of the wrong shape is a bug in its maker)."""
        n = len(self.q)
        if not (
            self.q.ndim == 2
            and self.q.shape == self.qd.shape == self.charged.shape
            and self.wheel_mode.shape == (n, 4)
            and n >= 1
        ):
            raise ValueError(
                f"reference table of inconsistent shapes: q {self.q.shape}, qd "
                f"{self.qd.shape}, wheel_mode {self.wheel_mode.shape}, "
                f"charged {self.charged.shape}"
            )

    def __len__(self) -> int:
        """Return the number of ticks."""
        return len(self.q)

    def with_wheel_held(self, wheel: int, hold_mode: int) -> ReferenceTable:
        """Return a copy whose ``wheel`` is in ``hold_mode`` at every tick (a seized brake)."""
        modes = self.wheel_mode.copy()
        modes[:, wheel] = hold_mode
        return ReferenceTable(self.q, self.qd, modes, self.charged)


def sample(reference: Reference, dt: float, n: int) -> ReferenceTable:
    """Return ``reference(i * dt)`` for ``i`` in ``0 .. n-1`` as a table."""
    rows = [reference(i * dt) for i in range(n)]
    q, qd, modes, charged = (np.array([r[k] for r in rows]) for k in range(4))
    return ReferenceTable(q.astype(float), qd.astype(float), modes, charged.astype(bool))


def segments(table: ReferenceTable) -> list[tuple[int, int]]:
    """Return ``[(first, end)]`` tick ranges over which wheel modes and charged are constant."""
    change = np.any(table.wheel_mode[1:] != table.wheel_mode[:-1], axis=1) | np.any(
        table.charged[1:] != table.charged[:-1], axis=1
    )
    starts = [0, *(np.flatnonzero(change) + 1).tolist()]
    return list(zip(starts, [*starts[1:], len(table)], strict=True))
