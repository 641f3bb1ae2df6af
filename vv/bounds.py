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
from vv.summary import TOL_ABS_J, TOL_ABS_M, TOL_REL, ChunkSummary, beyond

OK_STATUSES = frozenset({"holds", "demonstrated"})


@dataclass(frozen=True, slots=True)
class CellVerdict:
    """One bound on one cell: how many runs violate it and by how much at worst."""

    policy: str
    noise: str
    runs: int
    violating_runs: int
    worst: float | None  # the worst figure the bound looks at (unit: see ``figure_unit``)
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
        return s.outside[bound.name], worst
    if bound.kind == "final-energy":
        assert bound.max_j is not None
        return beyond(m.final_energy_j, bound.max_j, TOL_ABS_J), m.final_energy_j
    if bound.kind == "completes":
        return ~m.completed, (~m.completed).astype(float)
    if bound.kind == "leaves":
        stayed = np.isnan(m.leave_m)
        return stayed, stayed.astype(float)
    assert bound.max_m is not None
    left = ~np.isnan(m.leave_m)
    span = np.where(np.isnan(m.return_m), m.final_distance_m, m.return_m) - m.leave_m
    span = np.where(left, span, 0.0)
    late = left & beyond(span, bound.max_m, TOL_ABS_M)
    return late, span


def figure_name(bound: Bound) -> str | None:
    """Return what a bound's "worst" figure is, in words (``None``: no figure, a count)."""
    return {
        "envelope": "largest excess beyond the envelope",
        "final-energy": "largest total energy",
        "return": "longest return distance",
    }.get(bound.kind)


def figure_unit(bound: Bound) -> str | None:
    """Return the unit of a bound's per-run figure (``None``: the figure is a yes/no)."""
    return {"envelope": "J", "final-energy": "J", "return": "m"}.get(bound.kind)


def _sci(x: float) -> str:
    return f"{x:.0e}".replace("e-0", "e-")  # 1e-9, not 1e-09


def tolerance_text() -> str:
    """Return the sentence stating how figures are compared with their limits."""
    return (
        f"A figure violates its limit only when it exceeds it by more than "
        f"{_sci(TOL_ABS_J)} J (or {_sci(TOL_ABS_M)} m) + {_sci(TOL_REL)} x |limit|, so float "
        f"round-off is never a violation."
    )


def explain(bound: Bound, c_lo: float, c_hi: float) -> str:
    """Return one sentence saying what the bound compares and what its "worst" figure is."""
    if bound.kind == "envelope":
        lo = (1.0 - bound.margin_rel) * c_lo
        hi = (1.0 + bound.margin_rel) * c_hi
        return (
            f"At every point of every run, the {bound.energy} energy E (J) after distance "
            f"d (m) must stay between {lo:,.4g} J/m x d - {bound.margin_j:,g} J and "
            f"{hi:,.4g} J/m x d + {bound.margin_j:,g} J; worst: the largest excess of E "
            f"beyond that band, in J (negative: every run stayed that far inside it)."
        )
    if bound.kind == "final-energy":
        return (
            f"Every run's total energy must stay at or below {bound.max_j:,g} J; worst: "
            f"the largest total energy of a run, in J."
        )
    if bound.kind == "return":
        return (
            f"Every run that switched away from its reference mode must switch back within "
            f"{bound.max_m:,g} m; worst: the longest distance from leaving to returning, in "
            f"m (to the end of the run when it never returned)."
        )
    if bound.kind == "completes":
        return "Every run must reach its goal distance, with no fault and no stall."
    return "Every run must switch away from its reference mode at least once."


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
