"""Guards that stop a primitive while it runs: a transition losing its anchor, a robot off the map.

A posture transition holds one wheel pair (``gaits.ANCHORED``: the rear pair) and sweeps
the limbs; the held pair is what keeps the body where it is. On shaped ground a held
wheel can unload (the diagonal pair carries the weight when one front wheel stands on a
ramp's foot): it no longer anchors, and the sweep turns and slides the body about the
other held wheel until a wheel runs off the terrain map and the body tips. The joints
track their targets all along, so the end-of-transition posture check
(``posture_check``) only sees the wreck. These guards run inside the primitive:

- ``transition-drift``: the body's sideways drift from where the transition started
  (across the heading it started with) is beyond ``lateral_drift_m``. A transition
  only changes the stance's wheelbase and track symmetrically, so it carries the body
  along its heading (the walk-to-drive widening carries it ~0.3 m forward), and by
  design not sideways; measured, the HIGH_TO_DRIVE widening of the track does turn and
  slide the body (0.32 m sideways on flat ground, 0.40 m for HIGH_TO_WALK on a side
  slope), so the limit sits above the worst of those.
  A held wheel's load was measured too and is no guard: it flickers to 0 N and back in
  normal transitions as long as in the failing one (``plant_limits.yaml``).
- ``off-map``: any wheel centre (or the body's centre) is within ``off_map_margin_m``
  of the terrain map's edge or beyond it (every primitive on shaped ground: beyond the
  map the robot would fall off the world's edge onto the plane a metre below).

When a guard trips, the reference freezes where it is: the limbs hold their current
targets with zero speed and all four wheels are held (brakes on) for the rest of the
primitive, as a walk's probe does when it finds its foothold out of reach
(``footing.ProbingReference``), and the plant reports the fault. The limits and the
margins measured for them are in ``rstar_exec/sim/data/plant_limits.yaml``.

:func:`verdict` is the pure rule (a sampled history in, a fault or None out);
:class:`GuardedReference` samples the world and applies it: around a table, the stepping
loop samples it (``stepping.TableGuard``: the table stays a table until it trips); around
a live reference (the walk's probing set-down), it is the live reference, asked at every
tick (the same samples at the same ticks either way).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rstar_exec.sim.pybullet.motor import WHEEL_HOLD
from rstar_exec.yamlio import load_file

if TYPE_CHECKING:
    from rstar_exec.sim.heightmap import HeightMap
    from rstar_exec.sim.pybullet.reference import ReferenceTable
    from rstar_exec.sim.pybullet.world import PhysicsWorld

LIMITS_YAML = Path(__file__).resolve().parents[1] / "data" / "plant_limits.yaml"
WHEEL_LINKS = (7, 15, 23, 31)
GUARD_KINDS = ("transition-drift", "off-map")


@dataclass(frozen=True, slots=True)
class GuardLimits:
    """The in-primitive guards' limits (``plant_limits.yaml``; the module doc)."""

    every_ticks: int
    lateral_drift_m: float
    off_map_margin_m: float
    unloaded_n: float  # measurement only: a held wheel below this counts as unloaded


@functools.lru_cache(maxsize=1)
def load_limits(path: Path = LIMITS_YAML) -> GuardLimits:
    """Return the guard limits of ``plant_limits.yaml`` (its ``transition_guard`` table)."""
    data = load_file(path).data
    g = data["transition_guard"]
    return GuardLimits(
        every_ticks=int(g["every_ticks"]),
        lateral_drift_m=float(g["lateral_drift_m"]),
        off_map_margin_m=float(g["off_map_margin_m"]),
        unloaded_n=float(g["unloaded_n"]),
    )


def unloaded_s(t_s: np.ndarray, loads_n: np.ndarray, below_n: float) -> float:
    """Return how long the most recent unbroken run of ``loads_n < below_n`` has lasted.

    ``t_s`` (N,) increasing sample times, ``loads_n`` (N,) one wheel's normal force; 0
    when the last sample is loaded (or there are none). The run is measured from its
    first unloaded sample to the last sample.
    """
    t = np.asarray(t_s, float)
    low = np.asarray(loads_n, float) < below_n
    if len(low) == 0 or not low[-1]:
        return 0.0
    loaded = np.flatnonzero(~low)
    first = int(loaded[-1]) + 1 if len(loaded) else 0
    return float(t[-1] - t[first])


