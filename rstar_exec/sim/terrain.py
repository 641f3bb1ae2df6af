"""A scenario resolved against a feasibility graph into flat tables, for both surrogates.

The scalar :class:`~rstar_exec.sim.surrogate.SurrogatePlant` and the vectorised
:class:`~rstar_exec.sim.surrogate.BatchSurrogate` read the same :class:`TerrainTables`,
so every figure they use comes from one computation (and the two stay equal bit for bit:
per step they only add, multiply, divide and take square roots).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim.scenario import MODES, PatchSlip, PullSlip, Scenario, nominal_lower_bound

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.sim.capability import CapabilityTable

FAULT_CODES: tuple[str | None, ...] = (
    None,
    "locked-wheel",
    "nan-odometry",
    "nan-power",
    "joint-tracking",
    "stuck",
    "tip-over",
    "fall",
    "implausible-motion",
    "off-map",
)
"""Integer fault codes of the vectorised plant: index -> the ``Outcome.fault`` string.

From ``stuck`` on they are the capability table's outcomes of meeting an obstacle a mode
cannot get over (:mod:`rstar_exec.sim.capability`), named as the executive names the
PyBullet plant's faults (``off-map``: its guard stopped a robot sliding sideways to the
terrain map's edge, as WALK does across a 20° side slope)."""

CAPABILITY_CODES: tuple[int, ...] = (5, 6, 7, 8, 9)
STUCK_CODE = 5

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
    # shaped terrain (empty without a terrain section): K obstacles the table fails on
    obs_contact: np.ndarray = field(default_factory=lambda: np.zeros((0, len(MODES))))  # (K, M)
    obs_pass: np.ndarray = field(default_factory=lambda: np.zeros((0, len(MODES))))  # (K, M)
    obs_code: np.ndarray = field(
        default_factory=lambda: np.zeros((0, len(MODES)), dtype=np.int64)
    )  # (K, M) index into FAULT_CODES; 0: over
    climb_x: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N,) body x
    climb_z: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N,) body height proxy
    climb_j_per_m: float = 0.0  # J per metre of rise: weight / climb efficiency
    stuck_fraction: float = 0.1

    def segment_index(self, x: float) -> int:
        """Return the segment under ``x`` (before 0: the first) — same rule as the scenario."""
        return max(int(np.searchsorted(self.seg_start, x, side="right")) - 1, 0)


def _shape_tables(
    scenario: Scenario, graph: FeasibilityGraph, table: CapabilityTable | None
) -> dict:
    """Return the obstacle and climb tables of a scenario's terrain (none: no terrain).

    Only the obstacles some mode fails on are kept (an over is normal progress). Contact:
    the body position where the stance's front wheels meet the near edge; pass: where the
    rear wheels left the far edge (:class:`~rstar_exec.sim.capability.TraverseRule`).
    """
    from rstar_exec.sim import capability as cap

    if scenario.terrain is None:
        return {}
    table = cap.load_default() if table is None else table
    feet = [cap.footprint(graph, m) for m in MODES]
    obs = cap.obstacles(scenario.terrain, feet[0].track_half_m)
    rows = []
    for o in obs:
        codes = [table.verdict(m, o.axis, o.size) for m in MODES]
        if any(c is not None for c in codes):
            rows.append(
                (
                    [o.near_m - f.front_m for f in feet],
                    [cap.TRAVERSE_RULE.goal_m(o.far_m, f) for f in feet],
                    [0 if c is None else _FAULT_INDEX[c] for c in codes],
                )
            )
    k, m = len(rows), len(MODES)
    xs, zs = cap.body_height_profile(scenario.terrain, feet[0])
    return {
        "obs_contact": np.array([r[0] for r in rows], dtype=float).reshape(k, m),
        "obs_pass": np.array([r[1] for r in rows], dtype=float).reshape(k, m),
        "obs_code": np.array([r[2] for r in rows], dtype=np.int64).reshape(k, m),
        "climb_x": xs,
        "climb_z": zs,
        "climb_j_per_m": scenario.robot.weight_n / scenario.robot.climb_efficiency,
        "stuck_fraction": cap.TRAVERSE_RULE.stuck_fraction,
    }


def resolve(
    scenario: Scenario, graph: FeasibilityGraph, capability: CapabilityTable | None = None
) -> TerrainTables:
    """Resolve a scenario's multipliers against the graph's nominal figures.

    With a terrain section, its obstacles are judged by the capability table (None: the
    shipped one) and its height profile gives the climb energy.
    """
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
        **_shape_tables(scenario, graph, capability),
    )
