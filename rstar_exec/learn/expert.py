"""The expert operator (seed 000's "manual control"): modes chosen from the site and the table.

Seed 000 compares its learned control with an operator who drives the robot by hand and
who, in training, annotates the states he finds dangerous (the −1 labels). Here the
operator reads the scenario's height map and obstacles, as a real one reads the site from
orbital and ground images, and applies explicit rules (``data/expert.yaml``, his
thresholds; what each mode can get over is the measured capability table, rule 3):

1. The course is cut into ``segment_m`` pieces of body position (0.2 m: a whole number of
   every mode's unit step, so a manual sequence can command them exactly).
2. For the body anywhere in a piece, the operator looks at the ground under the footprint
   (``wheelbase_half_m`` behind and ahead of the body centre) and ``lookahead_m`` beyond
   the front wheels, on three bands along the course: the right and left wheel tracks and
   the centre. Per band the profile is the highest point across the band. Four figures:
   **rise** / **drop**, the largest height gained / lost within ``riser_run_m`` (a step, a
   log, a rock, a ditch wall); **slope**, the steepest along-course incline over
   ``slope_run_m`` (the wheelbase: the pitch the footprint takes, so a riser counts as a
   rise and not as a slope); **cross**, the largest left-right incline between the wheel tracks.
3. A mode is *permitted* on a piece when the measured capability table
   (``rstar_exec/sim/data/capability.yaml``, the sweep of
   ``benchmarks/bench_mode_capability.py``; one home, nothing of it copied here) says it
   gets over every obstacle in view, with the operator's margin (:func:`trusted`): the
   obstacle's size is at most the largest size the mode was measured over along that axis,
   and at most ``margin`` × the smallest size it was measured failing at. The obstacles
   are the terrain's features in the table's axes (:func:`rstar_exec.sim.capability.obstacles`:
   a box under one track is a ``track-box``, across both a step up and a step down, a mound
   a ramp of its flank, ...); an obstacle is in view of a piece when its extent overlaps
   the piece's window. Ground the axes do not describe (a ``dem`` feature) is judged by its
   four figures on the step-up, step-down, ramp and side-slope axes. The operator takes the
   cheapest permitted mode (nominal J/m of the graph's unit step: DRIVE, SCULL, INCHWORM,
   WALK) and merges a run shorter than ``min_run_m`` into the mode before it when that
   one is permitted there too (an operator does not switch for a few steps).
4. A mode that is not permitted is *dangerous* there: a step taken in it is labelled −1
   (seed 000's annotation). A piece where no mode is permitted is **impassable**: every
   mode is dangerous; the plan keeps the most capable mode (the most sizes measured over in
   the table) for it so an episode can still run, and the manual sequence stops before it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from rstar_exec.schema_errors import load_section
from rstar_exec.sim import capability as cap_mod

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.sim.capability import AxisFigure, CapabilityTable, Obstacle
    from rstar_exec.sim.heightmap import HeightMap
    from rstar_exec.sim.scenario import Scenario

DEFAULT_EXPERT_FILE = Path(__file__).parent / "data" / "expert.yaml"

_LEN = Field(gt=0.0, le=10.0, allow_inf_nan=False)


class ExpertConfig(BaseModel):
    """The operator's rules (``data/expert.yaml``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    version: int = Field(ge=1, le=1)
    segment_m: float = _LEN
    lookahead_m: float = Field(ge=0.0, le=10.0, allow_inf_nan=False)
    wheelbase_half_m: float = _LEN
    track_half_m: float = _LEN
    track_width_m: float = _LEN
    riser_run_m: float = _LEN
    slope_run_m: float = _LEN
    margin: float = Field(gt=0.0, le=1.0, allow_inf_nan=False)
    min_run_m: float = Field(ge=0.0, le=100.0, allow_inf_nan=False)


def load_expert_config(path: Path | str | None = None) -> ExpertConfig:
    """Read an expert rules file (one ``expert:`` mapping) through the YAML door.

    Raises:
        InputError: located diagnostics for every problem of the file.
    """
    p = Path(path) if path is not None else DEFAULT_EXPERT_FILE
    return load_section(p, "expert", ExpertConfig, "expert-schema")


