"""The ground the robot has perceived, kept in the world frame, and a crawl stride's footing.

Pure numpy (the plant feeds it). Each primitive's DEM (``Observation.dem``: heading frame,
heights above the contact plane, NaN = not seen) is put into a world-aligned grid of the
DEM's cell size, newest cells over older ones, so the rear feet, which the scanner never
sees, step where the front of the robot looked a few steps before. Nothing here reads
the height map: a foothold nobody saw stays unknown (NaN), and the walk probes for it.
"""

from __future__ import annotations

import math

import numpy as np

from rstar_exec.sim import dem as demlib
from rstar_exec.sim.pybullet.gaits import Footing
from rstar_exec.sim.pybullet.model import WHEEL_RADIUS


class PerceivedGround:
    """World-frame heights of every DEM cell the robot has seen (the last sight wins)."""

    def __init__(self, cell_m: float = demlib.GRID.cell_m) -> None:
        """An empty memory of ``cell_m`` cells."""
        self.cell_m = cell_m
        self._z: dict[tuple[int, int], float] = {}

    def __len__(self) -> int:
        """Return how many cells are known."""
        return len(self._z)

    def clear(self) -> None:
        """Forget everything (a new run, a restored state)."""
        self._z.clear()

    def _key(self, x: float, y: float) -> tuple[int, int]:
        # offset by a quarter cell: the DEM's centres lie on multiples of half a cell, so
        # unshifted they sit on the memory's cell borders and float noise picks the side
        return math.floor(x / self.cell_m + 0.25), math.floor(y / self.cell_m + 0.25)

    def add(
        self,
        dem: np.ndarray,
        pose: demlib.Pose2,
        plane: np.ndarray,
        grid: demlib.DemGrid = demlib.GRID,
    ) -> None:
        """Put one DEM into the memory (its finite cells, at their centres' world points).

        Args:
            dem: (rows, cols) heights above ``plane`` (NaN = not seen).
            pose: the heading frame the DEM was binned in.
            plane: the contact plane (a, b, c) it is relative to.
            grid: the DEM's grid.
        """
        lx, ly = grid.centres()
        wx, wy = pose.to_world(lx, ly)
        z = plane[0] + plane[1] * wx + plane[2] * wy + dem
        ok = np.isfinite(z)
        for x, y, h in zip(wx[ok].tolist(), wy[ok].tolist(), z[ok].tolist(), strict=True):
            self._z[self._key(x, y)] = h

    def height_at(self, x: float, y: float) -> float:
        """Return the perceived ground height at world (x, y), NaN where never seen."""
        return self._z.get(self._key(x, y), math.nan)

    def foothold_at(self, x: float, y: float, yaw: float, reach_m: float = WHEEL_RADIUS) -> float:
        """Return the height a wheel at (x, y) would rest at, from the cells seen within reach.

        The cells within ``reach_m`` (the wheel's radius) before and behind the point
        along the heading: a sphere wheel just short of a step rests on its edge. NaN
        when none of them was seen. The 10 cm cells make it approximate (the walk's
        guarded set-down takes up the rest).
        """
        c, s = math.cos(yaw), math.sin(yaw)
        n = math.ceil(reach_m / self.cell_m)
        offsets = [k * reach_m / n for k in range(-n, n + 1)]  # at most a cell apart
        # a sphere over ground of height h at a horizontal distance d rests on it at
        # h - r + sqrt(r^2 - d^2): full height under its centre, r lower at its rim
        rests = [
            self.height_at(x + c * d, y + s * d) - reach_m + math.sqrt(reach_m**2 - d * d)
            for d in offsets
        ]
        known = [h for h in rests if math.isfinite(h)]
        return max(known) if known else math.nan


