"""The surrogate plant: a fast stochastic energy model of the robot on a scenario.

A mobility primitive of mode ``m`` at the robot's true position ``x`` (segment ``s``):

- nominal distance ``d = unit_distance(m) x speed_factor(s, m)``; the primitive takes its
  nominal duration (gaits are timed cycles);
- energy ``E = cost(s, m) x d x max(1 + energy_rel z0, 0) x power``: ``power`` is 1
  unless a rope pull acts (below);
- progress: each rope pull armed when ``x`` first reached its ``at_m`` acts for its
  duration; over the overlapping fraction ``f`` of the step the mode makes
  ``progress(m)`` of nominal (``1 + f (progress - 1)``) and spends ``energy_factor(m)``
  times the nominal energy (``power = 1 + f (energy_factor - 1)``: a pulled drive step's
  wheel motors are back-driven and burn copper, as the PyBullet robot measures); a patch
  multiplies by its ``progress(m)``; true distance ``d x progress``;
- faults: the first listed fault reached, in this mode, with count left: ``locked-wheel``
  and ``joint-tracking`` make no progress; ``nan-odometry`` / ``nan-power`` report NaN;
- shaped terrain (a ``terrain:`` section): each obstacle a mode fails on in the capability
  table (:mod:`rstar_exec.sim.capability`) stops it where its front wheels meet the
  obstacle (``stuck``: no progress once the gain falls below the stuck fraction of the
  unit) or faults it there (``fall``, ``tip-over``, ...: the step's progress and that
  fault), until the rear wheels are past; an obstacle it gets over is normal progress; the
  rise of the mean ground height under the wheels over the step costs
  ``weight x dz / climb_efficiency`` (descents nothing), the same rule as a segment's slope;
- odometry: ``measured = true + sqrt((odometry_rel d)^2 + odometry_abs^2) z1``.

A transition primitive takes its nominal energy and duration, moves nothing and changes
the posture. ``z0, z1`` are two standard normals per mobility step, from the plant's
generator, in order: :class:`BatchSurrogate` draws the same numbers in blocks, so replica
``i`` of a batch equals a :class:`SurrogatePlant` built with the same generator seed.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim.draws import BlockDraws, Cursor, normal_pairs
from rstar_exec.sim.plant import Outcome
from rstar_exec.sim.scenario import MODES, Scenario
from rstar_exec.sim.terrain import (
    CAPABILITY_CODES,
    FAULT_CODES,
    STUCK_CODE,
    TerrainTables,
    resolve,
)

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.feasibility_graph.model import Primitive
    from rstar_exec.sim.capability import CapabilityTable

_MODE_INDEX: dict[str, int] = {m: i for i, m in enumerate(MODES)}
_NO_PROGRESS = (FAULT_CODES.index("locked-wheel"), FAULT_CODES.index("joint-tracking"))
_NAN_ODOMETRY = FAULT_CODES.index("nan-odometry")
_NAN_POWER = FAULT_CODES.index("nan-power")
_REPORTED = (*_NO_PROGRESS, *CAPABILITY_CODES)  # codes an Outcome names as its fault


class SurrogatePlant:
    """The scalar surrogate: one robot, one primitive at a time (the ``Plant`` protocol).

    Args:
        scenario: the terrain, slips and faults.
        graph: the feasibility graph (nominal figures and postures).
        rng: the plant's own seeded generator (odometry and power noise).
        posture: the starting posture (None: the graph's safe posture).
        position_m: the starting true position along the heading.
        capability: the capability table for terrain (None: the shipped one).
    """

    def __init__(
        self,
        scenario: Scenario,
        graph: FeasibilityGraph,
        rng: np.random.Generator,
        *,
        posture: str | None = None,
        position_m: float = 0.0,
        capability: CapabilityTable | None = None,
    ) -> None:
        tb = resolve(scenario, graph, capability)
        self._tables = tb
        self._rng = rng
        self.posture: str = graph.safe_posture if posture is None else posture
        self.position_m = float(position_m)
        self.time_s = 0.0
        # Plain-float copies of the tables: the per-step path stays in Python floats
        # (same IEEE operations as the numpy batch, so the two agree bit for bit).
        self._seg_start = tb.seg_start.tolist()
        self._cost = tb.cost_j_per_m.tolist()
        self._speed = tb.speed_factor.tolist()
        self._unit_d = tb.unit_distance_m.tolist()
        self._unit_t = tb.unit_duration_s.tolist()
        self._pulls = list(
            zip(
                tb.pull_at.tolist(),
                tb.pull_duration.tolist(),
                tb.pull_progress.tolist(),
                tb.pull_energy.tolist(),
                strict=True,
            )
        )
        self._patches = list(
            zip(
                tb.patch_at.tolist(), tb.patch_end.tolist(), tb.patch_progress.tolist(), strict=True
            )
        )
        self._faults = list(
            zip(tb.fault_code.tolist(), tb.fault_at.tolist(), tb.fault_modes.tolist(), strict=True)
        )
        self._armed = [math.nan] * len(self._pulls)
        self._fault_left = [int(c) for c in tb.fault_count]
        self._obstacles = list(
            zip(tb.obs_contact.tolist(), tb.obs_pass.tolist(), tb.obs_code.tolist(), strict=True)
        )
        self._shaped = tb.climb_x.size > 0

    @property
    def tables(self) -> TerrainTables:
        """The resolved terrain tables this plant reads."""
        return self._tables

    def snapshot(self) -> dict:
        """Return the plant's state (not its generator) as JSON values, for a resume."""
        return {
            "posture": self.posture,
            "position_m": self.position_m,
            "time_s": self.time_s,
            "armed": [None if math.isnan(a) else a for a in self._armed],
            "fault_left": list(self._fault_left),
        }

    def restore(self, snap: dict) -> None:
        """Return to a :meth:`snapshot` of a plant on the same scenario.

        Raises:
            ValueError: a snapshot of another shape (the plant is left unchanged).
        """
        try:
            posture = snap["posture"]
            position, clock = float(snap["position_m"]), float(snap["time_s"])
            armed = [math.nan if a is None else float(a) for a in snap["armed"]]
            left = [int(c) for c in snap["fault_left"]]
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"not a surrogate snapshot: {exc}") from None
        if (
            not isinstance(posture, str)
            or len(armed) != len(self._armed)
            or len(left) != len(self._fault_left)
            or not all(math.isfinite(v) for v in (position, clock))
        ):
            raise ValueError("surrogate snapshot of another scenario or corrupt")
        self.posture, self.position_m, self.time_s = posture, position, clock
        self._armed, self._fault_left = armed, left

    def reseed(self, rng: np.random.Generator) -> None:
        """Draw the plant's noise from ``rng`` from now on."""
        self._rng = rng

    def execute(self, primitive: Primitive) -> Outcome:
        """Run one primitive from the current posture; a wrong start posture is a fault."""
        if primitive.from_posture != self.posture:
            return Outcome(0.0, 0.0, 0.0, self._telemetry(0.0, 1.0), fault="posture-mismatch")
        if primitive.kind == "transition":
            self.time_s += primitive.duration_s
            self.posture = primitive.to_posture
            return Outcome(0.0, primitive.energy_j, primitive.duration_s, self._telemetry(0.0, 1.0))
        return self._mobility(_MODE_INDEX[primitive.mode or ""])

    def _mobility(self, j: int) -> Outcome:
        tb = self._tables
        z0, z1 = self._rng.standard_normal(2).tolist()
        x, t = self.position_m, self.time_s
        s = max(bisect.bisect_right(self._seg_start, x) - 1, 0)
        dur = self._unit_t[j]
        d_nom = self._unit_d[j] * self._speed[s][j]
        energy = self._cost[s][j] * d_nom * max(1.0 + tb.energy_rel * z0, 0.0)
        progress = power = 1.0
        for p, (at, length, prog, pull_e) in enumerate(self._pulls):
            if math.isnan(self._armed[p]) and x >= at:
                self._armed[p] = t
            a = self._armed[p]
            if not math.isnan(a):
                overlap = max(min(t + dur, a + length) - max(t, a), 0.0)
                progress += (overlap / dur) * (prog[j] - 1.0)
                power += (overlap / dur) * (pull_e[j] - 1.0)
        energy = energy * power
        for at, end, prog in self._patches:
            if at <= x < end:
                progress *= prog[j]
        true = d_nom * progress
        code = 0
        for f, (fcode, at, modes) in enumerate(self._faults):
            if x >= at and modes[j] and self._fault_left[f] != 0:
                code = fcode
                if self._fault_left[f] > 0:
                    self._fault_left[f] -= 1
                break
        if code in _NO_PROGRESS:
            true = 0.0
        if code == 0:
            true, code = self._meet(x, true, j)
        if self._shaped:
            energy += climb_energy(tb, x, true)
        sigma = math.sqrt((tb.odometry_rel * d_nom) ** 2 + tb.odometry_abs_m**2)
        measured = true + sigma * z1
        self.position_m = x + true
        self.time_s = t + dur
        reported_energy = math.nan if code == _NAN_POWER else energy
        if code == _NAN_ODOMETRY:
            measured = math.nan
        return Outcome(
            measured,
            reported_energy,
            dur,
            self._telemetry(true, progress),
            fault=FAULT_CODES[code] if code in _REPORTED else None,
        )

    def _meet(self, x: float, true: float, j: int) -> tuple[float, int]:
        """Apply the capability table to the first obstacle this step reaches that stops it.

        Stuck: the body stops where its front wheels meet the obstacle, and a step that
        gains less than the stuck fraction of its unit is the ``stuck`` fault with no
        progress. Any other outcome (a fall, a tip-over): the step's progress and that fault.
        """
        tb = self._tables
        for contact, passed, codes in self._obstacles:
            c = codes[j]
            if c == 0 or x >= passed[j] or x + true <= contact[j]:
                continue
            if c != STUCK_CODE:
                return true, c
            gain = max(contact[j] - x, 0.0)
            if gain < tb.stuck_fraction * self._unit_d[j]:
                return 0.0, c
            return gain, 0
        return true, 0

    def _telemetry(self, true: float, progress: float) -> dict[str, float]:
        return {
            "position_m": self.position_m,
            "true_distance_m": true,
            "slip_progress": progress,
            "time_s": self.time_s,
        }


