"""Check a campaign's bounds against its merged results.

Per bound and selected cell, a run either keeps the bound or violates it; the cell holds
when no run violates it. A bound expected to hold is ``holds`` when every selected cell
holds, else ``violated``. A bound expected to fail (a baseline shown unbounded) is
``demonstrated`` when every selected cell is violated by some run, else
``not-demonstrated`` — a failure too: the campaign's claim was not reproduced.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rstar_exec.sim.noise import NoiseLevel
from vv.campaign import Bound, Campaign, PolicyEntry
from vv.summary import ChunkSummary

OK_STATUSES = frozenset({"holds", "demonstrated"})


@dataclass(frozen=True, slots=True)
class CellVerdict:
    """One bound on one cell: how many runs violate it and by how much at worst."""

    policy: str
    noise: str
    runs: int
    violating_runs: int
    worst: float | None  # the worst figure the bound looks at (J, m, or runs not done)
    worst_run: int | None

    @property
    def holds(self) -> bool:
        """Tell whether no run violates the bound."""
        return self.violating_runs == 0


@dataclass(frozen=True, slots=True)
class BoundResult:
    """A bound's verdict over its cells."""

    bound: Bound
    status: str
    cells: tuple[CellVerdict, ...]

    @property
    def ok(self) -> bool:
        """Tell whether this verdict lets the campaign pass."""
        return self.status in OK_STATUSES


def _violations(bound: Bound, s: ChunkSummary) -> tuple[np.ndarray, np.ndarray]:
    """Return (violating mask, figure per run) for one bound on one cell."""
    m = s.metrics
    if bound.kind == "envelope":
        worst = np.maximum(s.excess[bound.name], s.deficit[bound.name])
        return worst > 0.0, worst
    if bound.kind == "final-energy":
        assert bound.max_j is not None
        return m.final_energy_j > bound.max_j, m.final_energy_j
    if bound.kind == "completes":
        return ~m.completed, (~m.completed).astype(float)
    if bound.kind == "leaves":
        stayed = np.isnan(m.leave_m)
        return stayed, stayed.astype(float)
    assert bound.max_m is not None
    left = ~np.isnan(m.leave_m)
    span = np.where(np.isnan(m.return_m), m.final_distance_m, m.return_m) - m.leave_m
    span = np.where(left, span, 0.0)
    late = left & (span > bound.max_m)
    return late, span


def evaluate_bounds(
    campaign: Campaign,
    cells: Sequence[tuple[PolicyEntry, NoiseLevel]],
    summaries: Sequence[ChunkSummary],
) -> tuple[BoundResult, ...]:
    """Return the verdict of every bound of the campaign, in the campaign's order."""
    out = []
    for bound in campaign.bounds:
        verdicts = []
        for (entry, level), s in zip(cells, summaries, strict=True):
            if entry.label not in bound.policies:
                continue
            if bound.noise_levels is not None and level.name not in bound.noise_levels:
                continue
            bad, figure = _violations(bound, s)
            k = int(np.argmax(figure)) if len(figure) else None
            verdicts.append(
                CellVerdict(
                    policy=entry.label,
                    noise=level.name,
                    runs=len(figure),
                    violating_runs=int(bad.sum()),
                    worst=float(figure[k]) if k is not None else None,
                    worst_run=int(s.metrics.runs[k]) if k is not None else None,
                )
            )
        if bound.expect == "hold":
            status = "holds" if all(v.holds for v in verdicts) else "violated"
        else:
            status = (
                "demonstrated"
                if verdicts and not any(v.holds for v in verdicts)
                else "not-demonstrated"
            )
        out.append(BoundResult(bound, status, tuple(verdicts)))
    return tuple(out)
