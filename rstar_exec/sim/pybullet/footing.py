"""The ground the robot has perceived, kept in the world frame, and a crawl stride's footing.

Pure numpy (the plant feeds it). Each primitive's DEM (``Observation.dem``: heading frame,
heights above the contact plane, NaN = not seen) is put into a world-aligned grid finer
than the DEM's (each memory cell the lowest value a DEM cell covering it gave), so the
rear feet, which the scanner never sees, step where the front of the robot looked a few
steps before. Nothing here reads the height map: a foothold nobody saw stays unknown
(NaN), and the walk probes for it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim import dem as demlib
from rstar_exec.sim.pybullet.gaits import Footing
from rstar_exec.sim.pybullet.model import WHEEL_RADIUS

if TYPE_CHECKING:
    from rstar_exec.sim.pybullet.reference import ReferenceTable

MEMORY_CELL_M = 0.02  # the memory's cells: a fifth of a DEM cell (edges to ~2 cm)


class PerceivedGround:
    """World-frame heights of the ground the robot has seen, on a grid finer than the DEM's.

    A DEM cell holds the highest point binned in it, so the true ground anywhere inside
    it is at most that value. Each sighting writes its cells onto the ``cell_m`` memory
    cells they cover, and a memory cell keeps the lowest value any sighting gave it: as
    the robot moves, the DEM's cells fall at other offsets, and a riser that one 10 cm
    cell could only place within 10 cm is placed to about a memory cell (measured on a
    0.2 m step: within 2 cm after three strides). The ground is taken as static.
    """

    def __init__(self, cell_m: float = MEMORY_CELL_M) -> None:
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
        return math.floor(x / self.cell_m), math.floor(y / self.cell_m)

    def add(
        self,
        dem: np.ndarray,
        pose: demlib.Pose2,
        plane: np.ndarray,
        grid: demlib.DemGrid = demlib.GRID,
    ) -> None:
        """Put one DEM into the memory (each finite cell onto the memory cells it covers).

        Args:
            dem: (rows, cols) heights above ``plane`` (NaN = not seen).
            pose: the heading frame the DEM was binned in.
            plane: the contact plane (a, b, c) it is relative to.
            grid: the DEM's grid.
        """
        n = max(round(grid.cell_m / self.cell_m), 1)
        sub = ((np.arange(n) + 0.5) / n - 0.5) * grid.cell_m  # points inside a DEM cell
        lx, ly = grid.centres()
        ok = np.isfinite(dem)
        px = (lx[ok][:, None, None] + sub[None, :, None] + 0.0 * sub[None, None, :]).ravel()
        py = (ly[ok][:, None, None] + 0.0 * sub[None, :, None] + sub[None, None, :]).ravel()
        wx, wy = pose.to_world(px, py)
        # each point takes its own cell's value, on the contact plane at the cell's centre
        cx, cy = pose.to_world(lx[ok], ly[ok])
        z = np.repeat(plane[0] + plane[1] * cx + plane[2] * cy + dem[ok], n * n)
        mem = self._z
        for x, y, h in zip(wx.tolist(), wy.tolist(), z.tolist(), strict=True):
            k = self._key(x, y)
            old = mem.get(k)
            if old is None or h < old:
                mem[k] = h

    def height_at(self, x: float, y: float) -> float:
        """Return the perceived ground height at world (x, y), NaN where never seen."""
        return self._z.get(self._key(x, y), math.nan)

    def foothold_at(self, x: float, y: float, yaw: float, reach_m: float = WHEEL_RADIUS) -> float:
        """Return the height a wheel at (x, y) would rest at, from the cells seen within reach.

        The cells within ``reach_m`` (the sphere wheel's radius) of the point, ahead,
        behind and to the sides: a wheel just short of a step rests on its edge. NaN
        when none of them was seen. The 10 cm cells make it approximate (the walk's
        guarded set-down takes up the rest).
        """
        c, s = math.cos(yaw), math.sin(yaw)
        n = math.ceil(reach_m / self.cell_m)
        offsets = [k * reach_m / n for k in range(-n, n + 1)]  # at most a cell apart
        rests = []
        for a in offsets:
            for b in offsets:
                d2 = a * a + b * b
                if d2 > reach_m**2:
                    continue
                # a sphere over ground of height h at a horizontal distance d rests on it
                # at h - r + sqrt(r^2 - d^2): full height under its centre, r lower at its rim
                h = self.height_at(x + c * a - s * b, y + s * a + c * b)
                rests.append(h - reach_m + math.sqrt(reach_m**2 - d2))
        known = [h for h in rests if math.isfinite(h)]
        return max(known) if known else math.nan


# Footholds are kept off edges: a wheel on a step's top stands a margin past its edge,
# one below a riser a wheel radius plus the margin short of it; between the two it would
# rest on the lip and roll or slide off it (measured before: the body pitched 0.2 rad
# and slid back 0.34 m). The margin takes up the memory's 2 cm cells, the heightfield's
# one-sample ramp (0.04 m) and a wheel's slip on set-down.
EDGE_MARGIN_M = 0.04
# on a top, past the edge the memory places: a memory cell, the margin, and what a few
# sightings leave of a DEM cell's uncertainty (the perceived edge is early, never late:
# measured 8 cm early after two strides' scans)
TOP_MARGIN_M = 0.10
EDGE_RISE_M = 0.03  # a change of perceived height larger than this is an edge
WALK_MIN_STEP_M = 0.03  # a shortened step shorter than this is lengthened instead
WALK_MAX_STEP_M = 0.32  # the longest step tried (over the edge zone, 0.28 m)
_SAMPLE_M = 0.01
WHEEL_BAND_M = 0.08  # the lines beside a wheel's the edge test also reads (the scanner
# sees the feet's own column only from farther away; the step's riser runs across)


def _profile(
    ground: PerceivedGround, p: np.ndarray, yaw: float, lo: float, hi: float, side: float = 0.0
) -> np.ndarray:
    """Return the perceived heights along the heading from ``p``, every 1 cm in [lo, hi].

    ``side``: the line that far to the left of ``p`` instead.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.arange(round(lo / _SAMPLE_M), round(hi / _SAMPLE_M) + 1) * _SAMPLE_M
    x0, y0 = float(p[0]) - s * side, float(p[1]) + c * side
    return np.array([ground.height_at(x0 + c * k, y0 + s * k) for k in d])


def safe_steps(ground: PerceivedGround, p: np.ndarray, yaw: float, max_step_m: float) -> np.ndarray:
    """Return, for each advance 0, 1 cm, ... ``max_step_m``, whether a wheel there is off edges.

    A wheel centre is off edges when no seen ground within a radius plus
    ``EDGE_MARGIN_M`` is higher than the ground under it (it would rest on a riser's
    edge or against it) and none within a memory cell plus the margin is lower (it would
    stand on the lip). The lines a little to each side of the wheel's are read too (the
    scanner sees a foot's own column late); unseen ground constrains nothing (the
    guarded set-down probes it).
    """
    up = WHEEL_RADIUS + EDGE_MARGIN_M
    down = ground.cell_m + TOP_MARGIN_M
    reach = max(up, down)
    k_reach = round(reach / _SAMPLE_M)
    lines = np.array(
        [
            _profile(ground, p, yaw, -reach, max_step_m + reach, b)
            for b in (-WHEEL_BAND_M, 0.0, WHEEL_BAND_M)
        ]
    )
    known = np.isfinite(lines)
    hi_line = np.where(known, lines, -np.inf).max(axis=0)
    lo_line = np.where(known, lines, np.inf).min(axis=0)
    # the scanner sees the ground just ahead of a foot late or never: up to the first
    # cell seen ahead of it, the ground is taken at the foot's own height, so a top whose
    # near cells alone were seen is not taken for a floor (the foot stood on the lip)
    seen_any = np.flatnonzero(np.isfinite(lo_line))
    first = int(seen_any[seen_any >= k_reach][0]) if np.any(seen_any >= k_reach) else len(lo_line)
    head = lo_line[:first]
    head[~np.isfinite(head)] = float(p[2])
    # under the centre: its own line, else the highest beside it, else the foot's ground
    centre = np.where(known[1], lines[1], hi_line)
    centre = np.where(np.isfinite(centre), centre, float(p[2]))
    k_up, k_down = round(up / _SAMPLE_M), round(down / _SAMPLE_M)
    out = np.zeros(round(max_step_m / _SAMPLE_M) + 1, bool)
    for j in range(len(out)):
        i = j + k_reach
        hc = float(centre[i])
        higher = np.any(hi_line[i - k_up : i + k_up + 1] > hc + EDGE_RISE_M)
        lower = np.any(lo_line[i - k_down : i + k_down + 1] < hc - EDGE_RISE_M)
        out[j] = not (higher or lower)
    return out


def borne_steps(
    ground: PerceivedGround, p: np.ndarray, yaw: float, max_step_m: float
) -> np.ndarray:
    """Return, for each advance 0, 1 cm, ... ``max_step_m``, whether a wheel there is borne square.

    A wheel is borne square when the perceived ground under its centre bears it: its rest
    (``foothold_at``, the sphere over the cells within a radius) is within
    ``EDGE_RISE_M`` of the rest on the cells within a memory cell of its centre, so no
    higher ground beside it (a rock's or a log's flank, a riser's edge) takes its weight
    at a slant. A floor short of an obstacle and an obstacle's top both are; a flank is
    not (measured: a wheel set down on a 0.1 m log's flank, 9 cm short of its crest,
    slid 3 cm back and unloaded, and the next stride was out of reach). Unseen ground
    under the centre is taken at the foot's own height (as ``safe_steps`` does).
    """
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.zeros(round(max_step_m / _SAMPLE_M) + 1, bool)
    for j in range(len(out)):
        x, y = float(p[0]) + c * j * _SAMPLE_M, float(p[1]) + s * j * _SAMPLE_M
        rest = ground.foothold_at(x, y, yaw)
        if not math.isfinite(rest):
            out[j] = True  # nothing seen within reach: unconstrained (the guard probes)
            continue
        under = ground.foothold_at(x, y, yaw, reach_m=ground.cell_m)
        if not math.isfinite(under):
            under = float(p[2])
        out[j] = rest <= under + EDGE_RISE_M
    return out


def _nearest(ok: np.ndarray, k: int) -> int | None:
    """Return the ``choose_step`` pick among the advances ``ok`` (index), None if none."""
    if ok[k]:
        return k
    shorter = np.flatnonzero(ok[:k])
    longer = np.flatnonzero(ok[k + 1 :]) + k + 1
    if shorter.size and shorter[-1] * _SAMPLE_M >= WALK_MIN_STEP_M:
        return int(shorter[-1])
    if longer.size:
        return int(longer[0])
    if shorter.size:
        return int(shorter[-1])
    return None


def choose_step(
    safe: np.ndarray, distance_m: float, borne: Callable[[], np.ndarray] | None = None
) -> float:
    """Return the advance nearest ``distance_m`` whose wheel is off edges (``safe_steps``).

    The nominal step if it is safe; else the longest shorter safe one, unless that gains
    under ``WALK_MIN_STEP_M`` (then the shortest longer one: over the edge zone in one
    step). When nothing in reach is safe but such a short step (an obstacle wider than
    a step with its margins: a log, a rock), the same rule over the advances whose
    wheel is borne square (``borne()``, ``borne_steps``) picks onto its top or short of
    it, never onto its flank (a short safe step stays when that gives nothing longer);
    ``distance_m`` when neither gives one (the set-down's guard decides).
    """
    k = min(round(distance_m / _SAMPLE_M), len(safe) - 1)
    pick = _nearest(safe, k)
    if pick is None or (pick != k and pick * _SAMPLE_M < WALK_MIN_STEP_M):
        square = None if borne is None else _nearest(borne(), k)
        if square is not None and (pick is None or square > pick):
            pick = square
    if pick is None or pick == k:
        return distance_m
    return float(pick * _SAMPLE_M)


def stride_footing(
    contacts: np.ndarray,
    yaw: float,
    distance_m: float,
    ground: PerceivedGround,
    max_step_m: float = WALK_MAX_STEP_M,
) -> Footing:
    """Return the footing of one crawl stride from where the wheels stand now.

    Args:
        contacts: (4, 3) world points under the wheels now (FR, RR, RL, FL), felt: the
            wheel centres less a radius.
        yaw: the body's heading.
        distance_m: the stride; each foot moves this far along the heading, shortened
            or lengthened (up to ``max_step_m``) to keep its wheel off edges.
        ground: what the robot has perceived.
        max_step_m: the longest step a leg may take.

    Heights are relative to the mean of ``contacts``' heights (the ground under the body).
    """
    ref = float(contacts[:, 2].mean())
    c, s = math.cos(yaw), math.sin(yaw)
    reach = max(max_step_m, distance_m)
    steps = []
    for p in contacts:
        if max_step_m <= 0.0:
            steps.append(distance_m)
            continue
        steps.append(
            choose_step(
                safe_steps(ground, p, yaw, reach),
                distance_m,
                functools.partial(borne_steps, ground, p, yaw, reach),
            )
        )
    ahead, swing = [], []
    for p, d in zip(contacts, steps, strict=True):
        ahead.append(ground.foothold_at(float(p[0] + c * d), float(p[1] + s * d), yaw) - ref)
        path = np.concatenate(
            [
                _profile(ground, p, yaw, -WHEEL_RADIUS, d + WHEEL_RADIUS, b)
                for b in (-WHEEL_BAND_M, 0.0, WHEEL_BAND_M)
            ]
        )
        seen = path[np.isfinite(path)]
        swing.append(float(seen.max()) - ref if seen.size else math.nan)
    now = contacts[:, 2] - ref
    return Footing(
        (float(now[0]), float(now[1]), float(now[2]), float(now[3])),
        (ahead[0], ahead[1], ahead[2], ahead[3]),
        step=(steps[0], steps[1], steps[2], steps[3]),
        swing=(swing[0], swing[1], swing[2], swing[3]),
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

    ``dt`` and ``ticks`` (the run's tick and length): outside the set-down windows the
    reference is served from the motion's ``reference_table`` (computed once per plan,
    again after each re-plan) instead of asking ``Motion.reference`` at every tick; the
    table equals it tick by tick, bit for bit, at ``t = i * dt`` (``gaits`` test). Without
    them, every tick asks the motion.
    """

    live = True

    def __init__(  # noqa: ANN001
        self,
        motion,
        footing: Footing,
        replan,
        felt,
        ref_z: float,
        dt: float | None = None,
        ticks: int = 0,
    ) -> None:
        """``replan``: Footing -> Motion; ``felt``: leg -> (N, z); ``ref_z``: heights' zero."""
        self.motion = motion
        self._dt, self._ticks = dt, ticks
        self._table: ReferenceTable | None = None  # the table of ``_table_of``'s motion
        self._table_of: object = None
        self.footing = footing
        self._replan, self._felt, self._ref_z = replan, felt, ref_z
        starts = np.cumsum([0.0] + [ph.duration_s for ph in motion.phases])
        # one window per set-down: its consecutive guarded phases (straight down) merged
        self._windows: list[tuple[float, float, int]] = []
        for k, leg in motion.probes:
            a, b = float(starts[k]), float(starts[k + 1])
            if self._windows and self._windows[-1][2] == leg and self._windows[-1][1] == a:
                a = self._windows.pop()[0]
            self._windows.append((a, b, leg))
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
                    self.footing = dataclasses.replace(f, next=tuple(nxt), felt=tuple(felt))  # type: ignore[arg-type]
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
        return self._row(t)

    def _row(self, t: float):  # noqa: ANN202 - the reference tuple
        """Return the current motion's reference at ``t``, from its table when there is one."""
        if self._dt is None:
            return self.motion.reference(t)
        if self._table_of is not self.motion:
            self._table = self.motion.reference_table(self._dt, self._ticks)
            self._table_of = self.motion
        i = int(round(t / self._dt))
        table = self._table
        assert table is not None
        if i >= len(table) or i * self._dt != t:  # (not a tick of the run: ask the motion)
            return self.motion.reference(t)
        return table.q[i], table.qd[i], table.wheel_mode[i], table.charged[i]