@dataclass(frozen=True, slots=True)
class Figures:
    """The terrain a piece of the course presents (m, degrees)."""

    rise_m: float
    drop_m: float
    slope_deg: float
    cross_deg: float

    def as_obstacles(self, lo: float, hi: float) -> tuple[Obstacle, ...]:
        """Return the figures as obstacles of the table's axes over [lo, hi] (rule 3)."""
        return (
            cap_mod.Obstacle("step-up", self.rise_m, lo, hi),
            cap_mod.Obstacle("step-down", self.drop_m, lo, hi),
            cap_mod.Obstacle("ramp", self.slope_deg, lo, hi),
            cap_mod.Obstacle("side-slope", self.cross_deg, lo, hi),
        )


def trusted(fig: AxisFigure, size: float, margin: float) -> bool:
    """Return whether the operator sends a mode over ``size`` along an axis (rule 3).

    Up to the largest size the mode was measured over (below its first failure), and at
    most ``margin`` × the smallest size measured failing above that. A size of 0 is no
    obstacle. Not measured (no cells) or never over: not trusted.
    """
    if size <= 1e-9:
        return True
    top = fig.max_over
    if top is None or size > top + 1e-9:
        return False
    fails = [c.size for c in fig.cells if c.outcome != "over" and c.size > top]
    return not fails or size <= margin * min(fails) + 1e-9


def permitted_modes(
    obstacles: tuple[Obstacle, ...],
    order: tuple[str, ...],
    table: CapabilityTable,
    margin: float,
) -> tuple[str, ...]:
    """Return the modes of ``order`` trusted over every one of ``obstacles``, in order."""
    return tuple(
        m for m in order if all(trusted(table.figure(m, o.axis), o.size, margin) for o in obstacles)
    )


def most_capable(modes: tuple[str, ...], table: CapabilityTable) -> str:
    """Return the mode with the most sizes measured over (ties: the first of ``modes``)."""

    def over(m: str) -> int:
        return sum(c.outcome == "over" for a in cap_mod.AXES for c in table.figure(m, a).cells)

    return max(modes, key=over)


@dataclass(frozen=True, slots=True)
class Piece:
    """One segment of the course: [start_m, end_m) of body position."""

    start_m: float
    end_m: float
    figures: Figures
    permitted: tuple[str, ...]
    mode: str

    @property
    def impassable(self) -> bool:
        """No mode is permitted here."""
        return not self.permitted


@dataclass(frozen=True, slots=True)
class ExpertPlan:
    """The operator's choices over a course."""

    scenario: str
    modes: tuple[str, ...]
    pieces: tuple[Piece, ...]

    def piece_at(self, x_m: float) -> Piece:
        """Return the piece holding body position ``x_m`` (clamped to the course)."""
        seg = self.pieces[0].end_m - self.pieces[0].start_m
        k = int(math.floor(x_m / seg)) if math.isfinite(x_m) else 0
        return self.pieces[min(max(k, 0), len(self.pieces) - 1)]

    def mode_at(self, x_m: float) -> str:
        """Return the expert's mode for the body at ``x_m``."""
        return self.piece_at(x_m).mode

    def dangerous(self, x_m: float, mode: str | None) -> bool:
        """Return whether the expert marks ``mode`` at ``x_m`` dangerous (−1)."""
        return mode is not None and mode not in self.piece_at(x_m).permitted

    def impassable_from(self) -> float | None:
        """Return where the first impassable piece starts (None: the course is passable)."""
        return next((p.start_m for p in self.pieces if p.impassable), None)