def stride_footing(
    contacts: np.ndarray, yaw: float, distance_m: float, ground: PerceivedGround
) -> Footing:
    """Return the footing of one crawl stride from where the wheels stand now.

    Args:
        contacts: (4, 3) world points under the wheels now (FR, RR, RL, FL), felt: the
            wheel centres less a radius.
        yaw: the body's heading.
        distance_m: the stride; each foot moves this far along the heading.
        ground: what the robot has perceived.

    Heights are relative to the mean of ``contacts``' heights (the ground under the body).
    """
    ref = float(contacts[:, 2].mean())
    c, s = math.cos(yaw), math.sin(yaw)
    ahead = [
        ground.foothold_at(float(p[0] + c * distance_m), float(p[1] + s * distance_m), yaw) - ref
        for p in contacts
    ]
    now = contacts[:, 2] - ref
    return Footing(
        (float(now[0]), float(now[1]), float(now[2]), float(now[3])),
        (ahead[0], ahead[1], ahead[2], ahead[3]),
    )


PROBE_CONTACT_N = 60.0  # a probing wheel has found the ground when it bears this much


class ProbingReference:
    """A crawl's reference that lowers each foot until its wheel's contact is felt.

    While a set-down runs (``Motion.probes``: past the perceived foothold, or deep where
    none was seen), ``felt(leg)`` is asked every physics step for (normal force, contact
    height) of that wheel. Once the force reaches ``PROBE_CONTACT_N`` the foot stops
    where it is (the reference is frozen for the rest of the phase) and the stride is
    re-planned with the felt height (``replan``), whose later phases put weight on it
    and carry the body over it. A set-down that ends without contact leaves ``missing``
    set: the plant reports the stride as a fault (the foot found no ground).

    ``live``: the world's stepping loop must call it tick by tick as it runs (it reads
    the contacts), never table it ahead (``PhysicsWorld.run``).
    """

    live = True

    def __init__(self, motion, footing: Footing, replan, felt, ref_z: float) -> None:  # noqa: ANN001
        """``replan``: Footing -> Motion; ``felt``: leg -> (N, z); ``ref_z``: heights' zero."""
        self.motion = motion
        self.footing = footing
        self._replan, self._felt, self._ref_z = replan, felt, ref_z
        starts = np.cumsum([0.0] + [ph.duration_s for ph in motion.phases])
        self._windows = [(float(starts[k]), float(starts[k + 1]), leg) for k, leg in motion.probes]
        self._frozen: tuple | None = None
        self._frozen_until = -1.0
        self.missing = False
        self.unreachable = False  # a felt foothold the re-planned stride cannot reach
        self.felt_m: list[float] = []

    def __call__(self, t: float):  # noqa: ANN204 - the reference tuple of Motion.reference
        """Return the reference at ``t`` (see the class doc)."""
        if self._frozen is not None:
            if t < self._frozen_until:
                return self._frozen
            self._frozen = None
        for k, (a, b, leg) in enumerate(self._windows):
            if a <= t < b:
                force, z = self._felt(leg)
                if force >= PROBE_CONTACT_N:
                    q, qd, modes, charged = self.motion.reference(t)
                    self._frozen = (q, np.zeros_like(qd), modes, charged)
                    self._frozen_until = b
                    f = self.footing
                    nxt, felt = list(f.next), list(f.felt)
                    nxt[leg], felt[leg] = z - self._ref_z, True
                    self.felt_m.append(nxt[leg])
                    self.footing = Footing(f.now, tuple(nxt), tuple(felt), f.crouch_m)  # type: ignore[arg-type]
                    try:
                        self.motion = self._replan(self.footing)
                    except ValueError:
                        # the felt ground is out of the limbs' reach: hold where the
                        # stride is for the rest of the primitive (the plant faults it)
                        self.unreachable = True
                        self._frozen_until = math.inf
                        self._windows.clear()
                        return self._frozen
                    del self._windows[k]
                    return self._frozen
                break
            if t >= b:  # this probe ran out without touching anything
                self.missing = True
                del self._windows[k]
                break
        return self.motion.reference(t)