def verdict(lateral_m: np.ndarray, limits: GuardLimits) -> tuple[str, str] | None:
    """Return (fault kind, message) when a transition's history trips its guard, else None.

    Args:
        lateral_m: (N,) the body's sideways drift from its start, across its start
            heading, at each sample so far.
        limits: the limits.
    """
    if len(lateral_m) == 0:
        return None
    side = float(np.max(np.abs(lateral_m)))
    if side > limits.lateral_drift_m:
        return (
            "transition-drift",
            f"the body drifted {side:.3f} m sideways (limit {limits.lateral_drift_m} m): the "
            f"held wheels no longer anchor it",
        )
    return None


def edge_distance(points_xy: np.ndarray, hmap: HeightMap) -> float:
    """Return how far inside the map's extent the outermost of ``points_xy`` (K, 2) lies.

    The least distance of any point to the nearest edge of x_min .. x_max, y_min .. y_max;
    negative when a point is beyond an edge (by that much); inf for no points.
    """
    pts = np.asarray(points_xy, float).reshape(-1, 2)
    if len(pts) == 0:
        return math.inf
    inside = np.minimum(
        np.minimum(pts[:, 0] - hmap.x_min, hmap.x_max - pts[:, 0]),
        np.minimum(pts[:, 1] - hmap.y_min, hmap.y_max - pts[:, 1]),
    )
    return float(inside.min())


def off_map(points_xy: np.ndarray, hmap: HeightMap, margin_m: float) -> bool:
    """Return whether a point of ``points_xy`` lies less than ``margin_m`` inside the map."""
    return edge_distance(points_xy, hmap) < margin_m