@dataclass(frozen=True, slots=True)
class BatchOutcome:
    """What one mobility step did in every replica (inactive replicas: zeros, code 0)."""

    distance_m: np.ndarray  # measured (NaN: no odometry)
    energy_j: np.ndarray  # reported (NaN: no power measurement)
    duration_s: np.ndarray
    true_distance_m: np.ndarray
    fault: np.ndarray  # int codes into FAULT_CODES; 0 = none


class BatchSurrogate:
    """N independent surrogate robots advanced in lockstep with numpy.

    Replica ``i`` draws from ``rngs[i]`` exactly the numbers a :class:`SurrogatePlant`
    given that generator would, so the two are equal replica by replica.

    Args:
        scenario: the terrain, slips and faults (shared by all replicas).
        graph: the feasibility graph.
        rngs: one seeded generator per replica, or a :class:`BlockDraws` of normal
            pairs (shared with other consumers of the same worlds).
        block: normals drawn per replica at a time (with generators).
        capability: the capability table for terrain (None: the shipped one).
    """

    def __init__(
        self,
        scenario: Scenario,
        graph: FeasibilityGraph,
        rngs: Sequence[np.random.Generator] | BlockDraws,
        *,
        block: int = 64,
        capability: CapabilityTable | None = None,
    ) -> None:
        self.tables = resolve(scenario, graph, capability)
        source = rngs if isinstance(rngs, BlockDraws) else BlockDraws(rngs, 2, normal_pairs, block)
        self.n = source.n
        self._draws = Cursor(source)
        self.position_m = np.zeros(self.n)
        self.time_s = np.zeros(self.n)
        self._armed = np.full((self.n, len(self.tables.pull_at)), np.nan)
        self._fault_left = np.tile(self.tables.fault_count, (self.n, 1))

    def advance_time(self, duration_s: np.ndarray, active: np.ndarray) -> None:
        """Let time pass in the active replicas (a transition primitive: no distance)."""
        self.time_s = np.where(active, self.time_s + duration_s, self.time_s)

    def mobility(self, mode: np.ndarray, active: np.ndarray) -> BatchOutcome:
        """Run one unit mobility primitive of ``mode[i]`` in every active replica ``i``."""
        tb = self.tables
        z = self._draws.next(active)
        x, t = self.position_m, self.time_s
        s = np.maximum(np.searchsorted(tb.seg_start, x, side="right") - 1, 0)
        dur = tb.unit_duration_s[mode]
        d_nom = tb.unit_distance_m[mode] * tb.speed_factor[s, mode]
        energy = tb.cost_j_per_m[s, mode] * d_nom * np.maximum(1.0 + tb.energy_rel * z[:, 0], 0.0)
        progress = np.ones(self.n)
        power = np.ones(self.n)
        for p in range(len(tb.pull_at)):
            arm = active & np.isnan(self._armed[:, p]) & (x >= tb.pull_at[p])
            self._armed[:, p] = np.where(arm, t, self._armed[:, p])
            a = self._armed[:, p]
            overlap = np.maximum(
                np.minimum(t + dur, a + tb.pull_duration[p]) - np.maximum(t, a), 0.0
            )
            gain = (overlap / dur) * (tb.pull_progress[p, mode] - 1.0)
            progress = np.where(np.isnan(a), progress, progress + gain)
            extra = (overlap / dur) * (tb.pull_energy[p, mode] - 1.0)
            power = np.where(np.isnan(a), power, power + extra)
        energy = energy * power
        for q in range(len(tb.patch_at)):
            inside = (tb.patch_at[q] <= x) & (x < tb.patch_end[q])
            progress = np.where(inside, progress * tb.patch_progress[q, mode], progress)
        true = d_nom * progress
        code = np.zeros(self.n, dtype=np.int64)
        undecided = active.copy()
        for f in range(len(tb.fault_at)):
            hit = (
                undecided
                & (x >= tb.fault_at[f])
                & tb.fault_modes[f, mode]
                & (self._fault_left[:, f] != 0)
            )
            code = np.where(hit, tb.fault_code[f], code)
            self._fault_left[:, f] -= hit & (self._fault_left[:, f] > 0)
            undecided &= ~hit
        true = np.where(np.isin(code, _NO_PROGRESS), 0.0, true)
        undecided = active & (code == 0)
        for k in range(tb.obs_code.shape[0]):
            c = tb.obs_code[k, mode]
            contact = tb.obs_contact[k, mode]
            meet = undecided & (c != 0) & (x < tb.obs_pass[k, mode]) & (x + true > contact)
            stuck = meet & (c == STUCK_CODE)
            gain = np.maximum(contact - x, 0.0)
            low = stuck & (gain < tb.stuck_fraction * tb.unit_distance_m[mode])
            true = np.where(stuck, np.where(low, 0.0, gain), true)
            code = np.where(low | (meet & (c != STUCK_CODE)), c, code)
            undecided &= ~meet
        if tb.climb_x.size:
            energy = energy + climb_energy(tb, x, true)
        sigma = np.sqrt((tb.odometry_rel * d_nom) ** 2 + tb.odometry_abs_m**2)
        measured = true + sigma * z[:, 1]
        measured = np.where(code == _NAN_ODOMETRY, np.nan, measured)
        energy_rep = np.where(code == _NAN_POWER, np.nan, energy)
        zero = np.zeros(self.n)
        self.position_m = np.where(active, x + true, x)
        self.time_s = np.where(active, t + dur, t)
        return BatchOutcome(
            distance_m=np.where(active, measured, zero),
            energy_j=np.where(active, energy_rep, zero),
            duration_s=np.where(active, dur, zero),
            true_distance_m=np.where(active, true, zero),
            fault=np.where(active & np.isin(code, _REPORTED), code, 0),
        )


def climb_energy(tb: TerrainTables, x, true):  # noqa: ANN001, ANN201 - float or array
    """Return the climb energy of a step from ``x`` over ``true``: W dz / efficiency.

    ``dz`` is the rise of the body-height proxy (mean ground height under the wheels)
    over the step; a descent costs nothing (no regeneration), as a segment's slope.
    """
    dz = np.interp(x + true, tb.climb_x, tb.climb_z) - np.interp(x, tb.climb_x, tb.climb_z)
    return np.maximum(dz, 0.0) * tb.climb_j_per_m
