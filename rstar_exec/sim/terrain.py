"""A scenario resolved against a feasibility graph into flat tables, for both surrogates.

The scalar :class:`~rstar_exec.sim.surrogate.SurrogatePlant` and the vectorised
:class:`~rstar_exec.sim.surrogate.BatchSurrogate` read the same :class:`TerrainTables`,
so every figure they use comes from one computation (and the two stay equal bit for bit:
per step they only add, multiply, divide and take square roots).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim.scenario import MODES, PatchSlip, PullSlip, Scenario, nominal_lower_bound

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph

FAULT_CODES: tuple[str | None, ...] = (
    None,
    "locked-wheel",
    "nan-odometry",
    "nan-power",
    "joint-tracking",
)
"""Integer fault codes of the vectorised plant: index -> the ``Outcome.fault`` string."""

_FAULT_INDEX = {name: i for i, name in enumerate(FAULT_CODES) if name is not None}


@dataclass(frozen=True, slots=True)
class TerrainTables:
    """Per-segment, per-mode figures and event tables of one scenario on one graph.

    Shapes: S segments, M modes (``MODES`` order), P pulls, Q patches, F faults.
    ``cost_j_per_m`` already holds factor x C-bar + the climb of the segment's slope.
    """

    seg_start: np.ndarray  # (S,) from_m, increasing
    cost_j_per_m: np.ndarray  # (S, M)
    speed_factor: np.ndarray  # (S, M)
    unit_distance_m: np.ndarray  # (M,) the unit primitive's nominal distance
    unit_duration_s: np.ndarray  # (M,)
    pull_at: np.ndarray  # (P,)
    pull_duration: np.ndarray  # (P,)
    pull_progress: np.ndarray  # (P, M)
    pull_energy: np.ndarray  # (P, M) energy multiple while pulled
    patch_at: np.ndarray  # (Q,)
    patch_end: np.ndarray  # (Q,)
    patch_progress: np.ndarray  # (Q, M)
    fault_code: np.ndarray  # (F,) index into FAULT_CODES
    fault_at: np.ndarray  # (F,)
    fault_count: np.ndarray  # (F,) -1: for good
    fault_modes: np.ndarray  # (F, M) bool
    odometry_rel: float
    odometry_abs_m: float
    energy_rel: float

    def segment_index(self, x: float) -> int:
        """Return the segment under ``x`` (before 0: the first) — same rule as the scenario."""
        return max(int(np.searchsorted(self.seg_start, x, side="right")) - 1, 0)


def resolve(scenario: Scenario, graph: FeasibilityGraph) -> TerrainTables:
    """Resolve a scenario's multipliers against the graph's nominal figures."""
    nominal = [nominal_lower_bound(graph, m) for m in MODES]
    prims = [graph.mobility_primitive(m) for m in MODES]
    cost = np.array(
        [
            [
                scenario.surfaces[seg.surface].modes[m].cost_factor * nominal[j]
                + scenario.climb_cost_j_per_m(seg.slope_deg)
                for j, m in enumerate(MODES)
            ]
            for seg in scenario.segments
        ]
    )
    speed = np.array(
        [
            [scenario.surfaces[seg.surface].modes[m].speed_factor for m in MODES]
            for seg in scenario.segments
        ]
    )
    pulls = [s for s in scenario.slips if isinstance(s, PullSlip)]
    patches = [s for s in scenario.slips if isinstance(s, PatchSlip)]
    faults = scenario.faults
    return TerrainTables(
        seg_start=np.array([s.from_m for s in scenario.segments], dtype=float),
        cost_j_per_m=cost.reshape(len(scenario.segments), len(MODES)),
        speed_factor=speed.reshape(len(scenario.segments), len(MODES)),
        unit_distance_m=np.array([p.distance_m for p in prims], dtype=float),
        unit_duration_s=np.array([p.duration_s for p in prims], dtype=float),
        pull_at=np.array([p.at_m for p in pulls], dtype=float),
        pull_duration=np.array([p.duration_s for p in pulls], dtype=float),
        pull_progress=np.array(
            [[p.progress[m] for m in MODES] for p in pulls], dtype=float
        ).reshape(len(pulls), len(MODES)),
        pull_energy=np.array(
            [[p.energy_factor_of(m) for m in MODES] for p in pulls], dtype=float
        ).reshape(len(pulls), len(MODES)),
        patch_at=np.array([p.at_m for p in patches], dtype=float),
        patch_end=np.array([p.at_m + p.length_m for p in patches], dtype=float),
        patch_progress=np.array(
            [[p.progress[m] for m in MODES] for p in patches], dtype=float
        ).reshape(len(patches), len(MODES)),
        fault_code=np.array([_FAULT_INDEX[f.kind] for f in faults], dtype=np.int64),
        fault_at=np.array([f.at_m for f in faults], dtype=float),
        fault_count=np.array([-1 if f.count is None else f.count for f in faults], dtype=np.int64),
        fault_modes=np.array([[m in f.modes for m in MODES] for f in faults], dtype=bool).reshape(
            len(faults), len(MODES)
        ),
        odometry_rel=scenario.noise.odometry_rel,
        odometry_abs_m=scenario.noise.odometry_abs_m,
        energy_rel=scenario.noise.energy_rel,
    )