class GuardedReference:
    """A table (or a live reference) played as is until a guard trips.

    Every ``limits.every_ticks`` ticks it samples the world (body pose, wheel centres
    and, for a transition, the held wheels' normal forces) into ``trace`` and applies
    :func:`off_map` (on a map) and :func:`verdict` (a transition). Once tripped, the
    frozen reference runs for the rest of the primitive and ``fault``/``message`` say why.

    Around a table it is the stepping loop's guard (``PhysicsWorld.run(table, ...,
    guard=this)``: :meth:`tick` at the due ticks, :meth:`frozen` once tripped); around a
    live reference it is itself the live reference (called at every tick).

    ``check``: False records the trace without ever tripping (measurement).
    """

    live = True

    def __init__(
        self,
        inner: ReferenceTable | Any,
        world: PhysicsWorld,
        dt: float,
        *,
        transition: bool,
        limits: GuardLimits | None = None,
        check: bool = True,
    ) -> None:
        """Wrap ``inner``: a ``ReferenceTable`` or a live ``t -> reference`` callable."""
        self.inner, self.world, self.dt = inner, world, dt
        self.transition, self.check = transition, check
        self.limits = load_limits() if limits is None else limits
        self.every_ticks = self.limits.every_ticks
        self.hmap = world.terrain.hmap
        self.fault: str | None = None
        self.message = ""
        self.fault_t_s = math.nan
        self._frozen: tuple | None = None
        pos, orn = world.base_pose()
        self._x0 = pos[:2].copy()
        self._yaw0 = float(world._p.getEulerFromQuaternion(orn)[2])
        self._next = 0
        self._side = 0.0  # the largest sideways drift sampled so far
        # the samples: t, body x, y (world), yaw, roll, pitch, 4 loads, 4 x 2 wheel xy
        self.trace: list[list[float]] = []

    def _row(self, i: int) -> tuple:
        table = self.inner
        if callable(table):
            return table(i * self.dt)
        i = min(i, len(table) - 1)
        return table.q[i], table.qd[i], table.wheel_mode[i], table.charged[i]

    def __call__(self, t: float) -> tuple:
        """Return the reference at ``t`` (the class doc)."""
        i = int(round(t / self.dt))
        if self._frozen is not None:
            if i >= self._next:  # still recorded (how the stop settles), never judged again
                self._next = i + self.limits.every_ticks
                self._sample(t, self._frozen[2])
            return self._frozen
        ref = self._row(i)
        if i >= self._next:
            self._next = i + self.limits.every_ticks
            tripped = self._sample(t, np.asarray(ref[2]))
            if tripped is not None and self.check:
                self.fault, self.message = tripped
                self.fault_t_s = t
                q, qd, _, charged = ref
                self._frozen = self._stop(q, qd, charged)
                return self._frozen
        return ref

    def tick(self, i: int) -> bool:
        """Sample tick ``i`` of the table (before its step); return whether it tripped now.

        The stepping loop calls it every ``every_ticks`` ticks from tick 0 (as
        :meth:`__call__` samples); after a trip it only records.
        """
        t = i * self.dt
        if self._frozen is not None:
            self._sample(t, self._frozen[2])
            return False
        table = self.inner
        tripped = self._sample(t, table.wheel_mode[i])
        if tripped is None or not self.check:
            return False
        self.fault, self.message = tripped
        self.fault_t_s = t
        self._frozen = self._stop(table.q[i], table.qd[i], table.charged[i])
        return True

    def frozen(self, table: ReferenceTable, i: int) -> ReferenceTable:
        """Return ``table`` with the stop (limbs held where they are, brakes on) from tick ``i``."""
        from rstar_exec.sim.pybullet.reference import ReferenceTable

        assert self._frozen is not None  # (called once tripped)
        q, qd, modes, charged = self._frozen
        m = len(table) - i
        return ReferenceTable(
            np.concatenate((table.q[:i], np.broadcast_to(q, (m, len(q))))),
            np.concatenate((table.qd[:i], np.broadcast_to(qd, (m, len(qd))))),
            np.concatenate((table.wheel_mode[:i], np.broadcast_to(modes, (m, 4)))),
            np.concatenate((table.charged[:i], np.broadcast_to(charged, (m, len(charged))))),
        )

    @staticmethod
    def _stop(q: np.ndarray, qd: np.ndarray, charged: np.ndarray) -> tuple:
        """Return the frozen reference: ``q`` held at zero speed, all four wheels held."""
        return (
            np.asarray(q).copy(),
            np.zeros_like(qd),
            np.full(4, WHEEL_HOLD),
            np.asarray(charged).copy(),
        )

    def _sample(self, t: float, modes: np.ndarray) -> tuple[str, str] | None:
        w = self.world
        p, c = w._p, w.cid
        pos, orn = w.base_pose()
        roll, pitch, yaw = p.getEulerFromQuaternion(orn)
        centres = np.array(
            [s[4][:2] for s in p.getLinkStates(w.robot, list(WHEEL_LINKS), physicsClientId=c)]
        )
        held = modes == WHEEL_HOLD
        loads = [w.wheel_ground_contact(k)[0] if held[k] else math.nan for k in range(4)]
        self.trace.append([t, pos[0], pos[1], yaw, roll, pitch, *loads, *centres.ravel()])
        if self.hmap is not None:
            pts = np.vstack((centres, pos[None, :2]))
            if off_map(pts, self.hmap, self.limits.off_map_margin_m):
                edge = edge_distance(pts, self.hmap)
                return (
                    "off-map",
                    f"a wheel or the body is {edge:.3f} m inside the terrain map's edge (limit "
                    f"{self.limits.off_map_margin_m} m) with the body at ({pos[0]:.2f}, "
                    f"{pos[1]:.2f}) m",
                )
        if not self.transition:
            return None
        d0, d1 = pos[0] - self._x0[0], pos[1] - self._x0[1]
        side = -math.sin(self._yaw0) * d0 + math.cos(self._yaw0) * d1
        self._side = max(self._side, abs(side))
        return verdict(np.array([self._side]), self.limits)

    def lateral_m(self, tr: np.ndarray | None = None) -> np.ndarray:
        """Return the body's sideways drift at each sample (across the start heading)."""
        tr = np.array(self.trace) if tr is None else tr
        if len(tr) == 0:
            return np.zeros(0)
        d = tr[:, 1:3] - self._x0
        return -math.sin(self._yaw0) * d[:, 0] + math.cos(self._yaw0) * d[:, 1]

    def along_m(self) -> np.ndarray:
        """Return the body's drift along the start heading at each sample."""
        tr = np.array(self.trace)
        if len(tr) == 0:
            return np.zeros(0)
        d = tr[:, 1:3] - self._x0
        return math.cos(self._yaw0) * d[:, 0] + math.sin(self._yaw0) * d[:, 1]

    def yaw_change_rad(self) -> np.ndarray:
        """Return the body's turn since the start at each sample (wrapped to +-pi)."""
        tr = np.array(self.trace)
        if len(tr) == 0:
            return np.zeros(0)
        return (tr[:, 3] - self._yaw0 + math.pi) % (2 * math.pi) - math.pi
