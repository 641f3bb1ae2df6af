"""The total work a campaign asks for, estimated before it starts, and its ceilings.

The campaign schema caps each figure on its own (runs, legs, steps per leg); their
product is what costs time, memory and disk. :func:`estimate` multiplies them out with
the shipped graph's unit primitives: nominal run-steps (each leg's ``ceil(distance /
unit)`` steps in its mode, at most ``max_steps_per_leg``), the seconds that takes, and
the size of ``report.json``. :func:`work_diagnostics` refuses, located at the figure to
lower, a campaign above the soft limits unless the caller allows large work
(``rstar vv run --yes``), and above the hard ceilings always.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.yamlio import Document

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from vv.campaign import Campaign

# Measured here (README, V&V speed table): fig8-noise runs 16,400-17,300 runs/s in one
# process at 50 nominal steps a run, about 850,000 run-steps/s; rounded down.
SURROGATE_RUN_STEPS_PER_S = 800_000.0
# PyBullet simulates 11-13 s per wall second (README, PyBullet speed table) and loads
# the robot once per run (about 2 s on a loaded core).
PYBULLET_REAL_TIME_FACTOR = 10.0
PYBULLET_SETUP_S = 2.0
# report.json (indent 1): about 21 bytes a number; every cell keeps four grid curves,
# its sample traces and two worst traces of (d, E, E_mobility) per step.
BYTES_PER_NUMBER = 21
BYTES_PER_CELL = 1_500
BYTES_FIXED = 4_000


@dataclass(frozen=True, slots=True)
class Ceiling:
    """One limit: refused without ``--yes`` above ``soft``, refused always above ``hard``."""

    soft: float
    hard: float


RUN_STEPS = Ceiling(soft=5e8, hard=5e9)  # surrogate: ~10 min / ~1.7 h on one core
PHYSICS_S = Ceiling(soft=36_000.0, hard=360_000.0)  # simulated s: ~1 h / ~10 h wall
REPORT_BYTES = Ceiling(soft=100e6, hard=500e6)  # report.json; memory is ~6x this


@dataclass(frozen=True, slots=True)
class WorkEstimate:
    """What a campaign will cost, nominally."""

    plant: str
    runs: int
    cells: int
    steps_per_run: int
    run_steps: int
    physics_s: float  # simulated seconds (the plant's clock)
    wall_s: float  # on one core
    report_bytes: int

    def line(self) -> str:
        """Return the one-line estimate printed before a campaign starts."""
        sim = f" ({_count(self.physics_s)} s simulated)" if self.plant != "surrogate" else ""
        return (
            f"campaign: {self.runs:,} runs x {self.cells:,} cells x {self.steps_per_run:,} "
            f"steps = "
            f"{_count(self.run_steps)} run-steps, est. {_duration(self.wall_s)} on the "
            f"{self.plant} on one core{sim}; report.json ~ {_bytes(self.report_bytes)}"
        )


def estimate(campaign: Campaign, graph: FeasibilityGraph) -> WorkEstimate:
    """Multiply out the work ``campaign`` asks for (nominal steps, no slips)."""
    steps = 0
    sim_s = 0.0
    for leg in campaign.reference:
        unit = graph.mobility_primitive(leg.mode)
        n = min(campaign.loop.max_steps_per_leg, math.ceil(leg.distance_m / unit.distance_m - 1e-9))
        steps += n
        sim_s += n * unit.duration_s
    cells = len(campaign.policies) * len(campaign.noise_levels)
    traverses = campaign.runs * cells
    run_steps = traverses * steps
    if campaign.plant == "surrogate":
        wall = run_steps / SURROGATE_RUN_STEPS_PER_S
        physics = traverses * sim_s
    else:
        physics = traverses * sim_s
        wall = physics / PYBULLET_REAL_TIME_FACTOR + traverses * PYBULLET_SETUP_S
    # A trace holds each step plus about two transitions per leg.
    trace = 3 * (steps + 2 * len(campaign.reference)) * BYTES_PER_NUMBER
    traces = min(campaign.loop.trace_runs, campaign.runs) + 2
    per_cell = BYTES_PER_CELL + 4 * campaign.loop.grid_points * BYTES_PER_NUMBER + traces * trace
    return WorkEstimate(
        campaign.plant,
        campaign.runs,
        cells,
        steps,
        run_steps,
        physics,
        wall,
        BYTES_FIXED + cells * per_cell,
    )


def work_diagnostics(
    work: WorkEstimate, doc: Document, *, allow_large: bool, runs_from: str = ""
) -> list[Diagnostic]:
    """Refuse work above the soft limits (unless ``allow_large``) or the hard ceilings.

    Args:
        work: the estimate.
        doc: the campaign file, to point at the figure to lower.
        allow_large: the user said ``--yes``: only the hard ceilings apply.
        runs_from: where an overridden run count came from (``--runs 1000``), if it did.
    """
    checks: list[tuple[float, Ceiling, Hashable, str]] = [
        (work.report_bytes, REPORT_BYTES, "loop", "report.json"),
    ]
    if work.plant == "surrogate":
        checks.insert(0, (work.run_steps, RUN_STEPS, "runs", "run-steps"))
    else:
        checks.insert(0, (work.physics_s, PHYSICS_S, "runs", "simulated seconds"))
    out: list[Diagnostic] = []
    given = f" ({runs_from})" if runs_from else ""
    for value, ceiling, key, what in checks:
        limit = ceiling.hard if allow_large else ceiling.soft
        if value <= limit:
            continue
        figure = _bytes(value) if what == "report.json" else _count(value)
        cap = _bytes(limit) if what == "report.json" else _count(limit)
        lower = (
            "lower loop.grid_points, loop.trace_runs or the number of cells"
            if key == "loop"
            else f"lower runs{given}, the reference legs or max_steps_per_leg"
        )
        over = (
            "the hard ceiling, even with --yes"
            if allow_large
            else "the limit; pass --yes to run it anyway (hard ceiling "
            f"{_bytes(ceiling.hard) if what == 'report.json' else _count(ceiling.hard)})"
        )
        name = f"{what} of {figure}" if what == "report.json" else f"{figure} {what}"
        out.append(
            doc.diagnostic(
                (key,),
                "campaign-too-large",
                f"this campaign asks for {name}, above {cap}: {over}; {lower}",
                key=True,
            )
        )
    return out


def _count(x: float) -> str:
    for size, suffix in ((1e12, " T"), (1e9, " G"), (1e6, " M"), (1e3, " k")):
        if x >= size:
            return f"{x / size:.3g}{suffix}"
    return f"{x:,.0f}"


def _bytes(x: float) -> str:
    for size, suffix in ((1e9, " GB"), (1e6, " MB"), (1e3, " kB")):
        if x >= size:
            return f"{x / size:.3g}{suffix}"
    return f"{x:,.0f} B"


def _duration(s: float) -> str:
    if s >= 2 * 86400:
        return f"{s / 86400:,.0f} days"
    if s >= 2 * 3600:
        return f"{s / 3600:.1f} h"
    if s >= 120:
        return f"{s / 60:.0f} min"
    return f"{max(s, 0.1):.1f} s" if s < 10 else f"{s:.0f} s"