def track_profiles(
    hmap: HeightMap | None, x: np.ndarray, cfg: ExpertConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the (right, centre, left) band profiles along ``x``: the highest point across."""
    half_w = cfg.track_width_m / 2.0
    bands = (
        (-cfg.track_half_m - half_w, -cfg.track_half_m + half_w),
        (-cfg.track_half_m + half_w, cfg.track_half_m - half_w),
        (cfg.track_half_m - half_w, cfg.track_half_m + half_w),
    )
    out = []
    for lo, hi in bands:
        ys = np.linspace(lo, hi, 7)
        if hmap is None:
            out.append(np.zeros_like(x))
            continue
        z = hmap.height_at(x[:, None], ys[None, :])
        out.append(np.nan_to_num(np.nanmax(np.where(np.isnan(z), -np.inf, z), axis=1), neginf=0.0))
    return out[0], out[1], out[2]


def window_figures(
    x: np.ndarray, profiles: tuple[np.ndarray, ...], lo: float, hi: float, cfg: ExpertConfig
) -> Figures:
    """Return the figures of the ground between ``lo`` and ``hi`` (rule 2)."""
    inside = (x >= lo) & (x <= hi)
    if inside.sum() < 2:
        return Figures(0.0, 0.0, 0.0, 0.0)
    dx = float(x[1] - x[0])
    k_riser = max(1, int(round(cfg.riser_run_m / dx)))
    k_slope = max(1, int(round(cfg.slope_run_m / dx)))
    rise = drop = slope = 0.0
    for h in (profiles[0], profiles[2], profiles[1]):
        w = h[inside]
        for k in range(1, min(k_riser, len(w) - 1) + 1):
            d = w[k:] - w[:-k]
            rise, drop = max(rise, float(d.max())), max(drop, float(-d.min()))
        ks = min(k_slope, len(w) - 1)
        run = ks * dx
        d = w[ks:] - w[:-ks]
        slope = max(slope, math.degrees(math.atan(float(np.abs(d).max()) / run)))
    across = profiles[2][inside] - profiles[0][inside]
    cross = math.degrees(math.atan(float(np.abs(across).max()) / (2 * cfg.track_half_m)))
    return Figures(rise, drop, slope, cross)


def _cheapest_first(graph: FeasibilityGraph) -> tuple[str, ...]:
    def cost(m: str) -> float:
        p = graph.mobility_primitive(m)
        return p.energy_j / p.distance_m

    return tuple(sorted(graph.modes, key=cost))


def _merge_short_runs(modes: list[str], permitted: list[tuple[str, ...]], n_min: int) -> list[str]:
    out = list(modes)
    i = 0
    while i < len(out):
        j = i
        while j < len(out) and out[j] == out[i]:
            j += 1
        if i > 0 and j - i < n_min:
            prev = out[i - 1]
            if all(prev in permitted[k] for k in range(i, j)):
                out[i:j] = [prev] * (j - i)
        i = j
    return out


def plan_course(
    scenario: Scenario,
    graph: FeasibilityGraph,
    cfg: ExpertConfig | None = None,
    table: CapabilityTable | None = None,
) -> ExpertPlan:
    """Return the expert's plan over ``scenario`` (rules 1-4 of the module docstring).

    ``table`` is the capability table (None: the shipped one).

    Raises:
        ValueError: the graph has a mode the capability table lacks.
    """
    cfg = cfg if cfg is not None else load_expert_config()
    table = table if table is not None else cap_mod.load_default()
    missing = [m for m in graph.modes if not hasattr(table, m)]
    if missing:
        raise ValueError(f"the capability table has no figures for {missing}")
    terrain = scenario.terrain
    hmap = terrain.height_map() if terrain is not None else None
    res = hmap.resolution if hmap is not None else 0.04
    x = np.arange(-1.0, scenario.length_m + 2.0, res)
    profiles = track_profiles(hmap, x, cfg)
    known = cap_mod.obstacles(terrain, cfg.track_half_m)
    untyped = terrain is not None and any(f.kind == "dem" for f in terrain.features)
    order = _cheapest_first(graph)
    strongest = most_capable(tuple(graph.modes), table)
    n = max(1, int(math.ceil(scenario.length_m / cfg.segment_m - 1e-9)))
    figs, permitted, modes = [], [], []
    for k in range(n):
        a, b = k * cfg.segment_m, (k + 1) * cfg.segment_m
        lo, hi = a - cfg.wheelbase_half_m, b + cfg.wheelbase_half_m + cfg.lookahead_m
        f = window_figures(x, profiles, lo, hi, cfg)
        seen = tuple(o for o in known if o.near_m <= hi and o.far_m >= lo)
        if untyped:
            seen += f.as_obstacles(lo, hi)
        ok = permitted_modes(seen, order, table, cfg.margin)
        figs.append(f)
        permitted.append(ok)
        modes.append(ok[0] if ok else strongest)
    n_min = int(math.ceil(cfg.min_run_m / cfg.segment_m - 1e-9))
    modes = _merge_short_runs(modes, permitted, n_min)
    pieces = tuple(
        Piece(k * cfg.segment_m, (k + 1) * cfg.segment_m, figs[k], permitted[k], modes[k])
        for k in range(n)
    )
    return ExpertPlan(scenario.scenario, tuple(graph.modes), pieces)
